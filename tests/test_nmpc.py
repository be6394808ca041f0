"""The NMPC policy: it flies a gentle task within the Challenge limits, on the policy interface."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import lucontrol_env  # noqa: F401
from baselines.registry import make_policy
from lucontrol_env.envs.rollout import fly

#: 4 s of a 60 ft climb with tau_h = 3 s at 20,000 ft, Mach 0.8.
GENTLE = dict(h0_ft=20000.0, mach0=0.8, hf_ft=20060.0, machf=0.8, tau_h_s=3.0, duration_s=4.0)


@pytest.fixture(scope="module")
def gentle_flight():
    env = gym.make("LuPointToPoint-v0", control_dt_s=0.1, **GENTLE)
    policy = make_policy("nmpc", "LuPointToPoint-v0", env)
    return fly(env, policy), policy


def test_nmpc_flies_a_gentle_task_within_the_limits(gentle_flight):
    record, policy = gentle_flight
    m = record.metrics
    assert m["finished"]
    assert m["E_max_ft"] <= 50.0
    assert m["max_mach_error"] <= 0.01
    # It climbs: the altitude at the end is near the reference, above the start.
    assert record.state[-1, 4] > GENTLE["h0_ft"] + 0.5 * (GENTLE["hf_ft"] - GENTLE["h0_ft"]) * 0.5
    assert len(policy.step_times_s) == 40 and all(t > 0.0 for t in policy.step_times_s)


def test_nmpc_takes_a_batch_and_returns_actions_in_range():
    env = gym.make("LuPointToPoint-v0", control_dt_s=0.1, **GENTLE)
    policy = make_policy("nmpc", "LuPointToPoint-v0", env)
    obs, _ = env.reset(seed=0)
    batch = np.stack([obs, obs])
    action, state = policy.predict(batch, episode_start=np.array([True, True]))
    assert action.shape == (2, 2) and action.dtype == np.float32 and state is None
    assert np.all(np.abs(action) <= 1.0)
    np.testing.assert_allclose(action[0], action[1])
    single, _ = policy.predict(obs)
    assert single.shape == (2,)


def test_nmpc_without_the_env_previews_eq37_from_the_observation():
    from baselines.nmpc import NMPCPolicy
    from lucontrol_env.sim.observation import decode_observation

    env = gym.make("LuPointToPoint-v0", **GENTLE)
    obs, _ = env.reset(seed=0)
    blind = NMPCPolicy()  # no reference: extrapolates Eq. 37 from s, s_dot, s_ddot
    d = decode_observation(obs)

    class Row:
        reference, reference_dot, reference_ddot = d.reference, d.reference_dot, d.reference_ddot

    preview = blind._preview(Row, 0.0)
    inside = blind.node_time_s <= GENTLE["duration_s"]  # the env's table ends with the task
    truth = np.array([env.unwrapped.reference.at(t)[0][4] for t in blind.node_time_s[inside]])
    np.testing.assert_allclose(preview[inside, 0], truth, atol=0.5)


def test_nmpc_refuses_a_bad_horizon():
    from baselines.nmpc import NMPCPolicy

    with pytest.raises(ValueError, match="horizon_s"):
        NMPCPolicy(horizon_s=(0.1, -1.0))
