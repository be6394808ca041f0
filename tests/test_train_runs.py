"""Training runs as a user starts them: a folder of their own, honest resumes, evaluations that
fall on the same global steps whether or not a run was killed and resumed."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from cli_run import REPO, run_lucontrol  # noqa: E402

from lucontrol_env.model.provenance import model_stamp  # noqa: E402

ENV = "LuChallenge1-v0"
PREFIX = f"{ENV}__ppo__0"
QUIET = ["--no-progress", "--no-tensorboard"]
#: A few hundred steps of PPO on one env copy, no evaluations.
TINY = ["--n-envs", "1", "--eval-freq", "0", "--hp", "n_steps=32", "--hp", "batch_size=32"]


def _train_argv(out: Path, *extra: str) -> list[str]:
    return [
        "train",
        "--algo",
        "ppo",
        "--env",
        ENV,
        "--seed",
        "0",
        "--out",
        str(out),
        *QUIET,
        *extra,
    ]


def _start(argv: list[str]) -> subprocess.Popen:
    """``lucontrol ARGV`` in the background, as a user's second terminal would run it."""
    env = dict(os.environ)
    env.pop("LUCONTROL_DEBUG", None)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    return subprocess.Popen(
        [sys.executable, "-m", "benchmarks.cli", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=REPO,
    )


def _model_path(stdout: str) -> Path:
    """The model path ``lucontrol train`` prints last (``... -> PATH``)."""
    return Path(stdout.strip().splitlines()[-1].rsplit(" -> ", 1)[1])


def _digest(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name != ".lock"
    }


# ------------------------------------------------------------------ one folder per run
def test_two_trains_started_in_the_same_second_get_their_own_folders(tmp_path):
    """A home-made sweep: two runs of one env/algo/seed with other --hp at the same time. Every
    second's default name is taken already (as by a run started in that second), so both
    collide; each must train in a new folder of its own and print its own model."""
    now = int(time.time())
    taken = [tmp_path / f"{PREFIX}__{t}" for t in range(now - 5, now + 600)]
    for folder in taken:
        folder.mkdir()
    rates = (1e-3, 2e-4)
    procs = [
        _start(_train_argv(tmp_path, *TINY, "--timesteps", "64", "--hp", f"learning_rate={lr}"))
        for lr in rates
    ]
    outs = [p.communicate(timeout=600) for p in procs]
    for p, (_, err) in zip(procs, outs, strict=True):
        assert p.returncode == 0, err[-2000:]
    paths = [_model_path(out) for out, _ in outs]
    assert paths[0] != paths[1], paths
    from stable_baselines3 import PPO

    for lr, path in zip(rates, paths, strict=True):
        run = path.parent
        assert run.name.startswith(PREFIX + "__") and run not in taken
        assert (
            json.loads((run / "config.json").read_text())["extra_hyperparams"]["learning_rate"]
            == lr
        )
        assert json.loads((run / "model.json").read_text())["hyperparams"]["learning_rate"] == lr
        assert PPO.load(path, device="cpu").learning_rate == pytest.approx(lr)
    assert not any(any(folder.iterdir()) for folder in taken), "a run wrote into another's folder"


def test_a_run_folder_another_process_trains_in_is_refused(tmp_path):
    """Two runs with the same --run-name at once: the second refuses in one line and leaves the
    first's files alone."""
    first = _start(_train_argv(tmp_path, *TINY, "--run-name", "shared", "--timesteps", "1000000"))
    try:
        config = tmp_path / "shared" / "config.json"
        end = time.monotonic() + 300
        while not config.is_file() and first.poll() is None and time.monotonic() < end:
            time.sleep(0.1)
        assert first.poll() is None, first.communicate()[1][-2000:]
        before = config.read_text()
        second = run_lucontrol(
            *_train_argv(tmp_path, *TINY, "--run-name", "shared", "--timesteps", "64")
        )
        assert first.poll() is None, "the first run ended before the second one tried"
    finally:
        first.kill()
        first.communicate()
    err = second.stderr.strip().splitlines()
    assert second.returncode == 2 and len(err) == 1, second.stderr[-2000:]
    assert "being trained by another process" in err[0] and "shared" in err[0]
    assert config.read_text() == before


# ------------------------------------------------------------------ resume with other hyperparameters
def test_resume_with_other_learning_rate_and_epochs_trains_with_them_and_says_so(tmp_path):
    from stable_baselines3 import PPO

    base = _train_argv(tmp_path, *TINY, "--run-name", "r", "--checkpoint-freq", "32")
    first = run_lucontrol(*base, "--timesteps", "64", "--hp", "n_epochs=2")
    assert first.returncode == 0, first.stderr[-2000:]
    run = tmp_path / "r"
    trained_lr = PPO.load(run / "model.zip", device="cpu").learning_rate
    assert trained_lr != pytest.approx(0.1)

    resumed = run_lucontrol(
        *base, "--timesteps", "128", "--resume", "--hp", "learning_rate=0.1", "--hp", "n_epochs=1"
    )
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    model = PPO.load(run / "model.zip", device="cpu")
    assert model.num_timesteps == 128
    assert model.learning_rate == pytest.approx(0.1) and model.n_epochs == 1
    assert model.policy.optimizer.param_groups[0]["lr"] == pytest.approx(0.1)
    meta = json.loads((run / "model.json").read_text())
    assert meta["hyperparams"]["learning_rate"] == 0.1 and meta["hyperparams"]["n_epochs"] == 1
    parts = meta["training_parts"]
    assert [p["from_timesteps"] for p in parts] == [0, 64]
    assert parts[0]["hyperparams"]["n_epochs"] == 2
    assert parts[1]["changed"] == {
        "learning_rate": {"from": trained_lr, "to": 0.1},
        "n_epochs": {"from": 2, "to": 1},
    }
    assert json.loads((run / "hyperparams.json").read_text())["parts"] == parts


@pytest.mark.parametrize(
    ("hp", "fragment"),
    [
        (["n_steps=64", "batch_size=32"], "n_steps (32 -> 64)"),
        (["n_steps=32", "batch_size=32", "policy_kwargs=dict(net_arch=[8])"], "policy_kwargs"),
    ],
)
def test_resume_that_changes_what_a_checkpoint_cannot_take_is_refused(tmp_path, hp, fragment):
    base = _train_argv(tmp_path, "--n-envs", "1", "--eval-freq", "0", "--run-name", "r")
    base += ["--checkpoint-freq", "32"]
    first = run_lucontrol(*base, "--timesteps", "64", "--hp", "n_steps=32", "--hp", "batch_size=32")
    assert first.returncode == 0, first.stderr[-2000:]
    before = _digest(tmp_path / "r")
    resume = [*base, "--timesteps", "128", "--resume", *(a for h in hp for a in ("--hp", h))]
    refused = run_lucontrol(*resume)
    err = refused.stderr.strip().splitlines()
    assert refused.returncode == 2 and len(err) == 1, refused.stderr[-2000:]
    assert fragment in err[0] and "on resume only learning_rate" in err[0]
    assert _digest(tmp_path / "r") == before, "a refused resume changed the run"


# ------------------------------------------------------------------ evaluations after a kill
def _eval_steps(run: Path) -> list[int]:
    with np.load(run / "eval" / "evaluations.npz") as saved:
        return saved["timesteps"].tolist()


def test_killed_and_resumed_run_evaluates_at_the_uninterrupted_steps(tmp_path):
    evals = ["--n-envs", "2", "--hp", "n_steps=64", "--hp", "batch_size=64", "--hp", "n_epochs=1"]
    evals += ["--eval-freq", "128", "--n-eval-episodes", "1", "--checkpoint-freq", "128"]
    cut = _start(_train_argv(tmp_path, *evals, "--run-name", "cut", "--timesteps", "1000000"))
    latest = tmp_path / "cut" / "checkpoints" / "latest.json"
    end = time.monotonic() + 300
    while not latest.is_file() and cut.poll() is None and time.monotonic() < end:
        time.sleep(0.02)
    cut.send_signal(signal.SIGKILL)
    cut.communicate()
    at_kill = json.loads(latest.read_text())["timesteps"]
    total = max(512, at_kill + 256)

    resumed = run_lucontrol(
        *_train_argv(tmp_path, *evals, "--run-name", "cut", "--timesteps", str(total), "--resume")
    )
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    whole = run_lucontrol(
        *_train_argv(tmp_path, *evals, "--run-name", "whole", "--timesteps", str(total))
    )
    assert whole.returncode == 0, whole.stderr[-2000:]
    assert _eval_steps(tmp_path / "whole") == list(range(128, total + 1, 128))
    assert _eval_steps(tmp_path / "cut") == _eval_steps(tmp_path / "whole")
    assert (tmp_path / "cut" / "eval" / "best_model.zip").is_file()


# ------------------------------------------------------------------ the model stamp
def test_trained_agent_metadata_carries_the_model_stamp(tmp_path):
    done = run_lucontrol(*_train_argv(tmp_path, *TINY, "--run-name", "r", "--timesteps", "32"))
    assert done.returncode == 0, done.stderr[-2000:]
    meta = json.loads((tmp_path / "r" / "model.json").read_text())
    stamp = model_stamp()
    assert meta["lucontrol_version"] == stamp["lucontrol_version"]
    assert meta["tables_sha256"] == stamp["tables_sha256"]
