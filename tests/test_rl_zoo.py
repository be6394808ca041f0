"""RL Baselines3 Zoo on LuControl, as the README runs it: ``rl_zoo3.train`` with the shipped
hyperparameter file to episode ends (SB3's Monitor, innermost in the Zoo's stack, records the
benchmark metrics), then ``rl_zoo3.enjoy`` on the saved agent."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rl_zoo3")

REPO = Path(__file__).resolve().parents[1]
CONF = REPO / "baselines" / "rl" / "hyperparams" / "ppo.yml"
#: The README's command, with a tiny budget: 2 envs, one 64-step rollout each, episodes cut at 30
#: steps (a max_episode_steps truncation, the case Monitor used to fail on).
TRAIN = [
    sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "LuClimb-v0",
    "--gym-packages", "lucontrol_env", "-n", "256", "--conf-file", str(CONF),
    "--env-kwargs", "control_dt_s:0.1", "max_episode_steps:30",
    "--hyperparams", "n_envs:2", "n_steps:64", "batch_size:64", "n_epochs:1",
    "-f", "logs", "--seed", "0", "--eval-freq", "-1",
]  # fmt: skip
ENJOY = [
    sys.executable, "-m", "rl_zoo3.enjoy", "--algo", "ppo", "--env", "LuClimb-v0",
    "--gym-packages", "lucontrol_env", "-f", "logs", "--exp-id", "1", "-n", "70", "--no-render",
]  # fmt: skip


def _run(cmd: list[str], cwd: Path) -> subprocess.CompletedProcess:
    out = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    return out


def test_zoo_train_reaches_episode_ends_and_enjoy_replays_the_agent(tmp_path):
    _run(TRAIN, tmp_path)
    run = tmp_path / "logs" / "ppo" / "LuClimb-v0_1"
    assert (run / "LuClimb-v0.zip").is_file()
    assert (run / "LuClimb-v0" / "vecnormalize.pkl").is_file()
    rows = []
    for monitor in sorted(run.glob("*.monitor.csv")):
        with monitor.open() as fh:
            next(fh)  # the JSON header line
            rows += list(csv.DictReader(fh))
    assert rows, "no episode ended during training"
    for row in rows:
        assert int(row["l"]) <= 30
        e_bar, e_max = float(row["E_bar_ft"]), float(row["E_max_ft"])
        assert math.isfinite(e_bar) and 0.0 <= e_bar <= e_max
        assert row["crashed"] in ("True", "False") and row["departed"] in ("True", "False")

    out = _run(ENJOY, tmp_path)
    lengths = [
        int(line.split()[-1]) for line in out.stdout.splitlines() if "Episode Length" in line
    ]
    assert lengths and all(0 < n <= 30 for n in lengths), out.stdout[-2000:]
