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


# ---------------------------------------------------------------- constraints, disturbance, QP
def _observations(n_steps: int = 25) -> np.ndarray:
    """Observations of one perturbed, windy climb flown by lu3 (any flight would do)."""
    env = gym.make("LuClimb-v0", control_dt_s=0.1)
    pilot = make_policy("lu3", "LuClimb-v0", env)
    obs, _ = env.reset(
        seed=3, options={"wind": "paper", "aero_scale": 0.8, "perturbation": {"theta_deg": 3.0}}
    )
    rows = [obs]
    for _ in range(n_steps - 1):
        obs, *_ = env.step(pilot.predict(obs)[0])
        rows.append(obs)
    return np.stack(rows)


def test_nmpc_action_depends_on_the_observation_alone():
    """The same observations give the same actions whatever the env's hidden draw is."""
    observations = _observations()
    hidden = (
        {},
        {"wind": "paper"},
        {"aero_scale": 0.7, "perturbation": {"altitude_ft": 800.0}},
        {"aero_scale": 1.3, "wind": "paper", "perturbation": {"velocity_fps": -60.0}},
    )
    flown = []
    for kwargs in hidden:
        env = gym.make("LuClimb-v0", control_dt_s=0.1, **kwargs)
        env.reset(seed=11)
        policy = make_policy("nmpc", "LuClimb-v0", env)
        start = np.ones(1, dtype=bool)
        actions = []
        for obs in observations:
            actions.append(policy.predict(obs[None], episode_start=start)[0][0])
            start = np.zeros(1, dtype=bool)
        flown.append(np.array(actions))
    for other in flown[1:]:
        np.testing.assert_array_equal(other, flown[0])
    # And it is not blind: the disturbance estimate moves the action on these (windy) flights.
    env = gym.make("LuClimb-v0", control_dt_s=0.1)
    plain = make_policy("nmpc", "LuClimb-v0", env)
    plain.drift.gain = 0.0
    start = np.ones(1, dtype=bool)
    blind = []
    for obs in observations:
        blind.append(plain.predict(obs[None], episode_start=start)[0][0])
        start = np.zeros(1, dtype=bool)
    assert not np.array_equal(np.array(blind), flown[0])


def test_drift_estimate_converges_to_a_constant_disturbance():
    from baselines.nmpc_disturbance import DRIFT_STATES, DriftEstimator
    from lucontrol_env.model.airframe import load_airframe
    from lucontrol_env.sim.linearise import propagate

    m = load_airframe().arrays
    truth = np.array([3.0, -0.01, 0.0, 0.05, 0.0, 0.0])  # ft/s^2, rad/s, -, rad/s^2
    estimator = DriftEstimator(m, gain=0.5)
    x = np.array([800.0, 0.05, 0.05, 0.0, 20000.0, 0.0])
    u = np.array([-0.02, 110.0])
    states = np.empty((2, 6))
    for k in range(30):
        w = estimator.update(0, 0.1 * k, x, u)
        # The truth: the prediction model itself (0.1 s steps) with a constant disturbance.
        propagate(m, x, u[None], np.array([0.1]), np.array([1]), truth, states)
        x = states[1].copy()
    idx = list(DRIFT_STATES)
    np.testing.assert_allclose(w[idx], truth[idx], rtol=1e-6, atol=1e-9)
    estimator.forget(0)
    assert not np.any(estimator.update(0, 0.0, x, u))  # a new episode starts from zero


@pytest.mark.parametrize("k_lift", [0.72, 1.0])
def test_lift_ratio_read_from_the_drift_estimate_finds_the_flights_lift(k_lift):
    """A flight with ``k_L`` times the nominal lift, observed every 0.1 s: the lift ratio that
    the alpha row's drift shows comes within 0.05 of ``k_L`` in 3 s, and the margin it sets
    counts on ``k_L`` of the pull-up."""
    from baselines.nmpc_constraints import StateLimits, lift_ratio, nominal_load_factor
    from baselines.nmpc_disturbance import DriftEstimator
    from lucontrol_env.model.airframe import load_airframe
    from lucontrol_env.model.integrate import simulate

    m = load_airframe().arrays
    u = np.array([-0.02, 110.0])
    x0 = np.array([800.0, 0.06, 0.06, 0.0, 15000.0, 0.0])
    flown = simulate(m, x0, np.tile(u, (30, 1)), 0.1, aero_scale=np.array([k_lift, 1.0, 1.0]))
    estimator = DriftEstimator(m, gain=0.3)
    for k, x in enumerate(flown):
        w = estimator.update(0, 0.1 * k, x, u)
    seen = lift_ratio(nominal_load_factor(m, flown[-1], u), w[1], flown[-1][0])
    assert seen == pytest.approx(k_lift, abs=0.05)
    limits = StateLimits(pull_up_g=2.0, pull_up_scales_with_lift=True)
    assert limits.ground_margin(seen)[1] == pytest.approx(
        StateLimits(pull_up_g=2.0 * seen).ground_margin()[1]
    )
    assert lift_ratio(0.1, w[1], flown[-1][0]) is None  # too little lift to tell
    with pytest.raises(ValueError, match="lift_ratio"):
        limits.ground_margin(0.2)


def test_penalised_qp_is_the_bounded_least_squares_without_rows_and_keeps_a_row():
    from scipy.optimize import lsq_linear

    from baselines.nmpc_qp import solve_penalised_qp

    rng = np.random.default_rng(0)
    jac, res = rng.normal(size=(12, 4)), rng.normal(size=12)
    lo, hi = -0.3 * np.ones(4), 0.3 * np.ones(4)
    free = solve_penalised_qp(jac, res, lo, hi, np.zeros((0, 4)), np.zeros(0))
    ref = lsq_linear(jac, -res, bounds=(lo, hi), method="bvls").x
    np.testing.assert_allclose(free, ref, atol=1e-8)
    # A row the free step violates (b >= 0 at dv = 0: kept hard): the step keeps it.
    row = np.sign(free)[None, :]
    kept = solve_penalised_qp(jac, res, lo, hi, row, np.array([0.1]))
    assert row @ kept <= 0.1 + 1e-8 < row @ free
    # A row no step inside the box can keep (b < 0: softened): the step does its best, the edge.
    best = solve_penalised_qp(jac, res, lo, hi, np.array([[1.0, 0, 0, 0]]), np.array([-1.0]))
    assert best[0] == pytest.approx(lo[0], abs=1e-7)


@pytest.mark.parametrize(
    ("theta0", "pull_up_g"), [(0.08, None), (0.0, 2.0)], ids=["climbing", "sinking-pull-up"]
)
def test_constraint_rows_predict_the_change_of_the_constrained_quantities(theta0, pull_up_g):
    """The linearised rows against the quantities of a re-propagated prediction (a sinking
    flight with the pull-up term exercises the ground margin's quadratic part)."""
    from baselines.nmpc_constraints import (
        CONSTRAINT_SCALES,
        KINDS,
        StateLimits,
        _quantities,
        constraint_rows,
    )
    from lucontrol_env.model.airframe import load_airframe
    from lucontrol_env.sim.linearise import EPS_U, EPS_X, propagate, propagate_with_jacobians

    policy = make_policy("nmpc", "LuChallenge1-v0", gym.make("LuChallenge1-v0"))
    m, n = policy._m, policy.horizon_s.size
    x0 = np.array([900.0, 0.06, theta0, 0.02, 10000.0, 0.0])
    u = np.tile([-0.03, 100.0], (n, 1))
    states, a, b = np.empty((n + 1, 6)), np.empty((n, 6, 6)), np.empty((n, 6, 2))
    zero = np.zeros(6)
    propagate_with_jacobians(m, x0, u, policy.horizon_s, policy.substeps, EPS_X, EPS_U, zero,
                             states, a, b)  # fmt: skip
    g, acc = np.zeros((n, 6, 2 * n)), np.zeros((6, 2 * n))
    for k in range(n):
        acc = a[k] @ acc
        acc[:, 2 * k : 2 * k + 2] += b[k] * policy._scale
        g[k] = acc
    limits = StateLimits(pull_up_g=pull_up_g)
    margin = limits.ground_margin()
    rows, rhs, _ = constraint_rows(m, states, u, g, policy._scale, limits.bounds(), margin)
    dv = 1e-3 * np.sin(np.arange(2 * n))
    moved = np.empty((n + 1, 6))
    u2 = u + dv.reshape(n, 2) * policy._scale
    propagate(m, x0, u2, policy.horizon_s, policy.substeps, zero, moved)
    kinds = [j for j in range(len(KINDS))]
    for j in kinds:  # row block j: sign * (c(v) - limit) / scale <= 0, i.e. rows dv - rhs
        _, quantity, sign = KINDS[j]
        block = slice(j * n, (j + 1) * n)
        after = np.empty((n, 6))
        for k in range(n):
            _quantities(m, moved[k + 1], u2[k], *margin, after[k])
        exact = sign * (after[:, quantity] - limits.bounds()[j]) / CONSTRAINT_SCALES[quantity]
        linear = rows[block] @ dv - rhs[block]
        np.testing.assert_allclose(linear, exact, atol=2e-3 * max(1.0, np.abs(exact).max()))
    assert load_airframe() is not None


def test_state_limits_and_settings_refuse_bad_values():
    from baselines.nmpc import NMPCPolicy
    from baselines.nmpc_constraints import StateLimits

    with pytest.raises(ValueError, match="alpha_range_deg"):
        StateLimits(alpha_range_deg=(-40.0, 20.0))
    with pytest.raises(ValueError, match="mach_max"):
        StateLimits(mach_max=3.0)
    with pytest.raises(ValueError, match="pull_up_g"):
        StateLimits(pull_up_g=0.0)
    with pytest.raises(ValueError, match="disturbance_gain"):
        NMPCPolicy(disturbance_gain=1.5)
    with pytest.raises(ValueError, match="trust_radius"):
        NMPCPolicy(trust_radius=0.0)


@pytest.mark.parametrize("case", ["-5 deg theta0", "+1000 ft h0"])
def test_constraints_keep_the_climb_off_the_ground_where_the_unconstrained_law_crashed(case):
    """Table 1 and 2 starts the earlier NMPC flew into the ground (docs/guide/nmpc.md)."""
    from baselines.nmpc import UNCONSTRAINED
    from lucontrol_env.tasks.suites import suite

    c = next(c for s in ("table1", "table2") for c in suite(s) if c.name == case)
    flown = {}
    for label, kwargs in (("before", UNCONSTRAINED), ("after", {})):
        env = gym.make("LuClimb-v0", control_dt_s=0.1)
        policy = make_policy("nmpc", "LuClimb-v0", env)
        if kwargs:
            policy = type(policy)(reference=policy.reference, **kwargs)
        flown[label] = fly(env, policy, options={"perturbation": c.perturbation}).metrics
    assert flown["before"]["crashed"]
    assert flown["after"]["finished"] and not flown["after"]["crashed"]
    assert flown["after"]["E_max_ft"] <= 1.01 * max(c.perturbation.values()) + 40.0


def test_ground_margin_study_reports_what_each_setting_flies(tmp_path):
    """The study, as a user runs it, on Table 1's first case: the shipped setting's row is the
    shipped NMPC's flight (the leaderboard's E_bar of it), and every row reads back."""
    import json

    from benchmarks.leaderboard.config import LeaderboardConfig
    from benchmarks.leaderboard.runner import run_leaderboard
    from tests.cli_run import run_lucontrol

    r = run_lucontrol("report", "nmpc-ground-margin", "--suites", "table1", "--max-cases", "1",
                      "--out", str(tmp_path))  # fmt: skip
    assert r.returncode == 0, r.stderr
    rows = json.loads((tmp_path / "nmpc_ground_margin.json").read_text())["rows"]
    assert [row["margin"] for row in rows][0] == {}
    board = run_leaderboard(
        LeaderboardConfig(entries=["nmpc"], suites=("table1",), max_cases=1), progress=False
    )
    (case,) = board["entries"][0]["suites"]["table1"]["cases"]
    assert rows[0]["suites"]["table1"]["E_bar_star_ft"][case["case"]] == case["E_bar_ft"]
    assert (
        "| tau 0 s, pull-up 2 g x lift ratio, clearance 25 ft | 0 of 1"
        in (tmp_path / "nmpc_ground_margin.md").read_text()
    )
