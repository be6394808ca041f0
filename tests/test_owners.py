"""One owner per parameter, shown by behaviour: change it in its one module and everyone follows.

* The actuator limits: ``lucontrol_env.sim.action.ActionMap.of`` is the one reader of an
  airframe's limits. Flying with ``ActionMap.of`` changed to narrower limits must give exactly the
  flight that an airframe with those limits gives: the single and the vector env, and every
  scripted policy (a module that read the limits elsewhere would fly the old ones in one of the
  two and the flights would part).
* The default control interval: ``lucontrol_env.envs.config.DEFAULT_CONTROL_DT_S``, changed
  in a copy of the sources, is the interval of the single and the vector env, of the policies
  that fly the env default and of the command line.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import lucontrol_env  # noqa: F401 - registers the ids
from baselines.registry import make_policy
from lucontrol_env.envs.vector_env import make_vector_env
from lucontrol_env.model.airframe import load_airframe
from lucontrol_env.sim import action as action_module
from lucontrol_env.sim.action import ActionMap
from lucontrol_env.sim.layout import FLIGHT
from lucontrol_env.tasks.catalog import CLIMB_ID

REPO = Path(__file__).resolve().parents[1]
_DEG = np.pi / 180.0
#: Narrower limits than the shipped airframe's (-25/+15 deg, 20/135 deg).
STAB_DEG, THROTTLE_DEG = (-12.0, 6.0), (40.0, 125.0)
SCRIPTED = ("trim-hold", "open-loop", "lu1", "lu3", "lu3-qp", "lu3-gamma", "nmpc")
STEPS = 25


def _narrow_airframe():
    return dataclasses.replace(
        load_airframe(),
        stabilator_min_deg=STAB_DEG[0],
        stabilator_max_deg=STAB_DEG[1],
        throttle_min_deg=THROTTLE_DEG[0],
        throttle_max_deg=THROTTLE_DEG[1],
    )


def _narrow_map(monkeypatch) -> None:
    lower = np.array([STAB_DEG[0] * _DEG, THROTTLE_DEG[0]])
    upper = np.array([STAB_DEG[1] * _DEG, THROTTLE_DEG[1]])
    monkeypatch.setattr(ActionMap, "of", classmethod(lambda cls, airframe: cls(lower, upper)))


def _fly(policy_name: str | None, airframe=None) -> np.ndarray:
    """Observations and actuator positions of a short climb (random actions without a policy)."""
    kwargs = {} if airframe is None else {"airframe": airframe}
    env = gym.make(CLIMB_ID, **kwargs)
    obs, _ = env.reset(seed=0)
    policy = make_policy(policy_name, CLIMB_ID, env) if policy_name else None
    rng = np.random.default_rng(0)
    rows = []
    for _ in range(STEPS):
        if policy is None:
            action = rng.uniform(-1.5, 1.5, size=2)
        else:
            action, _ = policy.predict(obs, deterministic=True)
        obs, _, terminated, truncated, _ = env.step(action)
        core = env.unwrapped.core
        rows.append(np.concatenate([obs, core.flights[0, FLIGHT.actuator]]))
        if terminated or truncated:
            break
    return np.array(rows)


@pytest.mark.parametrize("policy_name", [None, *SCRIPTED])
def test_actuator_limits_have_one_owner(monkeypatch, policy_name):
    with monkeypatch.context() as patch:
        _narrow_map(patch)
        patched = _fly(policy_name)
    narrow = _fly(policy_name, _narrow_airframe())
    shipped = _fly(policy_name)
    np.testing.assert_array_equal(patched, narrow)
    u = narrow[:, -2:]
    assert np.all(u[:, 0] >= STAB_DEG[0] * _DEG - 1e-12) and np.all(u[:, 0] <= STAB_DEG[1] * _DEG)
    assert np.all(u[:, 1] >= THROTTLE_DEG[0]) and np.all(u[:, 1] <= THROTTLE_DEG[1])
    if policy_name is None:  # random actions reach the limits: the flights differ from the shipped
        assert not np.array_equal(narrow, shipped)


def test_vector_env_follows_the_action_map(monkeypatch):
    _narrow_map(monkeypatch)
    venv = make_vector_env(2, env_id=CLIMB_ID)
    venv.reset(seed=0)
    venv.step(np.array([[1.0, 1.0], [-1.0, -1.0]]))
    u = venv.core.flights[:, FLIGHT.actuator]
    np.testing.assert_allclose(u[0], [STAB_DEG[1] * _DEG, THROTTLE_DEG[1]], rtol=0, atol=1e-12)
    np.testing.assert_allclose(u[1], [STAB_DEG[0] * _DEG, THROTTLE_DEG[0]], rtol=0, atol=1e-12)
    assert action_module.ActionMap.of(load_airframe()).upper[1] == THROTTLE_DEG[1]


_PROBE = """
import gymnasium as gym, json
import lucontrol_env
from lucontrol_env.envs.vector_env import make_vector_env
env = gym.make("LuClimb-v0")
venv = make_vector_env(2, env_id="LuClimb-v0")
print(json.dumps({
    "single": env.unwrapped.control_dt_s,
    "vector": venv.control_dt_s,
}))
"""


def test_default_control_interval_has_one_owner(tmp_path):
    """Edit DEFAULT_CONTROL_DT_S in a copy of the sources: the envs, the policies flying the env
    default and the command line all take the new interval."""
    for package in ("lucontrol_env", "baselines", "benchmarks"):
        shutil.copytree(
            REPO / package, tmp_path / package, ignore=shutil.ignore_patterns("__pycache__")
        )
    config = tmp_path / "lucontrol_env" / "envs" / "config.py"
    text = config.read_text()
    assert "DEFAULT_CONTROL_DT_S = 0.02\n" in text
    config.write_text(
        text.replace("DEFAULT_CONTROL_DT_S = 0.02\n", "DEFAULT_CONTROL_DT_S = 0.04\n")
    )
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    env.pop("LUCONTROL_DEBUG", None)
    probe = subprocess.run(
        [sys.executable, "-c", _PROBE], capture_output=True, text=True, env=env, cwd=tmp_path,
        timeout=600,
    )  # fmt: skip
    assert probe.returncode == 0, probe.stderr
    seen = json.loads(probe.stdout.strip().splitlines()[-1])
    assert seen == {"single": 0.04, "vector": 0.04}
    fly = subprocess.run(
        [sys.executable, "-m", "benchmarks.cli", "fly", "LuChallenge1-v0", "--policy", "trim-hold",
         "--json"],
        capture_output=True, text=True, env=env, cwd=tmp_path, timeout=600,
    )  # fmt: skip
    assert fly.returncode == 0, fly.stderr
    result = json.loads(fly.stdout)
    assert result["control_dt_s"] == 0.04, result


_FLY_ALL = """
import json, sys
import gymnasium as gym
import lucontrol_env
from baselines.registry import make_policy
from lucontrol_env.sim.observation import OBS_SLICES
out = {"time_slice": [OBS_SLICES["time"].start, OBS_SLICES["time"].stop]}
for env_id in ("LuClimb-v0", "LuChallenge1-v0"):
    for name in %r:
        if name == "open-loop" and env_id != "LuClimb-v0":
            continue  # only the climb's reference stores its controls
        env = gym.make(env_id)
        obs, _ = env.reset(seed=0)
        policy = make_policy(name, env_id, env)
        for _ in range(%d):
            obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
            if terminated or truncated:
                break
        out[f"{env_id} {name}"] = [info["E_max_ft"], info["E_bar_ft"], env.unwrapped.state.tolist()]
print(json.dumps(out))
"""
LAYOUT_POLICIES = ("trim-hold", "open-loop", "lu1", "lu3", "lu3-qp", "lu3-gamma", "nmpc")


def _fly_all(root: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(root)}
    env.pop("LUCONTROL_DEBUG", None)
    p = subprocess.run(
        [sys.executable, "-c", _FLY_ALL % (LAYOUT_POLICIES, 150)], capture_output=True,
        text=True, env=env, cwd=root, timeout=900,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_observation_layout_has_one_owner(tmp_path):
    """Move the time and progress entries to the front of the observation in a copy of the
    sources: the env writes the new layout and every scripted policy, reading the observation by
    name, flies exactly the flights it flies on the shipped layout."""
    for package in ("lucontrol_env", "baselines", "benchmarks"):
        shutil.copytree(
            REPO / package, tmp_path / package, ignore=shutil.ignore_patterns("__pycache__")
        )
    module = tmp_path / "lucontrol_env" / "sim" / "observation.py"
    text = module.read_text()
    old = '    [("state", N_STATE),'
    assert old in text
    text = text.replace(old, '    [("time", 1), ("progress", 1), ("state", N_STATE),')
    text = text.replace(
        '("previous_action", 2),\n     ("time", 1), ("progress", 1)]', '("previous_action", 2)]'
    )
    module.write_text(text)
    moved = _fly_all(tmp_path)
    shipped = _fly_all(REPO)
    assert moved.pop("time_slice") == [0, 1] and shipped.pop("time_slice") == [38, 39]
    assert moved == shipped
