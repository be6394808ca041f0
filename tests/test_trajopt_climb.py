"""Minimum time to climb of the LuControl airframe (the paper's reference trajectory)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("casadi")

from lucontrol_env.model.airframe import aero_coefficients, load_airframe  # noqa: E402
from lucontrol_env.model.atmosphere import density_slug_ft3, speed_of_sound_fps  # noqa: E402
from lucontrol_env.model.integrate import simulate  # noqa: E402
from lucontrol_env.model.state import STATE_NAMES  # noqa: E402
from lucontrol_env.sim.kernel import GROUND_ALTITUDE_FT  # noqa: E402
from lucontrol_env.trajopt import solve_min_time_climb  # noqa: E402
from lucontrol_env.trajopt.climb import INITIAL_STATE, attached_flow_alpha_range_rad  # noqa: E402

DEG = np.pi / 180.0
TARGET_FT = 50_000.0
THROTTLE_MAX_DEG = 127.0


@pytest.fixture(scope="module")
def airframe():
    return load_airframe()


@pytest.fixture(scope="module")
def climb():
    """The optimum with the throttle left free, so that its use of the throttle is tested."""
    return solve_min_time_climb(n_intervals=60, progress=False, throttle_fixed=False)


def time_fraction(result, mask: np.ndarray) -> float:
    """Fraction of the flight time on which ``mask`` holds (trapezoid weights)."""
    dt = np.diff(result.time_s)
    weight = 0.5 * (mask[1:].astype(float) + mask[:-1].astype(float))
    return float(np.sum(weight * dt) / result.final_time_s)


def test_converges_with_the_documented_api(climb):
    assert climb.success, climb.solver_status
    assert climb.state_names == STATE_NAMES
    assert climb.control_names == ("stabilator_rad", "throttle_deg")
    assert climb.max_constraint_violation < 1e-6
    assert climb.problem_settings["throttle_max_deg"] == THROTTLE_MAX_DEG
    assert climb.wall_time_s == climb.problem_settings["total_wall_time_s"]


def test_final_time_is_a_fast_climb(climb):
    """A supersonic fighter with full afterburner: one to three minutes to 50,000 ft."""
    assert 50.0 <= climb.final_time_s <= 200.0


@pytest.mark.xfail(
    strict=True,
    reason=(
        "the 80-200 s sanity range: the paper's airframe (68,000 lbf static at 45,000 lb, T/W "
        "1.51) climbs in 65.9 s; with the F-15A's 47,600 lbf the same solve lands in the range "
        "(test_climb_time_with_f15a_thrust, benchmarks/climb_thrust.py)"
    ),
)
def test_final_time_within_the_issue_range(climb):
    assert 80.0 <= climb.final_time_s <= 200.0


def test_climb_time_with_f15a_thrust(climb):
    """Only the static thrust changed, to two F100-PW-100s: the climb lands in 80-200 s.

    Evidence for the cause of the strict xfail above: the range holds at the thrust-to-weight
    of a real F-15A at this weight (1.06), not at the paper's 1.51.
    """
    from benchmarks.climb_thrust import climb_time_at_thrust

    row = climb_time_at_thrust(47_600.0, n_intervals=60)
    assert row["solver_status"] == "Solve_Succeeded"
    assert 80.0 <= row["final_time_s"] <= 200.0
    assert row["final_time_s"] > climb.final_time_s + 20.0


def test_boundary_conditions(climb):
    np.testing.assert_allclose(climb.states[0], INITIAL_STATE, atol=1e-9)
    final = climb.states[-1]
    assert final[4] == pytest.approx(TARGET_FT, abs=1e-3)
    assert final[2] - final[1] == pytest.approx(0.0, abs=1e-6)  # level: gamma = 0
    assert final[3] == pytest.approx(0.0, abs=1e-6)  # q = 0


def test_controls_within_limits(climb, airframe):
    stabilator_deg = climb.control("stabilator_rad") / DEG
    throttle_deg = climb.control("throttle_deg")
    assert np.all(stabilator_deg >= airframe.stabilator_min_deg - 1e-6)
    assert np.all(stabilator_deg <= airframe.stabilator_max_deg + 1e-6)
    assert np.all(throttle_deg >= airframe.throttle_min_deg - 1e-6)
    assert np.all(throttle_deg <= THROTTLE_MAX_DEG + 1e-6)


def test_throttle_near_its_upper_bound_over_most_of_the_climb(climb):
    """The paper's reference flies near 127 deg. On airframe v1 the optimum holds the bound for
    about three quarters of the climb and throttles back only in the final push-over to level
    flight (111-122 deg in its last seconds)."""
    throttle_deg = climb.control("throttle_deg")
    near = throttle_deg >= THROTTLE_MAX_DEG - 2.0
    assert time_fraction(climb, near) > 0.7
    first_below = climb.time_s[np.argmin(near)] if not near.all() else climb.final_time_s
    assert first_below > 0.6 * climb.final_time_s  # the throttling back is at the end


def test_path_bounds(climb, airframe):
    alpha_min, alpha_max = attached_flow_alpha_range_rad(airframe)
    alpha = climb.state("alpha_rad")
    assert np.all((alpha >= alpha_min - 1e-6) & (alpha <= alpha_max + 1e-6))
    assert np.all(climb.state("altitude_ft") >= GROUND_ALTITUDE_FT)
    load_factor = []
    for x, u in zip(climb.states, climb.controls, strict=True):
        mach = x[0] / speed_of_sound_fps(x[4])
        cl = aero_coefficients(airframe.arrays, x[1], mach, u[0])[0]
        qbar_s = 0.5 * density_slug_ft3(x[4]) * x[0] ** 2 * airframe.wing_area_ft2
        load_factor.append(qbar_s * cl / airframe.weight_lbf)
    # Run-time tables, so a little beyond the surrogate's bounds is allowed.
    assert min(load_factor) >= -3.0 - 0.05
    assert max(load_factor) <= 7.33 + 0.05


def test_the_path_accelerates_low_then_climbs_steeply(climb):
    """Most of the speed is gained below 2,000 ft, the climb then steepens past 45 deg."""
    velocity = climb.state("velocity_fps")
    altitude = climb.state("altitude_ft")
    gamma_deg = (climb.state("theta_rad") - climb.state("alpha_rad")) / DEG
    low = altitude < 2000.0
    assert velocity[low].max() > 900.0
    assert gamma_deg.max() > 45.0


def test_run_time_model_follows_the_optimal_controls(climb, airframe):
    """Dynamic consistency: the linear-interpolation model, flown open loop under the optimal
    controls, stays close to the optimal states (the surrogate differs from it only near grid
    lines)."""
    dt = 0.02
    t = np.arange(0.0, climb.final_time_s, dt)
    states, controls = climb.sample(t)
    window = 100  # 2 s
    for k in range(0, t.size - window, 5 * window):
        flown = simulate(airframe.arrays, states[k], controls[k : k + window], dt)
        assert abs(flown[-1, 4] - states[k + window, 4]) < 10.0
        assert abs(flown[-1, 0] - states[k + window, 0]) < 2.0
    whole = simulate(airframe.arrays, states[0], controls[:-1], dt)
    assert np.max(np.abs(whole[:, 4] - states[:, 4])) < 200.0


@pytest.mark.slow
def test_mesh_and_method_independence(climb):
    """The same problem as the fixture (throttle free below its bound) on another mesh and
    another collocation method. (With the throttle fixed at the bound, the shipped problem, the
    optimum is 65.9 s: 1.1 % slower, since it cannot throttle back in the push-over.) Measured:
    65.213 s (60 intervals), 65.208 s (120), 65.218 s (Radau, 60); Radau on 30 intervals is
    0.23 % off (65.362 s)."""
    radau = solve_min_time_climb(n_intervals=60, method="radau", progress=False,
                                 throttle_fixed=False)  # fmt: skip
    fine = solve_min_time_climb(n_intervals=120, progress=False, throttle_fixed=False)
    assert radau.success and fine.success
    assert radau.final_time_s == pytest.approx(climb.final_time_s, rel=2e-3)
    assert fine.final_time_s == pytest.approx(climb.final_time_s, rel=2e-3)


@pytest.mark.parametrize("thrust", [0.0, -47_600.0, float("nan")])
def test_climb_thrust_study_rejects_a_non_positive_thrust(thrust):
    from benchmarks.climb_thrust import climb_time_at_thrust

    with pytest.raises(ValueError, match="thrust_sls_lbf must be positive"):
        climb_time_at_thrust(thrust)
