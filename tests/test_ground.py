"""The ``ground_altitude_ft`` option: the default ground, another ground, and no ground."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import lucontrol_env  # noqa: F401
from lucontrol_env.model.state import IH, STATE_LOWER
from lucontrol_env.sim.kernel import GROUND_ALTITUDE_FT

DIVE = np.array([1.0, -1.0], dtype=np.float32)  # full nose-down stabilator, idle


def _fly(env, action):
    env.reset(seed=0, options={"perturbation": {"theta_deg": -5.0}})
    for _ in range(env.unwrapped.max_episode_steps):
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return info
    raise AssertionError("the episode did not end")


def test_default_ground_is_the_runway() -> None:
    env = gym.make("LuClimb-v0")
    assert env.unwrapped.ground_altitude_ft == GROUND_ALTITUDE_FT
    info = _fly(env, DIVE)
    assert info["episode_metrics"]["crashed"]
    assert info["termination_reason"].startswith("crash")


def test_no_ground_flies_below_the_start_until_the_envelope() -> None:
    env = gym.make("LuClimb-v0", ground_altitude_ft=None)
    info = _fly(env, DIVE)
    metrics = info["episode_metrics"]
    assert not metrics["crashed"] and metrics["departed"]
    assert env.unwrapped._x[IH] < GROUND_ALTITUDE_FT
    assert env.unwrapped._x[IH] <= STATE_LOWER[IH] + 1e-9 or metrics["departed"]


def test_a_higher_ground_ends_the_flight_earlier() -> None:
    low = _fly(gym.make("LuClimb-v0"), DIVE)["episode_metrics"]["time_flown_s"]
    high = _fly(gym.make("LuClimb-v0", ground_altitude_ft=-10.0), DIVE)
    assert high["episode_metrics"]["crashed"]
    assert high["episode_metrics"]["time_flown_s"] < low


def test_vector_env_keeps_the_ground_of_its_template() -> None:
    single = gym.make("LuClimb-v0", ground_altitude_ft=None)
    vec = gym.make_vec(
        "LuClimb-v0", num_envs=2, vectorization_mode="vector_entry_point", ground_altitude_ft=None
    )
    obs_s, _ = single.reset(seed=3, options={"perturbation": {"theta_deg": -5.0}})
    obs_v, _ = vec.reset(seed=3, options={"perturbation": {"theta_deg": -5.0}})
    for _ in range(200):
        obs_s, *_ = single.step(DIVE)
        obs_v, *_ = vec.step(np.stack([DIVE, DIVE]))
    np.testing.assert_array_equal(obs_v[0], obs_s)


@pytest.mark.parametrize("bad", ["low", float("nan"), 1e6, -1e6])
def test_bad_ground_is_refused(bad) -> None:
    with pytest.raises(ValueError, match="ground_altitude_ft"):
        gym.make("LuClimb-v0", ground_altitude_ft=bad)
