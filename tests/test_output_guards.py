"""Outputs never overwrite shipped data, and two runs never write one folder: the shipped climb
reference is regenerated only with a maintainer flag, an output into an installed package is
refused, and a second run into a folder another run is writing is refused (CLI, subprocesses)."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from cli_run import REPO, run_lucontrol

from benchmarks.cli._output import lock_file
from lucontrol_env.tasks.climb_data import CLIMB_FILE

PACKAGE = REPO / "lucontrol_env"


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_trajopt_without_out_refuses_before_any_solve() -> None:
    before = _digest(CLIMB_FILE)
    t0 = time.perf_counter()
    p = run_lucontrol("trajopt", "--quiet", "--intervals", "10")
    assert p.returncode == 2, p.stderr
    assert "trajopt --problem climb needs --out FILE" in p.stderr
    assert "--update-shipped-reference" in p.stderr and "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1
    assert "optimum" not in p.stderr and time.perf_counter() - t0 < 60  # no solve ran
    assert _digest(CLIMB_FILE) == before


def test_trajopt_refuses_out_into_the_package_and_both_targets() -> None:
    p = run_lucontrol("trajopt", "--quiet", "--out", str(PACKAGE / "data" / "climb_reference.npz"))
    assert p.returncode == 2 and "inside the installed package folder" in p.stderr, p.stderr
    p = run_lucontrol("trajopt", "--out", "x.npz", "--update-shipped-reference")
    assert p.returncode == 2 and "not both" in p.stderr, p.stderr


@pytest.mark.parametrize(
    "args",
    [
        ("fly", "LuClimb-v0", "--policy", "lu3", "--plot", str(PACKAGE / "data" / "fly.png")),
        ("montecarlo", "--n", "2", "--out", str(PACKAGE / "data" / "mc")),
        ("montecarlo", "--n", "2", "--out", str(REPO / "baselines" / "mc")),
    ],
)
def test_outputs_into_the_package_are_refused_in_one_line(args: tuple[str, ...]) -> None:
    listing = sorted(os.listdir(PACKAGE / "data"))
    p = run_lucontrol(*args)
    assert p.returncode == 2, p.stderr
    assert "inside the installed package folder" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert sorted(os.listdir(PACKAGE / "data")) == listing


def test_a_second_montecarlo_into_a_folder_being_written_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "mc"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    env.pop("LUCONTROL_DEBUG", None)
    first = subprocess.Popen(
        [sys.executable, "-m", "benchmarks.cli", "montecarlo", "--n", "600", "--seed", "2",
         "--out", str(out), "--json"],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    lock = lock_file(out)
    deadline = time.monotonic() + 120
    while not (lock.exists() and lock.read_text().strip() == str(first.pid)):
        assert first.poll() is None and time.monotonic() < deadline, "the first run never locked"
        time.sleep(0.1)
    second = run_lucontrol("montecarlo", "--n", "3", "--seed", "9", "--out", str(out), "--json")
    stdout, stderr = first.communicate(timeout=600)
    assert second.returncode == 2, second.stderr
    assert f"is being written by another run (process {first.pid})" in second.stderr
    assert first.returncode == 0, stderr
    written = json.loads((out / "monte_carlo.json").read_text())
    assert written["n_flights"] == 600 and written["seed"] == 2
    assert json.loads(stdout)["E_bar_mean_ft"] == written["E_bar_mean_ft"]
    # once the first run has ended, the folder is free again
    third = run_lucontrol("montecarlo", "--n", "3", "--seed", "9", "--out", str(out), "--json")
    assert third.returncode == 0, third.stderr
    assert json.loads((out / "monte_carlo.json").read_text())["n_flights"] == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mc"]  # nothing left beside it


def test_oracle_bounds_without_out_refuses_before_any_solve(tmp_path: Path) -> None:
    shipped = PACKAGE / "data" / "oracle_bounds.json"
    before = hashlib.sha256(shipped.read_bytes()).hexdigest()
    start = time.perf_counter()
    p = run_lucontrol("report", "oracle-bounds", "--only", "challenge-1")
    assert p.returncode == 2 and "--out FILE" in p.stderr and "--update-shipped-bounds" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert time.perf_counter() - start < 60  # refused before CasADi or any solve
    p = run_lucontrol("report", "oracle-bounds", "--out", str(shipped))
    assert p.returncode == 2 and "inside the installed package folder" in p.stderr
    p = run_lucontrol("report", "oracle-bounds", "--out", "x.json", "--update-shipped-bounds")
    assert p.returncode == 2 and "not both" in p.stderr
    assert hashlib.sha256(shipped.read_bytes()).hexdigest() == before
    # reading the shipped bounds into a report needs no flag
    report = tmp_path / "bounds.md"
    p = run_lucontrol("report", "oracle-bounds", "--report", str(report))
    assert p.returncode == 0, p.stderr
    assert "E_max" in report.read_text()
