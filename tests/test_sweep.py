"""``lucontrol sweep`` (benchmarks/sweep.py): algorithms x seeds as Ray Tune trials over the
``lucontrol train`` code, scored on the leaderboard's suites and aggregated over seeds; resumed
after the driver is killed. Skipped without Ray (extra [distributed]) or Stable-Baselines3."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from cli_run import REPO, run_lucontrol

ray = pytest.importorskip("ray")
pytest.importorskip("stable_baselines3")

from benchmarks.sweep import SweepConfig, parse_seeds  # noqa: E402

#: A short PPO budget: 2 envs x 512 steps is one rollout and one update.
SHORT = ("--timesteps", "1024", "--n-envs", "2", "--checkpoint-freq", "512")
#: SAC learns from its first steps instead of after 5,000.
SAC_SHORT = ("--hp", "sac:learning_starts=256", "--hp", "sac:buffer_size=4096",
             "--hp", "sac:gradient_steps=1")  # fmt: skip
SCORE = ("--eval-suites", "challenge", "--eval-max-cases", "1")


def test_seeds_and_per_algorithm_hyperparameters() -> None:
    assert parse_seeds("0-3,7") == (0, 1, 2, 3, 7)
    with pytest.raises(ValueError, match="seeds must look like"):
        parse_seeds("0..9")
    cfg = SweepConfig(algos=("ppo", "sac"), seeds=(0, 1), hp={"gamma": 0.9, "sac:tau": 0.01})
    assert cfg.hyperparams("sac") == {"gamma": 0.9, "tau": 0.01}
    assert cfg.hyperparams("ppo") == {"gamma": 0.9}
    assert [(t["algo"], t["seed"]) for t in cfg.trials()] == [
        ("ppo", 0), ("ppo", 1), ("sac", 0), ("sac", 1),
    ]  # fmt: skip
    with pytest.raises(ValueError, match="not in the sweep: td3"):
        SweepConfig(algos=("ppo",), seeds=(0,), hp={"td3:tau": 0.01})


def _check_result(out: Path, algos: tuple[str, ...], seeds: tuple[int, ...]) -> dict:
    result = json.loads((out / "sweep.json").read_text())
    assert [(t["algo"], t["seed"]) for t in result["trials"]] == [
        (a, s) for a in algos for s in seeds
    ]
    for t in result["trials"]:
        meta = json.loads((out / "runs" / t["run"] / "model.json").read_text())
        assert meta["timesteps"] >= 1024 and meta["seed"] == t["seed"]
        assert (out / "runs" / t["run"] / "checkpoints" / "latest.json").is_file()
    entries = {e["name"]: e for e in result["leaderboard"]["entries"]}
    for algo in algos:
        group = result["seed_groups"][algo]
        runs = [t["run"] for t in result["trials"] if t["algo"] == algo]
        assert group["members"] == runs
        e_bar = [entries[r]["suites"]["challenge"]["E_bar_ft"] for r in runs]
        row = group["suites"]["challenge"]
        assert row["E_bar_mean_ft"] == pytest.approx(sum(e_bar) / len(e_bar))
    return result


@pytest.mark.parametrize("backend", ["local", pytest.param("ray", marks=pytest.mark.slow)])
def test_sweep_trains_every_trial_scores_and_resumes_without_retraining(
    tmp_path: Path, backend: str
) -> None:
    out = tmp_path / "sweep"
    args = ("sweep", "--backend", backend, "--algo", "ppo", "--seeds", "0-1", *SHORT, *SCORE)
    p = run_lucontrol(*args, "--out", str(out), timeout=900)
    assert p.returncode == 0, p.stderr[-3000:]
    assert "ppo" in p.stdout and "over 2 seeds" in p.stdout
    _check_result(out, ("ppo",), (0, 1))
    models = sorted(out.glob("runs/*/model.zip"))
    before = {m: m.stat().st_mtime_ns for m in models}
    again = run_lucontrol(*args, "--out", str(out), timeout=900)
    assert again.returncode == 2 and "pass --resume" in again.stderr
    resumed = run_lucontrol(*args, "--out", str(out), "--resume", timeout=900)
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    assert {m: m.stat().st_mtime_ns for m in models} == before, "finished trials are not rerun"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--algo", "ppo,a2c", "--seeds", "0"), "algos must be among"),
        (("--algo", "ppo", "--seeds", "nine"), "seeds must look like"),
        (("--algo", "ppo", "--seeds", "0", "--grid", "gamma=0.9"), "--grid must look like"),
        (("--algo", "ppo", "--seeds", "0", "--address", "x:1"), "--address need --backend ray"),
        (("--algo", "ppo", "--seeds", "0", "--resume", "--out", "/nonexistent/sw"), "nothing to"),
    ],
)
def test_bad_sweep_arguments_exit_2_with_one_line(args: tuple[str, ...], message: str) -> None:
    p = run_lucontrol("sweep", *args, timeout=120)
    assert p.returncode == 2, p.stderr
    assert message in p.stderr and "Traceback" not in p.stderr


@pytest.mark.slow
def test_two_algorithms_three_seeds_resumed_after_the_driver_is_killed(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    args = [
        sys.executable, "-m", "benchmarks.cli", "sweep", "--backend", "ray",
        "--algo", "ppo,sac", "--seeds", "0-2", *SHORT, "--timesteps", "2048", *SAC_SHORT,
        *SCORE, "--out", str(out),
    ]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    log = tmp_path / "driver.log"
    driver = subprocess.Popen(
        args, cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=log.open("w"),
        start_new_session=True,
    )  # fmt: skip
    deadline = time.monotonic() + 1200
    while time.monotonic() < deadline and driver.poll() is None:
        if list(out.glob("runs/*/model.json")) and list(out.glob("runs/*/checkpoints/latest.json")):
            break
        time.sleep(0.5)
    assert driver.poll() is None, f"the sweep ended before it was killed: {log.read_text()[-2000:]}"
    os.killpg(driver.pid, signal.SIGKILL)  # the driver and the Ray instance it started
    driver.wait()
    finished = {m.parent.name: m.stat().st_mtime_ns for m in out.glob("runs/*/model.json")}
    assert 0 < len(finished) < 6
    resumed = run_lucontrol(*args[3:], "--resume", timeout=1800)
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    result = _check_result(out, ("ppo", "sac"), (0, 1, 2))
    assert all(t["timesteps"] >= 2048 for t in result["trials"])
    after = {m.parent.name: m.stat().st_mtime_ns for m in out.glob("runs/*/model.json")}
    assert {k: after[k] for k in finished} == finished, "finished trials were trained again"
