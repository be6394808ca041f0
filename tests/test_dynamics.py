"""Physics of the equations of motion: invariants and known values."""

from __future__ import annotations

import numpy as np
import pytest

from lucontrol_env.model.airframe import G_FPS2, aero_coefficients, thrust_lbf
from lucontrol_env.model.atmosphere import density_slug_ft3, speed_of_sound_fps
from lucontrol_env.model.dynamics import state_derivative, state_derivative_nominal
from lucontrol_env.model.integrate import MAX_SUBSTEP_S, simulate
from lucontrol_env.model.wind import WIND_PAPER, make_wind, wind_at

DEG = np.pi / 180


def _random_state(rng):
    return np.array(
        [
            rng.uniform(300, 1500),
            rng.uniform(-5, 20) * DEG,
            rng.uniform(-10, 30) * DEG,
            rng.uniform(-0.2, 0.2),
            rng.uniform(0, 50000),
            rng.uniform(0, 1e5),
        ]
    )


def _random_control(rng):
    return np.array([rng.uniform(-25, 15) * DEG, rng.uniform(20, 135)])


def test_kinematics_eqs_17_19_20(airframe, rng):
    for _ in range(20):
        x, u = _random_state(rng), _random_control(rng)
        xd = state_derivative_nominal(airframe, x, u)
        gamma = x[2] - x[1]
        assert xd[2] == pytest.approx(x[3])
        assert xd[4] == pytest.approx(x[0] * np.sin(gamma))
        assert xd[5] == pytest.approx(x[0] * np.cos(gamma))


def test_specific_energy_rate_is_excess_power(airframe, rng):
    """d/dt (h + V^2 / 2g) = V (T cos(alpha) - D) / W, whatever the lift and pitch."""
    m = airframe.arrays
    for _ in range(20):
        x, u = _random_state(rng), _random_control(rng)
        xd = state_derivative_nominal(airframe, x, u)
        mach = x[0] / speed_of_sound_fps(x[4])
        qs = 0.5 * density_slug_ft3(x[4]) * x[0] ** 2 * airframe.wing_area_ft2
        _, cd, _ = aero_coefficients(m, x[1], mach, u[0])
        thrust = thrust_lbf(m, u[1], x[4], mach)
        expected = x[0] * (thrust * np.cos(x[1]) - qs * cd) / airframe.weight_lbf
        assert xd[4] + x[0] * xd[0] / G_FPS2 == pytest.approx(expected, rel=1e-9, abs=1e-9)


def test_wind_form_reduces_to_eqs_15_20_without_wind(airframe, rng):
    m = airframe.arrays
    for _ in range(10):
        x, u = _random_state(rng), _random_control(rng)
        a = state_derivative(m, x, u, 0.0, 0.0, np.ones(3))
        b = state_derivative_nominal(airframe, x, u)
        np.testing.assert_array_equal(a, b)


def test_wind_terms_eqs_33_36(airframe, rng):
    m = airframe.arrays
    x, u = _random_state(rng), _random_control(rng)
    w, dw = 30.0, 0.004
    calm = state_derivative(m, x, u, 0.0, 0.0, np.ones(3))
    windy = state_derivative(m, x, u, w, dw, np.ones(3))
    gamma = x[2] - x[1]
    w_dot = dw * x[0] * np.sin(gamma)
    assert windy[0] - calm[0] == pytest.approx(-w_dot * np.cos(gamma))
    assert windy[1] - calm[1] == pytest.approx(-w_dot * np.sin(gamma) / x[0])
    assert windy[5] - calm[5] == pytest.approx(w)
    np.testing.assert_array_equal(windy[[2, 3, 4]], calm[[2, 3, 4]])


def test_paper_wind_eq_32():
    alt, spd = np.array([0.0, 1.0]), np.zeros(2)
    assert wind_at(WIND_PAPER, alt, spd, 0.0) == (80.0, -0.0)
    w, dw = wind_at(WIND_PAPER, alt, spd, 5000.0)
    assert w == pytest.approx(0.0, abs=1e-9)
    assert dw == pytest.approx(-80 * np.pi / 10000)
    assert wind_at(WIND_PAPER, alt, spd, 30000.0) == (0.0, 0.0)
    profile = make_wind([(0.0, 10.0), (1000.0, 30.0)])
    assert profile.at(500.0) == pytest.approx((20.0, 0.02))


def test_aero_scale_scales_forces_and_moment(airframe, rng):
    m = airframe.arrays
    x, u = _random_state(rng), _random_control(rng)
    x[3] = 0.05
    base = state_derivative(m, x, u, 0.0, 0.0, np.ones(3))
    scaled = state_derivative(m, x, u, 0.0, 0.0, np.array([1.0, 1.0, 0.7]))
    assert scaled[3] == pytest.approx(0.7 * base[3])
    np.testing.assert_array_equal(scaled[[0, 1, 2, 4, 5]], base[[0, 1, 2, 4, 5]])


def test_rk4_converges_and_matches_an_adaptive_solver(airframe):
    """At the production step (0.02 s) RK4 agrees with a tight adaptive solver; halving the step
    cuts the error at least threefold (second order at table kinks, 16 for smooth data)."""
    from scipy.integrate import solve_ivp

    x0 = np.array([600.0, 4 * DEG, 6 * DEG, 0.02, 10000.0, 0.0])
    u = np.array([-2 * DEG, 90.0])
    t_end = 4.0

    def end_state(dt):
        n = int(round(t_end / dt))
        return simulate(airframe.arrays, x0, np.tile(u, (n, 1)), dt, n_substeps=1)[-1]

    exact = solve_ivp(
        lambda t, x: state_derivative_nominal(airframe, x, u),
        (0, t_end),
        x0,
        rtol=1e-11,
        atol=1e-11,
        method="DOP853",
    ).y[:, -1]
    assert MAX_SUBSTEP_S == 0.02
    err = np.abs(end_state(MAX_SUBSTEP_S) - exact)
    assert err[0] < 1e-3 and err[4] < 1e-2 and err[1] < 1e-5, err
    e1 = np.abs(end_state(0.04) - exact)[[0, 1, 3, 4]]
    e2 = np.abs(end_state(0.02) - exact)[[0, 1, 3, 4]]
    assert np.all(e1 / e2 > 3.0), e1 / e2


def test_idle_level_flight_decelerates(airframe):
    """No thrust from nothing: idle throttle, level attitude, the aircraft slows down."""
    for h, v in [(0.0, 500.0), (20000.0, 800.0), (40000.0, 1200.0)]:
        x = np.array([v, 2 * DEG, 2 * DEG, 0.0, h, 0.0])
        xd = state_derivative_nominal(airframe, x, np.array([0.0, airframe.throttle_min_deg]))
        assert xd[0] < 0.0


def test_production_step_over_the_whole_climb(airframe):
    """The stored climb controls, integrated at the production step and by DOP853 (zero-order
    hold, rtol 1e-10), give altitudes within 0.05 ft of each other over all 59 s."""
    from scipy.integrate import solve_ivp

    from lucontrol_env.tasks.climb_data import load_climb_reference

    ref = load_climb_reference()
    u = ref.control[:-1]
    rk4 = simulate(airframe.arrays, ref.state[0], u, ref.dt_s)
    x = ref.state[0].copy()
    worst = 0.0
    for k in range(0, len(u)):
        x = solve_ivp(
            lambda t, y, c=u[k]: state_derivative_nominal(airframe, y, c),
            (0.0, ref.dt_s),
            x,
            rtol=1e-10,
            atol=1e-10,
            method="DOP853",
        ).y[:, -1]
        worst = max(worst, abs(x[4] - rk4[k + 1, 4]))
    assert worst < 0.05, worst


def test_production_step_is_far_inside_rk4_stability(airframe):
    """|lambda| h of the model's Jacobian stays below 0.5 (RK4's bound is about 2.8) over the
    envelope and beyond it (sea level to 50,000 ft, 300-2,300 ft/s, alpha -5..20 deg)."""
    worst = 0.0
    for h in (0.0, 10_000.0, 30_000.0, 50_000.0):
        for v in (300.0, 900.0, 1500.0, 2300.0):
            for a in (-5.0, 5.0, 20.0):
                x = np.array([v, a * DEG, a * DEG, 0.0, h, 0.0])
                u = np.array([-3 * DEG, 100.0])
                jac = np.zeros((6, 6))
                for i in range(6):
                    dx = np.zeros(6)
                    dx[i] = 1e-6 * max(1.0, abs(x[i]))
                    up = state_derivative_nominal(airframe, x + dx, u)
                    down = state_derivative_nominal(airframe, x - dx, u)
                    jac[:, i] = (up - down) / (2 * dx[i])
                worst = max(worst, float(np.abs(np.linalg.eigvals(jac)).max()))
    assert worst * MAX_SUBSTEP_S < 0.5, worst
