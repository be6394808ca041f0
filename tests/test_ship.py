"""``lucontrol ship`` as a user runs it: a finished run becomes a shipped agent that loads the SB3
way and flies to an episode end; a family names its members; an unfinished run is refused."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import lucontrol_env  # noqa: E402, F401 - registers the ids
from baselines.rl.config import TrainConfig  # noqa: E402
from baselines.rl.train import train  # noqa: E402
from benchmarks.ship import ship_family, ship_run  # noqa: E402


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    """A 128-step PPO run on Challenge task 1 (two copies), as ``lucontrol train`` writes it."""
    out = tmp_path_factory.mktemp("runs")
    cfg = TrainConfig(
        algo="ppo", env_id="LuChallenge1-v0", total_timesteps=128, seed=0, out_dir=str(out),
        run_name="tiny", n_envs=2, progress_bar=False,
        extra_hyperparams={"n_steps": 64, "batch_size": 64, "n_epochs": 1},
    )  # fmt: skip
    return train(cfg).run_dir


def test_a_shipped_run_loads_the_sb3_way_and_flies_to_an_episode_end(finished_run, tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    zip_path = ship_run(finished_run, "tiny-challenge1-s0", group="tiny", n_mc=1, dest=tmp_path)
    meta = json.loads((tmp_path / "tiny-challenge1-s0.json").read_text())
    assert (meta["name"], meta["group"], meta["algo"], meta["seed"]) == (
        "tiny-challenge1-s0", "tiny", "ppo", 0,
    )  # fmt: skip
    nominal = meta["eval"]["LuChallenge1-v0"]["nominal"]
    assert np.isfinite(nominal["E_max_ft"]) and nominal["E_max_ft"] >= 0.0
    assert meta["eval"]["n_mc"] == 1 and meta["eval"]["model"]["tables_sha256"]

    env = meta["sb3_env"]
    venv = make_vec_env(env["env_id"], n_envs=1, seed=0, env_kwargs=env["env_kwargs"])
    venv = VecNormalize.load(str(tmp_path / "tiny-challenge1-s0_vecnormalize.pkl"), venv)
    venv.training, venv.norm_reward = False, False
    model = PPO.load(zip_path, device="cpu")
    obs, done, steps = venv.reset(), False, 0
    while not done:
        obs, _, dones, infos = venv.step(model.predict(obs, deterministic=True)[0])
        done, steps = bool(dones[0]), steps + 1
    assert 0 < steps <= 600 and infos[0]["time_s"] == pytest.approx(0.1 * steps)  # 60 s at most
    assert np.all(np.isfinite(obs))


def test_a_family_names_its_members_by_task(finished_run, tmp_path):
    ship_run(finished_run, "tiny-challenge1-s0", n_mc=0, dest=tmp_path)
    path = ship_family("tiny-challenge-s0", ["tiny-challenge1-s0"], "tiny", dest=tmp_path)
    family = json.loads(path.read_text())
    assert family["tasks"] == {"LuChallenge1-v0": "tiny-challenge1-s0"}
    assert family["algo"] == "ppo"
    with pytest.raises(ValueError, match="is not shipped"):
        ship_family("f", ["tiny-challenge1-s0", "absent"], dest=tmp_path)


def test_an_unfinished_run_is_refused_with_what_is_missing(tmp_path):
    run = tmp_path / "LuChallenge1-v0__sac__0__1"
    (run / "checkpoints").mkdir(parents=True)
    with pytest.raises(FileNotFoundError, match="not a finished training run: model.zip"):
        ship_run(run, "x", dest=tmp_path / "pretrained")
    assert not (tmp_path / "pretrained").exists()
    cli = subprocess.run(
        [sys.executable, "-m", "benchmarks.cli", "ship", str(run), "x"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert cli.returncode != 0
    assert "is not a finished training run" in cli.stderr
