"""Property-based tests (Hypothesis) over every environment and the model's look-ups.

Random action sequences, perturbations within and beyond the documented ranges, random control
rates, wind and aerodynamic scale; the invariants:

* every observation is finite, float32 and inside the declared observation space, every reward
  finite;
* every episode runs to the end of its reference (truncated) or terminates with a named reason;
* a perturbation beyond its documented range is a ValueError naming the key;
* no thrust from nothing: with idle throttle and level attitude the aircraft decelerates, and the
  specific energy ``E_s = h + V^2 / (2 g)`` never rises faster than the available thrust power
  ``V T / W`` allows.

The table look-ups' edges: ``tests/test_properties_tables.py``. Example counts and episode
lengths are kept modest; the whole file runs in well under a minute.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import lucontrol_env
from lucontrol_env.model.airframe import (
    G_FPS2,
    load_airframe,
    thrust_lbf,
)
from lucontrol_env.model.atmosphere import speed_of_sound_fps
from lucontrol_env.model.dynamics import state_derivative_nominal
from lucontrol_env.model.interp import locate
from lucontrol_env.model.state import IALPHA, IH, ITHETA, IV, STATE_LOWER, STATE_UPPER
from lucontrol_env.model.trim import solve_trim
from lucontrol_env.sim.kernel import STATUS_REASONS
from lucontrol_env.tasks.climb_data import CLIMB_FILE
from lucontrol_env.tasks.scenarios import PERTURBATION_KEYS

ENV_IDS = [e for e in lucontrol_env.ENV_IDS if e != "LuClimb-v0" or CLIMB_FILE.exists()]
AIRFRAME = load_airframe()
M = AIRFRAME.arrays
DEG = math.pi / 180.0
REASONS = {r for r in STATUS_REASONS.values() if r} | {"end of reference"}

FAST = settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
QUICK = settings(max_examples=100, deadline=None)


# ------------------------------------------------------------------------------ strategies
def _within(key: str) -> st.SearchStrategy[float]:
    limit = PERTURBATION_KEYS[key][2]
    return st.floats(-limit, limit, allow_nan=False)


perturbations = st.lists(st.sampled_from(sorted(PERTURBATION_KEYS)), unique=True).flatmap(
    lambda keys: st.fixed_dictionaries({k: _within(k) for k in keys})
)
#: Small perturbations (the paper's Table 1-2 magnitudes), which mostly give flyable starts.
small_perturbations = st.fixed_dictionaries(
    {},
    optional={
        "velocity_fps": st.floats(-80, 80),
        "alpha_deg": st.floats(-5, 5),
        "theta_deg": st.floats(-5, 5),
        "q_deg_s": st.floats(-8, 8),
        "altitude_ft": st.floats(-200, 200),
    },
)
winds = st.one_of(
    st.none(),
    st.just("paper"),
    st.lists(st.floats(-100, 100), min_size=2, max_size=5).map(
        lambda w: [(i * 15000.0, v) for i, v in enumerate(w)]
    ),
)
aero_scales = st.one_of(
    st.none(),
    st.floats(0.3, 2.0),
    st.tuples(st.floats(0.3, 2.0), st.floats(0.3, 2.0), st.floats(0.3, 2.0)).map(list),
)
control_dts = st.one_of(
    st.sampled_from([0.02, 0.05, 0.1, 0.25, 0.5, 1.0]), st.floats(0.02, 1.0, allow_nan=False)
)
#: Piecewise-constant action sequences (some entries beyond [-1, 1], which the env clips).
action_plans = st.lists(
    st.tuples(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5), st.integers(1, 60)),
    min_size=1,
    max_size=12,
)


def _actions(plan):
    """Cycle through the plan's (stabilator, throttle, hold-steps) segments forever."""
    while True:
        for a0, a1, hold in plan:
            a = np.array([a0, a1], dtype=np.float32)
            for _ in range(hold):
                yield a


def fly_checked(env, plan, max_steps: int | None = None) -> tuple[int, dict]:
    """Fly ``env`` (already reset) with ``plan`` to the end, checking every step's invariants.

    Returns:
        The number of steps and the final info.
    """
    space = env.observation_space
    steps = 0
    for action in _actions(plan):
        obs, reward, terminated, truncated, info = env.step(action)
        steps += 1
        assert obs.dtype == np.float32 and obs.shape == space.shape
        assert np.all(np.isfinite(obs)), obs
        assert space.contains(obs), obs
        assert math.isfinite(reward)
        assert all(math.isfinite(v) for k, v in info.items() if k.startswith("reward_"))
        assert np.all(np.isfinite(env.unwrapped.state))
        if terminated or truncated:
            return steps, _check_episode_end(env.unwrapped, steps, terminated, truncated, info)
        assert max_steps is None or steps < max_steps, "the episode did not end"
    raise AssertionError("unreachable")


def _check_episode_end(base, steps: int, terminated: bool, truncated: bool, info: dict) -> dict:
    assert terminated != truncated
    reason = info["termination_reason"]
    assert reason in REASONS
    metrics = info["episode_metrics"]
    assert metrics["reason"] == reason
    if truncated:
        assert reason == "end of reference"
        assert steps == base.max_episode_steps
        assert metrics["finished"] and not metrics["crashed"] and not metrics["departed"]
    else:
        assert reason != "end of reference"
        assert metrics["crashed"] == reason.startswith("crash")
        assert metrics["departed"] == reason.startswith("departure")
        assert steps <= base.max_episode_steps
    for key in ("E_max_ft", "E_bar_ft", "max_mach_error", "time_flown_s"):
        assert math.isfinite(metrics[key]) and metrics[key] >= 0.0, (key, metrics[key])
    assert metrics["E_max_ft"] >= metrics["E_bar_ft"] - 1e-9
    assert metrics["time_flown_s"] == pytest.approx(steps * base.control_dt_s)
    return info


def make(env_id: str, **kwargs):
    return gym.make(env_id, **kwargs).unwrapped


_REFERENCES: dict = {}


def _reference(env_id: str):
    """The env's reference, built once per id."""
    if env_id not in _REFERENCES:
        _REFERENCES[env_id] = make(env_id).reference
    return _REFERENCES[env_id]


# ------------------------------------------------------------------------------ episodes
@pytest.mark.parametrize("env_id", ENV_IDS)
@FAST
@given(
    plan=action_plans,
    dt=control_dts,
    options=st.fixed_dictionaries(
        {"perturbation": small_perturbations, "wind": winds, "aero_scale": aero_scales}
    ),
    seed=st.integers(0, 2**31 - 1),
)
def test_random_flights_keep_every_invariant(env_id, plan, dt, options, seed):
    env = make(env_id, control_dt_s=dt)
    try:
        obs, _ = env.reset(seed=seed, options=options)
    except ValueError as exc:  # a start outside the envelope is refused, with the reason
        assert "not flyable" in str(exc)
        return
    assert env.observation_space.contains(obs)
    fly_checked(env, plan, max_steps=env.max_episode_steps + 1)


@pytest.mark.parametrize("env_id", ENV_IDS)
@FAST
@given(perturbation=perturbations, seed=st.integers(0, 1000))
def test_any_documented_perturbation_starts_or_is_refused_with_the_reason(
    env_id, perturbation, seed
):
    env = make(env_id, control_dt_s=0.5, perturbation=perturbation)
    try:
        obs, info = env.reset(seed=seed)
    except ValueError as exc:
        assert "not flyable" in str(exc) and any(r in str(exc) for r in REASONS)
        return
    assert env.observation_space.contains(obs)
    assert set(info["perturbation"]) == set(PERTURBATION_KEYS)
    for key, value in perturbation.items():
        assert info["perturbation"][key] == value
    fly_checked(env, [(0.0, 0.0, 1)], max_steps=env.max_episode_steps + 1)


@FAST
@given(
    key=st.sampled_from(sorted(PERTURBATION_KEYS)),
    factor=st.floats(1.0001, 1e6),
    sign=st.sampled_from([-1.0, 1.0]),
    where=st.sampled_from(["constructor", "reset"]),
)
def test_perturbation_beyond_its_range_names_the_key(key, factor, sign, where):
    value = sign * factor * PERTURBATION_KEYS[key][2]
    with pytest.raises(ValueError, match=rf"perturbation {key}=.*outside the allowed range"):
        if where == "constructor":
            make("LuChallenge1-v0", perturbation={key: value})
        else:
            make("LuChallenge1-v0").reset(options={"perturbation": {key: value}})


@FAST
@given(key=st.sampled_from(sorted(PERTURBATION_KEYS)), value=st.sampled_from([math.nan, math.inf]))
def test_non_finite_perturbation_names_the_key(key, value):
    with pytest.raises(ValueError, match=rf"perturbation {key}="):
        make("LuChallenge1-v0", perturbation={key: value})


@QUICK
@given(
    dt=st.one_of(
        st.floats(max_value=0.0),
        st.floats(min_value=1.0, exclude_min=True),
        st.just(math.nan),
    )
)
def test_control_rate_outside_its_range_is_refused(dt):
    with pytest.raises(ValueError, match="control_dt_s"):
        make("LuChallenge1-v0", control_dt_s=dt)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_a_good_flight_runs_to_the_end_of_the_reference(env_id):
    """Trimmed tasks: hold the start controls. The climb: replay its stored controls u*(t) at the
    reference's own interval (its states are a flight of the model under them)."""
    ref = _reference(env_id)
    env = make(env_id, control_dt_s=ref.dt_s if ref.control is not None else 0.1)
    env.reset(seed=0)
    if ref.control is None:
        plan = [(float(env._prev_action[0]), float(env._prev_action[1]), 1)]
    else:
        lo, hi = AIRFRAME.control_lower, AIRFRAME.control_upper
        acts = 2.0 * (ref.control[:-1] - lo) / (hi - lo) - 1.0
        plan = [(float(a0), float(a1), 1) for a0, a1 in acts]
    steps, info = fly_checked(env, plan, max_steps=env.max_episode_steps + 1)
    assert info["termination_reason"] == "end of reference"
    assert steps == env.max_episode_steps


@FAST
@given(dt=control_dts)
def test_episode_length_follows_the_control_rate(dt):
    env = make("LuChallenge2-v0", control_dt_s=dt)
    env.reset(seed=0)
    assert env.max_episode_steps == math.ceil(env.reference.duration_s / dt - 1e-9)
    steps, _ = fly_checked(env, [(0.5, 0.2, 1)], max_steps=env.max_episode_steps + 1)
    assert steps <= env.max_episode_steps


@settings(max_examples=15, deadline=None)
@given(
    h0=st.floats(0, 50000),
    mach0=st.floats(0.3, 2.2),
    dh=st.floats(-3000, 3000),
    dmach=st.floats(-0.3, 0.3),
    tau_h=st.floats(0.5, 30),
    tau_v=st.floats(1.0, 60),
    tau_theta=st.floats(1.0, 60),
    duration=st.floats(5.0, 40.0),
    plan=action_plans,
)
def test_random_point_to_point_tasks(h0, mach0, dh, dmach, tau_h, tau_v, tau_theta, duration, plan):
    task = dict(
        h0_ft=h0,
        mach0=mach0,
        hf_ft=min(max(h0 + dh, 0.0), 60000.0),
        machf=min(max(mach0 + dmach, 0.2), 2.5),
        tau_h_s=tau_h,
        tau_v_s=tau_v,
        tau_theta_s=tau_theta,
        duration_s=duration,
    )
    try:
        env = make("LuPointToPoint-v0", control_dt_s=0.1, **task)
    except ValueError as exc:  # only an infeasible trim may refuse a task inside the ranges
        assert "no trimmed level flight" in str(exc)
        return
    try:
        env.reset(seed=0)
    except ValueError as exc:
        assert "not flyable" in str(exc)
        return
    fly_checked(env, plan, max_steps=env.max_episode_steps + 1)


# ------------------------------------------------------------------------------ energy
@settings(max_examples=30, deadline=None)
@given(altitude=st.floats(0, 50000), mach=st.floats(0.3, 2.2))
def test_idle_throttle_in_trimmed_level_flight_decelerates(altitude, mach):
    trim = solve_trim(AIRFRAME, altitude, mach)
    assume(trim.feasible)
    v = mach * speed_of_sound_fps(altitude)
    x = np.array([v, trim.alpha_deg * DEG, trim.alpha_deg * DEG, 0.0, altitude, 0.0])
    u = np.array([trim.stabilator_deg * DEG, AIRFRAME.throttle_min_deg])
    assert state_derivative_nominal(AIRFRAME, x, u)[IV] < 0.0


@QUICK
@given(
    altitude=st.floats(0, 30000),
    mach=st.floats(0.6, 2.4),
    alpha_deg=st.floats(0, 10),
    stab_deg=st.floats(-25, 15),
)
def test_idle_throttle_at_level_attitude_decelerates(altitude, mach, alpha_deg, stab_deg):
    """Level attitude (flight-path angle 0) at any ordinary angle of attack and stabilator, up to
    30,000 ft. Higher up the published F100 deck's idle net thrust grows against the thin air's
    drag (1,360 lbf per engine at 50,000 ft, Mach 0.6, 1.7 x scaled): at 50,000 ft, Mach 0.6 and
    zero-lift angle of attack an idling aircraft gains 2.8 ft/s^2, which
    ``test_idle_thrust_is_below_military_thrust_everywhere`` bounds instead."""
    v = mach * speed_of_sound_fps(altitude)
    x = np.array([v, alpha_deg * DEG, alpha_deg * DEG, 0.0, altitude, 0.0])
    u = np.array([stab_deg * DEG, AIRFRAME.throttle_min_deg])
    assert state_derivative_nominal(AIRFRAME, x, u)[IV] < 0.0


@QUICK
@given(altitude=st.floats(0, 70000), mach=st.floats(0, 2.5))
def test_idle_thrust_is_below_military_thrust_everywhere(altitude, mach):
    """(The published deck's idle exceeds its military thrust at 50,000 ft, Mach 0 - 1,860 against
    1,400 lbf - where the tables hold idle at military.)"""
    idle = thrust_lbf(M, AIRFRAME.throttle_min_deg, altitude, mach)
    military = thrust_lbf(M, 87.0, altitude, mach)
    assert idle <= military


def specific_energy_ft(x: np.ndarray) -> float:
    return float(x[IH] + x[IV] ** 2 / (2.0 * G_FPS2))


@pytest.mark.parametrize("env_id", [e for e in ENV_IDS if e != "LuClimb-v0"])  # not from trim
@FAST
@given(perturbation=small_perturbations, aero=st.floats(0.7, 1.3))
def test_idle_throttle_from_trim_loses_energy_every_step(env_id, perturbation, aero):
    """Hold the starting stabilator, close the throttle: E_s falls every step for 20 s.

    (The speed need not fall: with less lift the aircraft dives and trades height for speed; the
    pointwise properties above check the deceleration at level attitude.)
    """
    perturbation = {k: 0.25 * v for k, v in perturbation.items()}
    env = make(env_id, control_dt_s=0.1, perturbation=perturbation, aero_scale=aero)
    env.reset(seed=0)
    action = np.array([env._prev_action[0], -1.0], dtype=np.float32)
    e = specific_energy_ft(env.state)
    for _ in range(200):
        _, _, terminated, truncated, _ = env.step(action)
        assert not terminated
        e_new = specific_energy_ft(env.state)
        assert e_new < e
        e = e_new


def _thrust_bound_lbf(throttle_deg: float) -> float:
    """The most thrust the table gives at this throttle, over every altitude and Mach."""
    i, _ = locate(M.throttle_deg, throttle_deg)
    return float(max(M.thrust_lbf[i].max(), M.thrust_lbf[i + 1].max()))


@pytest.mark.parametrize("env_id", ENV_IDS)
@FAST
@given(plan=action_plans, aero=aero_scales, dt=st.sampled_from([0.05, 0.1, 0.5]))
def test_energy_never_rises_faster_than_thrust_power(env_id, plan, aero, dt):
    """dE_s/dt = V (T cos(alpha) - D) / W <= V T / W: no energy from the aerodynamics (no wind)."""
    env = make(env_id, control_dt_s=dt, aero_scale=aero)
    env.reset(seed=0)
    weight = AIRFRAME.weight_lbf
    lower, upper = AIRFRAME.control_lower, AIRFRAME.control_upper
    x = env.state
    for action in _actions(plan):
        throttle = lower[1] + 0.5 * (np.clip(action[1], -1, 1) + 1.0) * (upper[1] - lower[1])
        _, _, terminated, truncated, _ = env.step(action)
        x_new = env.state
        if terminated:
            break
        gain = specific_energy_ft(x_new) - specific_energy_ft(x)
        v_max = 1.05 * max(x[IV], x_new[IV])
        assert gain <= dt * v_max * _thrust_bound_lbf(throttle) / weight + 1e-6
        x = x_new
        if truncated:
            break


def test_level_attitude_state_used_above_is_inside_the_envelope():
    """The states of the idle-throttle properties are ordinary flight (sanity of the test)."""
    x = np.array([0.6 * speed_of_sound_fps(0.0), 10 * DEG, 10 * DEG, 0.0, 60000.0, 0.0])
    assert np.all(x >= STATE_LOWER) and np.all(x <= STATE_UPPER)
    assert x[ITHETA] - x[IALPHA] == 0.0
