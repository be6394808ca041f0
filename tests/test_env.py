"""The environments against Gymnasium's and Stable-Baselines3's checkers, and their documented API."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import lucontrol_env
from lucontrol_env.model.state import IH, IV
from lucontrol_env.sim.observation import OBS_DIM, decode_observation

DEG = np.pi / 180


@pytest.mark.parametrize("env_id", lucontrol_env.ENV_IDS)
def test_gymnasium_checker(env_id):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id).unwrapped
    check_env(env, skip_render_check=True)


@pytest.mark.parametrize("env_id", lucontrol_env.ENV_IDS)
def test_sb3_checker_without_warnings(env_id):
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(gym.make(env_id).unwrapped, warn=True)
    messages = [str(w.message) for w in caught if "stable_baselines3" in (w.filename or "")]
    assert messages == []


def test_observation_decodes_to_physical_state():
    env = gym.make("LuChallenge1-v0")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (OBS_DIM,) and obs.dtype == np.float32
    dec = decode_observation(obs)
    base = env.unwrapped
    np.testing.assert_allclose(dec.state, base.state, rtol=1e-6, atol=1e-6)
    s, sd, _ = base.reference.at(0.0)
    np.testing.assert_allclose(dec.reference, s, rtol=1e-6, atol=1e-5)
    np.testing.assert_allclose(dec.reference_dot, sd, rtol=1e-5, atol=1e-5)
    assert dec.time_s == 0.0
    assert dec.mask[IH] == 1.0 and dec.mask[IV] == 1.0


def test_episode_end_metrics_and_truncation():
    env = gym.make("LuChallenge1-v0", control_dt_s=0.1)
    env.reset(seed=0)
    base = env.unwrapped
    hold = base._prev_action.copy().astype(np.float32)
    steps = 0
    while True:
        _, reward, terminated, truncated, info = env.step(hold)
        steps += 1
        assert np.isfinite(reward)
        if terminated or truncated:
            break
    m = info["episode_metrics"]
    for key in ("E_max_ft", "E_bar_ft", "max_mach_error", "within_challenge_limits", "crashed"):
        assert key in m
    if truncated:
        assert steps == base.max_episode_steps
        assert m["time_flown_s"] == pytest.approx(base.reference.duration_s)
    assert m["E_max_ft"] >= m["E_bar_ft"] >= 0.0


def test_crash_terminates_with_reason():
    env = gym.make("LuChallenge1-v0", perturbation={"theta_deg": -60.0, "alpha_deg": 0.0})
    env.reset(seed=0)
    nose_down_idle = np.array([1.0, -1.0], dtype=np.float32)
    for _ in range(10000):
        _, reward, terminated, truncated, info = env.step(nose_down_idle)
        if terminated or truncated:
            break
    assert terminated
    assert info["termination_reason"].startswith(("crash", "departure"))
    assert info["episode_metrics"]["crashed"] or info["episode_metrics"]["departed"]
    assert reward < 0.0


def test_reward_terms_in_info_sum_to_reward():
    env = gym.make("LuChallenge1-v0")
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.array([0.1, 0.2], dtype=np.float32))
    total = (
        0.6 * info["reward_altitude"]
        + 0.2 * info["reward_pitch"]
        + 0.2 * info["reward_velocity"]
        + info["reward_smoothness"]
        + info["reward_terminal"]
    )
    assert reward == pytest.approx(total)


@pytest.mark.parametrize(
    "action", [np.array([np.nan, 0.0]), np.array([0.0, np.inf]), np.zeros(3), np.zeros((2, 2))]
)
def test_bad_actions_raise(action):
    env = gym.make("LuChallenge1-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(action)


def test_out_of_range_actions_are_clipped_and_counted():
    env = gym.make("LuChallenge1-v0").unwrapped
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([3.0, -2.0]))
    assert info["clipped_actions"] == 2
    np.testing.assert_allclose(env._prev_action, [1.0, -1.0])


@pytest.mark.parametrize(
    "kwargs",
    [
        {"perturbation": {"speed": 3.0}},
        {"perturbation": {"velocity_fps": float("nan")}},
        {"wind": "hurricane"},
        {"aero_scale": 5.0},
        {"control_dt_s": -0.1},
        {"control_dt_s": 0.0},
        {"render_mode": "svg"},
        {"randomisation": "everything"},
    ],
)
def test_bad_env_arguments_raise(kwargs):
    with pytest.raises(ValueError):
        gym.make("LuChallenge1-v0", **kwargs)


@pytest.mark.parametrize(
    "kwargs",
    [{"duration_s": -5.0}, {"mach0": 5.0}, {"h0_ft": -100.0}, {"tau_theta_s": 0.0}],
)
def test_physically_meaningless_tasks_raise(kwargs):
    with pytest.raises(ValueError):
        gym.make("LuPointToPoint-v0", **kwargs)


def test_unknown_reset_option_raises():
    env = gym.make("LuChallenge1-v0").unwrapped
    with pytest.raises(ValueError, match="allowed"):
        env.reset(options={"gust": 1.0})


def test_wind_lowers_initial_airspeed_by_the_tail_wind():
    calm = gym.make("LuChallenge1-v0").unwrapped
    windy = gym.make("LuChallenge1-v0", wind=[(0.0, 40.0), (50000.0, 40.0)]).unwrapped
    calm.reset(seed=0)
    windy.reset(seed=0)
    assert windy.state[IV] == pytest.approx(calm.state[IV] - 40.0)


def test_randomisation_is_seeded():
    env = gym.make("LuChallenge1-v0", randomisation="paper").unwrapped
    a = env.reset(seed=3)[1]
    b = env.reset(seed=3)[1]
    c = env.reset(seed=4)[1]

    def exact(info):  # arrays (the aero scale) compared by their bytes
        return repr({k: v.tobytes() if isinstance(v, np.ndarray) else v for k, v in info.items()})

    assert exact(a) == exact(b)
    assert exact(a) != exact(c)


def test_rgb_render_frame():
    env = gym.make("LuChallenge1-v0", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.action_space.sample())
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3


def test_perturbation_moves_initial_state():
    env = gym.make(
        "LuChallenge1-v0", perturbation={"altitude_ft": 200.0, "alpha_deg": -5.0}
    ).unwrapped
    ref = env.reference.initial_state
    env.reset(seed=0)
    assert env.state[IH] == pytest.approx(ref[IH] + 200.0)
    assert env.state[1] == pytest.approx(ref[1] - 5 * DEG)
