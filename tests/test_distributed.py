"""Monte-Carlo and leaderboard on a real local Ray instance (benchmarks/distributed.py): the same
numbers as the local backend for any sharding, and a worker killed mid-run loses and duplicates
nothing. Skipped when Ray (extra [distributed]) is not installed."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from cli_run import run_lucontrol
from proc_table import live_processes

ray = pytest.importorskip("ray")

from benchmarks.distributed import ray_leaderboard, ray_monte_carlo, shard_bounds  # noqa: E402
from benchmarks.leaderboard.config import LeaderboardConfig  # noqa: E402
from benchmarks.leaderboard.runner import run_leaderboard  # noqa: E402
from benchmarks.monte_carlo import batched_monte_carlo  # noqa: E402

STATS = ("E_bar_mean_ft", "E_bar_p95_ft", "E_bar_worst_ft", "E_max_worst_ft", "failure_rate")


@pytest.fixture(scope="module")
def cluster() -> str:
    """A local Ray instance with 2 CPUs for this module; its address for other drivers."""
    ray.init(
        address="local",  # a new instance, even if a `ray start` cluster runs on the machine
        num_cpus=2,
        include_dashboard=False,
        log_to_driver=False,
        object_store_memory=100 * 2**20,
    )
    try:
        yield ray.get_runtime_context().gcs_address
    finally:
        ray.shutdown()


@pytest.fixture(scope="module")
def local_mc() -> dict:
    """The local study that the Ray runs must reproduce."""
    return batched_monte_carlo(10, "lu3", seed=3, per_flight=True)


def test_shards_cover_every_flight_once() -> None:
    bounds = shard_bounds(10, 4)
    assert bounds == [(0, 4), (4, 4), (8, 2)]
    flights = [a + i for a, m in bounds for i in range(m)]
    assert flights == list(range(10))
    with pytest.raises(ValueError, match="shard_size must be a positive integer"):
        shard_bounds(10, 0)


@pytest.mark.parametrize("shard_size", [3, 10])
def test_monte_carlo_on_ray_equals_local_flight_for_flight(
    cluster: str, local_mc: dict, shard_size: int
) -> None:
    r = ray_monte_carlo(10, "lu3", seed=3, shard_size=shard_size, per_flight=True)
    assert r["flights"] == local_mc["flights"]
    assert {k: r[k] for k in STATS} == {k: local_mc[k] for k in STATS}
    assert r["steps"] == local_mc["steps"] and r["n_flights"] == 10
    assert r["shards"] == -(-10 // shard_size) and r["backend"] == "ray"
    assert set(local_mc) <= set(r), "every key of the local study"


def test_cli_joins_a_running_cluster_and_writes_what_local_writes(
    cluster: str, local_mc: dict, tmp_path: Path
) -> None:
    p = run_lucontrol(
        "montecarlo", "--n", "10", "--seed", "3", "--backend", "ray", "--address", cluster,
        "--shard-size", "4", "--out", str(tmp_path), "--json",
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    summary = json.loads(p.stdout)
    assert summary["shards"] == 3 and summary["cluster_cpus"] == 2
    assert {k: summary[k] for k in STATS} == {k: local_mc[k] for k in STATS}
    written = json.loads((tmp_path / "monte_carlo.json").read_text())
    assert written["flights"] == local_mc["flights"]
    assert (tmp_path / "monte_carlo.png").read_bytes().startswith(b"\x89PNG")


def _read_log(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def test_a_worker_killed_mid_shard_loses_nothing_and_flies_nothing_twice(
    cluster: str, local_mc: dict, tmp_path: Path
) -> None:
    log = tmp_path / "attempts.jsonl"
    box: dict = {}

    def run() -> None:
        try:
            box["result"] = ray_monte_carlo(
                10, "lu3", seed=3, shard_size=2, per_flight=True, attempt_log=str(log)
            )
        except BaseException as exc:  # noqa: BLE001 - re-raised in the test thread
            box["error"] = exc

    driver = threading.Thread(target=run)
    driver.start()
    killed = None
    deadline = time.monotonic() + 300
    while killed is None and time.monotonic() < deadline and driver.is_alive():
        records = _read_log(log)
        done = {(r["shard"], r["pid"]) for r in records if r["event"] == "done"}
        running = [
            r for r in records if r["event"] == "start" and (r["shard"], r["pid"]) not in done
        ]
        if running:
            killed = running[0]
            os.kill(killed["pid"], signal.SIGKILL)
        time.sleep(0.05)
    driver.join(timeout=600)
    assert "error" not in box, box.get("error")
    assert killed is not None, "no shard was seen running"
    r = box["result"]
    assert r["flights"] == local_mc["flights"]
    assert {k: r[k] for k in STATS} == {k: local_mc[k] for k in STATS}
    records = _read_log(log)
    starts = [x["shard"] for x in records if x["event"] == "start"]
    dones = [x["shard"] for x in records if x["event"] == "done"]
    assert sorted(dones) == list(range(5)), "every shard finishes exactly once"
    assert starts.count(killed["shard"]) == 2, "the killed shard is flown again"
    assert all(starts.count(k) == 1 for k in range(5) if k != killed["shard"])
    assert not any(
        x["event"] == "done" and x["pid"] == killed["pid"] and x["shard"] == killed["shard"]
        for x in records
    )


def test_leaderboard_on_ray_equals_local(cluster: str) -> None:
    cfg = LeaderboardConfig(
        entries=("lu3", "open-loop"), suites=("table1", "challenge"), workers=1, max_cases=2
    )
    local = run_leaderboard(cfg, progress=False)
    remote = ray_leaderboard(cfg, progress=False)
    assert remote["entries"] == local["entries"]
    assert remote["ranking"] == local["ranking"]
    assert all(e["suites"]["table1"]["status"] == "ok" for e in local["entries"])


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("montecarlo", "--n", "4", "--address", "127.0.0.1:6379"), "--address need --backend ray"),
        (("montecarlo", "--n", "4", "--shard-size", "2"), "--shard-size need --backend ray"),
        (("montecarlo", "--backend", "ray", "--shard-size", "0"), "positive integer"),
        (("leaderboard", "--address", "127.0.0.1:6379"), "--address need --backend ray"),
        (("montecarlo", "--backend", "cloud"), "invalid choice"),
    ],
)
def test_bad_backend_arguments_exit_2_with_one_line(args: tuple[str, ...], message: str) -> None:
    p = run_lucontrol(*args, timeout=120)
    assert p.returncode == 2, p.stderr
    assert message in p.stderr and "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1


def test_without_ray_the_ray_backend_says_how_to_install_it() -> None:
    import subprocess

    code = (
        "import sys; sys.modules['ray'] = None; from benchmarks.cli import main; "
        "raise SystemExit(main(['montecarlo', '--n', '4', '--backend', 'ray']))"
    )
    repo = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": str(repo)}
    env.pop("LUCONTROL_DEBUG", None)
    p = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=repo, timeout=120
    )
    assert p.returncode == 2
    assert "pip install 'lucontrol[distributed]'" in p.stderr and "Traceback" not in p.stderr


def _live_session(sid: int) -> list[str]:
    """Commands of the processes of session ``sid`` that are not zombies (Ray's workers have
    process groups of their own, but stay in the driver's session)."""
    return [p.command.strip()[:80] for p in live_processes() if p.session == sid]


@pytest.mark.slow
def test_after_sigkill_of_the_driver_no_process_of_its_ray_instance_outlives_it() -> None:
    """What the README says of a SIGKILLed ``montecarlo --backend ray``: the embedded instance
    dies with the driver; its watchdog ends Ray's two per-node agents, which would otherwise
    outlive it by about a minute, and exits itself (every process of the run is gone in 10 s)."""
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    driver = subprocess.Popen(
        [sys.executable, "-m", "benchmarks.cli", "montecarlo", "--backend", "ray", "--n",
         "50000", "--json"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, start_new_session=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 180
        # A shard flying: the instance is up (its agents too) and the driver is in its run.
        while not any("monte_carlo_shard" in c for c in _live_session(driver.pid)):
            assert driver.poll() is None and time.monotonic() < deadline, "no shard ever ran"
            time.sleep(0.2)
        assert sum("Agent" in c for c in _live_session(driver.pid)) == 2
    finally:
        driver.kill()
        driver.wait()
    killed_at = time.monotonic()
    while _live_session(driver.pid) and time.monotonic() < killed_at + 10.0:
        time.sleep(0.5)
    assert not _live_session(driver.pid), _live_session(driver.pid)
