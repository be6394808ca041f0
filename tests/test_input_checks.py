"""Inputs a user gave that used to pass without a word, or fail with a message that did not name
them: each is refused in one line naming the value and what is allowed (or, for NumPy seeds,
accepted), through the Python API as the user called it, and a refusal changes nothing."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import lucontrol_env  # noqa: F401  (registers the ids)
from lucontrol_env.envs.config import MAX_CONTROL_DT_S, MIN_CONTROL_DT_S
from lucontrol_env.envs.vector_env import make_vector_env
from lucontrol_env.model.wind import WIND_TABLE, WindProfile
from lucontrol_env.tasks.catalog import TASKS

INCREMENTAL_IDS = [t.incremental_id for t in TASKS]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"wind": "paper"},
        {"perturbation": {"velocity_fps": 10.0}},
        {"aero_scale": 1.2},
        {"wind": "paper", "perturbation": {"alpha_deg": 1.0}, "aero_scale": 0.8},
    ],
)
def test_randomisation_with_an_explicit_scenario_is_refused(kwargs: dict) -> None:
    with pytest.raises(ValueError, match="draws the perturbation, wind and aero scale") as err:
        gym.make("LuClimb-v0", randomisation="paper", **kwargs)
    message = str(err.value)
    assert "\n" not in message and all(k in message for k in kwargs)
    env = gym.make("LuClimb-v0", randomisation="paper")  # alone it still flies
    env.reset(seed=0, options=kwargs)  # and per episode the same values are options


def test_incremental_ids_refuse_nan_and_inf_actions() -> None:
    assert len(INCREMENTAL_IDS) == 5
    for env_id in INCREMENTAL_IDS:
        env = gym.make(env_id)
        env.reset(seed=0)
        before = np.array(env.unwrapped.state, copy=True)
        for bad in ([np.inf, 0.0], [0.0, -np.inf], [np.nan, 0.0]):
            with pytest.raises(ValueError, match="action contains NaN or infinity"):
                env.step(np.array(bad))
        assert np.array_equal(env.unwrapped.state, before), "a refused action flew"
        env.step(np.zeros(2))  # a finite action still flies


@pytest.mark.parametrize("dt", [5e-324, 1e-300, 0.5 * MIN_CONTROL_DT_S, 0.0, -0.02, 1.5, np.inf])
def test_control_interval_out_of_range_is_refused(dt: float) -> None:
    with pytest.raises(
        ValueError, match=r"control_dt_s must be a number of seconds in \[0.0001, 1\]"
    ):
        gym.make("LuClimb-v0", control_dt_s=dt)


def test_shortest_control_interval_gives_a_bounded_episode() -> None:
    env = gym.make("LuClimb-v0", control_dt_s=MIN_CONTROL_DT_S).unwrapped
    assert env.max_episode_steps == round(env.reference.duration_s / MIN_CONTROL_DT_S) < 10**6
    assert gym.make("LuClimb-v0", control_dt_s=MAX_CONTROL_DT_S).unwrapped.control_dt_s == 1.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"control_dt_s": True}, "control_dt_s must be a number of seconds"),
        ({"control_dt_s": np.bool_(True)}, "control_dt_s must be a number of seconds"),
        ({"aero_scale": True}, "aero_scale must be one number or three"),
        ({"aero_scale": [True, 1.0, 1.0]}, "aero_scale must be one number or three"),
    ],
)
def test_bools_are_not_numbers(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        gym.make("LuClimb-v0", **kwargs)


@pytest.mark.parametrize(
    ("profile", "message"),
    [
        (WindProfile(7, np.array([0.0, 1.0]), np.zeros(2)), "WindProfile kind must be 0"),
        (WindProfile(True, np.array([0.0, 1.0]), np.zeros(2)), "WindProfile kind must be 0"),
        (WindProfile(WIND_TABLE, np.array([0.0]), np.array([5.0])), "at least two altitudes"),
        (WindProfile(WIND_TABLE, np.array([5.0, 0.0]), np.zeros(2)), "strictly ascending"),
        (WindProfile(WIND_TABLE, np.array([0.0, 1.0]), np.array([0.0, np.nan])), "finite"),
    ],
)
def test_a_wind_profile_built_by_hand_is_checked(profile: WindProfile, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        gym.make("LuClimb-v0", wind=profile)
    env = gym.make("LuClimb-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.reset(options={"wind": profile})


def test_a_good_wind_profile_built_by_hand_flies_as_the_same_table_given_as_pairs() -> None:
    alt, wind = np.array([0.0, 5000.0, 20000.0]), np.array([10.0, -20.0, 30.0])
    a = gym.make("LuClimb-v0", wind=WindProfile(WIND_TABLE, alt, wind))
    b = gym.make("LuClimb-v0", wind=list(zip(alt.tolist(), wind.tolist(), strict=True)))
    obs_a, _ = a.reset(seed=0)
    obs_b, _ = b.reset(seed=0)
    for _ in range(50):
        obs_a, *_ = a.step(np.array([0.1, 0.5]))
        obs_b, *_ = b.step(np.array([0.1, 0.5]))
    assert np.array_equal(obs_a, obs_b)


@pytest.mark.parametrize(
    ("seed", "message"),
    [
        (1.0, "got 1.0"),
        ([1.5, 2.5], "seed 0 is 1.5"),
        ([1, True], "seed 1 is True"),
        ([1, 2, 3], "got 3 seeds"),
        (-1, "got -1"),
        ("3", "got '3'"),
    ],
)
def test_vector_reset_names_a_bad_seed_and_changes_nothing(seed: object, message: str) -> None:
    venv = make_vector_env(2, env_id="LuClimb-v0", randomisation="paper")
    venv.reset(seed=0)
    before = np.array(venv.state, copy=True)
    with pytest.raises(ValueError, match="seed must be None, a non-negative integer") as err:
        venv.reset(seed=seed)
    assert message in str(err.value)
    assert np.array_equal(venv.state, before)


def test_vector_reset_names_a_list_of_options() -> None:
    venv = make_vector_env(2, env_id="LuClimb-v0")
    with pytest.raises(ValueError, match=r"reset options must be one dict .* \(not one per env"):
        venv.reset(options=[{"wind": "paper"}, {}])


def test_numpy_integer_seeds_work_in_the_single_env_as_in_the_vector_env() -> None:
    single = gym.make("LuClimb-v0", randomisation="paper")
    obs_np, _ = single.reset(seed=np.int64(11))
    obs_int, _ = single.reset(seed=11)
    assert np.array_equal(obs_np, obs_int)
    venv = make_vector_env(1, env_id="LuClimb-v0", randomisation="paper")
    obs_v, _ = venv.reset(seed=np.int64(11))
    assert np.array_equal(obs_v[0], obs_int)
    with pytest.raises(ValueError, match="seed must be None or a non-negative integer; got 1.5"):
        single.reset(seed=1.5)
