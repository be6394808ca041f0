"""The shipped agents load and fly from the repository's files; bad model files fail clearly."""

from __future__ import annotations

import io
import json
import shutil
import zipfile

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import lucontrol_env  # noqa: E402, F401
from baselines.pretrained import PRETRAINED_DIR, pretrained_info, pretrained_names  # noqa: E402
from baselines.registry import make_policy, policy_names  # noqa: E402
from baselines.sb3_loading import load_sb3_policy  # noqa: E402
from benchmarks.cli import main  # noqa: E402
from lucontrol_env.envs.rollout import fly  # noqa: E402

NAMES = pretrained_names()
MAX_ZIP_BYTES = 5 * 1024 * 1024


def test_agents_are_shipped_and_registered():
    assert NAMES, f"no pretrained agents in {PRETRAINED_DIR}"
    assert set(pretrained_names(include_aliases=True)) <= set(policy_names())


@pytest.mark.parametrize("name", NAMES)
def test_metadata_records_how_each_agent_was_made(name):
    meta = pretrained_info(name)
    for key in ("algo", "env_id", "seed", "timesteps", "wall_time_s", "command", "control_dt_s",
                "env_kwargs", "library_versions", "eval"):  # fmt: skip
        assert key in meta, f"{name}: metadata lacks {key!r}"
    assert meta["command"].startswith("lucontrol train")
    path = PRETRAINED_DIR / f"{name}.zip"
    assert path.stat().st_size < MAX_ZIP_BYTES


def _env_for(meta):
    env_id = meta["env_ids"][0] if meta.get("env_ids") else meta["env_id"]
    if "Climb" in env_id:
        pytest.importorskip("lucontrol_env.tasks.climb_data").load_climb_reference()
    return env_id


@pytest.mark.parametrize("name", NAMES)
def test_each_agent_flies_one_episode_at_its_control_interval(name):
    meta = pretrained_info(name)
    env_id = _env_for(meta)
    policy = make_policy(name, env_id)
    assert policy.control_dt_s == pytest.approx(meta["control_dt_s"])
    env = gym.make(env_id, control_dt_s=policy.control_dt_s)
    record = fly(env, policy, seed=0)
    assert np.isfinite(record.metrics["E_bar_ft"]) and np.isfinite(record.metrics["E_max_ft"])
    obs, _ = env.reset(seed=0)
    batch, _ = policy.predict(np.stack([obs, obs]))
    single, _ = policy.predict(obs)
    assert batch.shape == (2, 2) and single.shape == (2,)
    assert np.all(np.abs(batch) <= 1.0)


def _a_model():
    return PRETRAINED_DIR / f"{NAMES[0]}.zip"


def test_missing_model_file_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="not found"):
        load_sb3_policy(tmp_path / "nothing.zip")


def test_truncated_zip_is_a_clear_error(tmp_path):
    data = _a_model().read_bytes()
    bad = tmp_path / "truncated.zip"
    bad.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="truncated or corrupt"):
        load_sb3_policy(bad)


def test_not_a_zip_is_a_clear_error(tmp_path):
    bad = tmp_path / "text.zip"
    bad.write_text("hello")
    with pytest.raises(ValueError, match="not a zip"):
        load_sb3_policy(bad)


def _rewrite(src, dst, member, payload):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = payload if item.filename == member else zin.read(item.filename)
            zout.writestr(item, data)


def test_other_library_version_is_a_clear_error(tmp_path):
    bad = tmp_path / "old.zip"
    _rewrite(_a_model(), bad, "_stable_baselines3_version", b"1.8.0")
    with pytest.raises(ValueError, match="Stable-Baselines3 1.8.0"):
        load_sb3_policy(bad)


def test_model_of_another_observation_space_is_a_clear_error(tmp_path):
    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", gym.make("Pendulum-v1"), n_steps=64, batch_size=64, device="cpu")
    buf = io.BytesIO()
    model.save(buf)
    path = tmp_path / "pendulum.zip"
    path.write_bytes(buf.getvalue())
    with pytest.raises(ValueError, match=r"observations \(3,\)"):
        load_sb3_policy(path)


def test_missing_statistics_are_a_clear_error(tmp_path):
    name = next((n for n in NAMES if pretrained_info(n).get("normalize") is not None), None)
    if name is None:
        pytest.skip("no shipped agent uses VecNormalize")
    shutil.copy(PRETRAINED_DIR / f"{name}.zip", tmp_path / "agent.zip")
    (tmp_path / "agent.json").write_text(json.dumps(pretrained_info(name)))
    with pytest.raises(FileNotFoundError, match="statistics"):
        load_sb3_policy(tmp_path / "agent.zip")


def test_statistics_are_applied_inside_predict():
    name = next((n for n in NAMES if pretrained_info(n).get("normalize") is not None), None)
    if name is None:
        pytest.skip("no shipped agent uses VecNormalize")
    policy = load_sb3_policy(PRETRAINED_DIR / f"{name}.zip")
    obs = np.zeros(40, dtype=np.float32)
    net_obs = policy.normalization.apply(obs)
    raw, _ = policy.model.predict(net_obs, deterministic=True)
    if policy.increment_gain is not None:
        raw = np.clip(obs[36:38] + policy.increment_gain * np.clip(raw, -1, 1), -1, 1)
    ours, _ = policy.predict(obs)
    np.testing.assert_allclose(ours, raw, atol=1e-6)


@pytest.mark.parametrize("kind", ["missing", "truncated"])
def test_cli_bad_model_file_exits_2_with_one_line(kind, tmp_path, capsys):
    path = tmp_path / "agent.zip"
    if kind == "truncated":
        path.write_bytes(_a_model().read_bytes()[:1000])
    code = main(["fly", "LuChallenge1-v0", "--policy", str(path)])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("lucontrol fly: error:")


def test_a_family_flies_each_task_with_its_own_agent_and_refuses_the_others():
    from baselines.pretrained import family_names

    families = family_names()
    assert families, "no family of one agent per task is shipped"
    for family in families:
        tasks = pretrained_info(family)["tasks"]
        for env_id, member in tasks.items():
            env = gym.make(env_id, control_dt_s=pretrained_info(member)["control_dt_s"])
            obs, _ = env.reset(seed=2)
            a, _ = make_policy(family, env_id).predict(obs)
            b, _ = make_policy(member, env_id).predict(obs)
            assert np.array_equal(a, b), (family, env_id)
            assert pretrained_info(member)["env_id"] == env_id
        with pytest.raises(ValueError, match="one agent per task, trained for"):
            make_policy(family, "LuClimb-v0")
