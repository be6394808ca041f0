"""Killing a long command never costs anything: no orphan process, no mixed output folder.

``lucontrol leaderboard`` (small settings) and ``lucontrol reproduce --quick`` are started as
subprocesses (each in its own session, so its process group is its pid) over an output folder
that holds a previous complete output, and killed with SIGKILL or SIGTERM, either at a random
time or at a random instant of writing the new output set. Afterwards

* no process of its group is left running (workers, resource tracker), and
* the folder holds exactly the previous output or a complete new one, never a mix.

Slow (each run starts worker processes and flies): ``pytest -m slow tests/test_faults.py``;
``LUCONTROL_FAULT_KILLS`` sets the kills per command (default 4: SIGKILL and SIGTERM while the
workers fly and while the output is written; more add random times).
"""

from __future__ import annotations

import hashlib
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from proc_table import live_processes

REPO = Path(__file__).resolve().parents[1]
KILLS = int(os.environ.get("LUCONTROL_FAULT_KILLS", "4"))
COUNTS = {"kills": 0, "orphans": 0, "mixed": 0, "complete_new": 0, "previous": 0, "max_exit_s": 0.0}
#: How long the killed command's processes may take to end (s).
GRACE_S = 60.0

COMMANDS = {
    "leaderboard": (
        ["leaderboard", "--entries", "lu1", "lu3", "--suites", "challenge", "--max-cases", "1",
         "--workers", "2", "--no-progress"],
        "leaderboard.json",
    ),
    "reproduce": (["reproduce", "--quick", "--workers", "2", "--json"], "reproduction.json"),
}  # fmt: skip


def _group_members(pgid: int) -> list[tuple[int, str, str]]:
    """(pid, state, command) of every process in process group ``pgid`` that is not a zombie."""
    return [(p.pid, p.state, p.command[:120]) for p in live_processes() if p.group == pgid]


def _digest(folder: Path) -> dict[str, str]:
    return {
        p.name: hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.iterdir())
        if p.is_file()
    }


def _previous_output(out: Path, marker: str) -> dict[str, str]:
    """A previous complete output of the command (its marker file and one file only it has)."""
    out.mkdir(parents=True)
    (out / marker).write_text(json.dumps({"previous": True}))
    (out / "PREVIOUS_ONLY.md").write_text("from the previous run\n")
    return _digest(out)


def _is_complete_new(out: Path, marker: str) -> bool:
    if (out / "PREVIOUS_ONLY.md").exists() or not (out / marker).is_file():
        return False
    data = json.loads((out / marker).read_text())
    if data.get("previous"):
        return False
    if marker == "reproduction.json":
        return (out / "REPRODUCTION.md").is_file() and all(
            (out / f).is_file() for f in data["figures"]
        )
    return all((out / f).is_file() for f in ("LEADERBOARD.md", "README_SECTION.md"))


def _start(argv: list[str], out: Path, log: Path) -> subprocess.Popen:
    env = dict(os.environ)
    env.pop("LUCONTROL_DEBUG", None)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    return subprocess.Popen(
        [sys.executable, "-m", "benchmarks.cli", *argv, "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=log.open("w"),
        env=env,
        cwd=out.parent,
        start_new_session=True,
    )


def _wait_for_write_phase(proc: subprocess.Popen, out: Path, timeout_s: float) -> bool:
    """Wait until the temporary output folder of ``proc`` holds a file; False if it ended first."""
    tmp = out.parent / f".{out.name}.tmp-{proc.pid}"
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and proc.poll() is None:
        if tmp.is_dir() and any(tmp.iterdir()):
            return True
        time.sleep(0.01)
    return False


def _wait_for_workers(proc: subprocess.Popen, timeout_s: float) -> bool:
    """Wait until ``proc``'s group holds the parent and at least two more processes."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and proc.poll() is None:
        if len(_group_members(proc.pid)) >= 3:
            return True
        time.sleep(0.1)
    return False


def _plan(seed: int) -> list[tuple[int, str]]:
    """(signal, when) pairs: both signals, while the workers fly and while the output is written
    (then at random times)."""
    rng = random.Random(seed)
    plan = [
        (sig, when) for when in ("flying", "writing") for sig in (signal.SIGKILL, signal.SIGTERM)
    ]
    plan += [(signal.SIGKILL, "random"), (signal.SIGTERM, "random")]
    if KILLS <= len(plan):
        return plan[:KILLS]
    return plan + [rng.choice(plan) for _ in range(KILLS - len(plan))]


@pytest.fixture(scope="module", autouse=True)
def report():
    yield
    print(
        f"\nfaults: {COUNTS['kills']} kills, {COUNTS['orphans']} orphans, {COUNTS['mixed']} mixed "
        f"folders ({COUNTS['previous']} left the previous output, {COUNTS['complete_new']} a "
        f"complete new one); the last process of a group ended {COUNTS['max_exit_s']:.1f} s "
        "after the kill at most"
    )


@pytest.mark.slow
@pytest.mark.parametrize("command", list(COMMANDS))
def test_killed_command_leaves_no_orphan_and_no_mixed_folder(command, tmp_path):
    argv, marker = COMMANDS[command]
    rng = random.Random(command)
    for k, (sig, when) in enumerate(_plan(len(command))):
        out = tmp_path / f"run{k}" / "out"
        previous = _previous_output(out, marker)
        log = tmp_path / f"run{k}.log"
        proc = _start(argv, out, log)
        if when == "writing":
            _wait_for_write_phase(proc, out, timeout_s=1800)
            time.sleep(rng.uniform(0.0, 0.3))
        elif when == "flying":
            _wait_for_workers(proc, timeout_s=600)
            time.sleep(rng.uniform(0.5, 5.0))
        else:
            time.sleep(rng.uniform(1.0, 40.0))
        if proc.poll() is None:
            os.kill(proc.pid, sig)
            COUNTS["kills"] += 1
        code = proc.wait(timeout=120)
        # A worker arms its parent watchdog as soon as it has started Python (its first couple
        # of CPU-seconds); one killed before that ends once armed.
        end = time.monotonic() + GRACE_S
        while (left := _group_members(proc.pid)) and time.monotonic() < end:
            time.sleep(0.2)
        COUNTS["max_exit_s"] = max(COUNTS["max_exit_s"], GRACE_S - (end - time.monotonic()))
        COUNTS["orphans"] += len(left)
        assert not left, f"{command} after {sig!r}: processes left {left}"
        if sig == signal.SIGTERM and code != 0:
            # 143: the command unwound; -15: it was still starting Python (no handler yet).
            assert code in (143, -signal.SIGTERM), log.read_text()[-2000:]
            assert "Traceback" not in log.read_text()
        now = _digest(out) if out.is_dir() else {}
        if now == previous:
            COUNTS["previous"] += 1
        elif _is_complete_new(out, marker):
            COUNTS["complete_new"] += 1
        else:
            COUNTS["mixed"] += 1
            pytest.fail(f"{command} after {sig!r} ({when}): mixed folder {sorted(now)}")
        siblings = sorted(p.name for p in out.parent.iterdir() if p.name != "out")
        assert all(".tmp-" in s for s in siblings), siblings  # only a SIGKILLed run's temp folder
