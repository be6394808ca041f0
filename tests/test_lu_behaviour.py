"""Closed-loop behaviour of the Lu controllers: zero-error tracking, batching, SB3 evaluation."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import lucontrol_env  # noqa: F401
from baselines.lu import make_controller
from baselines.registry import make_policy, policy_names
from benchmarks.reproduction.flights import climb_available, model_flight_reference
from lucontrol_env.envs import LuFlightEnv
from lucontrol_env.envs.rollout import fly


def test_registered() -> None:
    names = policy_names()
    for n in ("lu1", "lu2", "lu3", "lu3-qp", "open-loop"):
        assert n in names


@pytest.mark.parametrize(("name", "limit_ft"), [("lu1", 1.0), ("lu2", 1.0), ("lu3", 10.0)])
def test_zero_initial_error_on_a_flight_of_the_model(name: str, limit_ft: float) -> None:
    """The reference is an open-loop flight of the nominal model (all six states, consistent
    derivatives); starting on it, h, V and theta controlled, the altitude error stays near zero.
    (The paper's statement is about its climb; LuClimb-v0 is tested below when it exists.)"""
    env = LuFlightEnv(model_flight_reference(duration_s=30.0), control_dt_s=0.02)
    pol = make_controller(name, "LuClimb-v0", env, controlled=("h", "V", "theta"))
    m = fly(env, pol).metrics
    assert m["finished"]
    assert m["E_max_ft"] < limit_ft


@pytest.mark.skipif(not climb_available()[0], reason="LuClimb-v0 reference not available yet")
def test_zero_initial_error_on_the_climb() -> None:
    env = gym.make("LuClimb-v0")
    m = fly(env, make_policy("lu3", "LuClimb-v0", env)).metrics
    assert m["finished"]
    assert m["E_max_ft"] < 0.01 * 50000.0


@pytest.mark.parametrize("name", ["lu1", "lu2", "lu3", "lu3-qp"])
def test_batch_equals_single(name: str) -> None:
    env = gym.make("LuChallenge2-v0")
    pol = make_controller(name, "LuChallenge2-v0", env)
    obs, _ = env.reset(seed=0)
    rows = []
    for _ in range(40):
        a, _ = pol.predict(obs)
        assert a.shape == (2,) and a.dtype == np.float32 and np.all(np.abs(a) <= 1)
        rows.append(obs)
        obs, *_ = env.step(a)
    batch = np.asarray(rows)
    single = np.asarray(
        [make_controller(name, "LuChallenge2-v0", env).predict(o)[0] for o in batch]
    )
    big = np.repeat(batch, 4, axis=0)  # >= 64 rows: the parallel kernel
    fresh = make_controller(name, "LuChallenge2-v0", env)
    out, _ = fresh.predict(big)
    assert out.shape == (160, 2)
    np.testing.assert_array_equal(out[::4], single)
    assert fresh.last_extras["delta_s"].shape == (160,)


def test_evaluate_policy_on_dummy_vec_env() -> None:
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([lambda: gym.make("LuChallenge1-v0") for _ in range(2)])
    pol = make_policy("lu3", "LuChallenge1-v0")
    mean, std = evaluate_policy(pol, venv, n_eval_episodes=2, deterministic=True)
    assert np.isfinite(mean) and np.isfinite(std)


def test_open_loop_needs_reference_controls() -> None:
    with pytest.raises(ValueError, match="no stored controls"):
        make_policy("open-loop", "LuChallenge1-v0")


def test_open_loop_replays_the_model_flight() -> None:
    from baselines.open_loop import OpenLoopPolicy

    ref = model_flight_reference(duration_s=10.0)
    env = LuFlightEnv(ref, control_dt_s=0.01)
    pol = OpenLoopPolicy(ref, 0.01, env.airframe.control_lower, env.airframe.control_upper)
    m = fly(env, pol).metrics
    assert m["finished"] and m["E_max_ft"] < 1.0


def test_delta_extras_and_filter() -> None:
    env = gym.make("LuChallenge1-v0")
    pol = make_controller("lu2", "LuChallenge1-v0", env, delta_filter_s=2.0)
    rec = fly(env, pol)
    d = rec.extras["delta_s"]
    assert d.shape == (rec.time_s.size - 1,)
    assert np.all((d >= 0.1) & (d <= 30.0))
