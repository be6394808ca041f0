"""The trajectory optimiser against a known solution: Bryson's F-4 minimum time to climb."""

from __future__ import annotations

import sys

import numpy as np
import pytest

pytest.importorskip("casadi")

from lucontrol_env.model import atmosphere  # noqa: E402
from lucontrol_env.trajopt import solve_bryson_f4  # noqa: E402
from lucontrol_env.trajopt._casadi import require_casadi  # noqa: E402
from lucontrol_env.trajopt.bryson_f4 import load_bryson_f4_data, mach_history  # noqa: E402
from lucontrol_env.trajopt.smooth_atmosphere import evaluate_smooth_atmosphere  # noqa: E402

PUBLISHED_TIME_S = 320.25
DEG = np.pi / 180.0


@pytest.fixture(scope="module")
def solution():
    return solve_bryson_f4(n_intervals=60, method="hermite-simpson")


def test_final_time_matches_published_optimum(solution):
    assert solution.success, solution.solver_status
    assert solution.final_time_s == pytest.approx(PUBLISHED_TIME_S, rel=0.01)


def test_path_is_the_non_obvious_one(solution):
    """Accelerate low, zoom and dive through Mach 1, climb supersonic."""
    mach = mach_history(solution)
    altitude_ft = solution.state("altitude_ft")
    first_sonic = int(np.argmax(mach >= 1.0))
    assert mach[first_sonic] >= 1.0
    assert altitude_ft[first_sonic] < 0.6 * altitude_ft[-1]
    assert mach.max() > 1.5
    # It descends somewhere between going transonic and the supersonic climb.
    flight_path_deg = solution.state("flight_path_angle_rad") / DEG
    transonic = (mach > 0.95) & (mach < 1.3)
    assert flight_path_deg[transonic].min() < 0.0
    # The first part of the flight is spent accelerating near sea level.
    early = solution.time_s < 0.05 * solution.final_time_s
    assert np.all(altitude_ft[early] < 1000.0)


def test_bounds_and_boundary_conditions_respected(solution):
    data = load_bryson_f4_data()
    tol = 1e-6
    alpha = solution.control("alpha_rad")
    gamma = solution.state("flight_path_angle_rad")
    altitude_ft = solution.state("altitude_ft")
    assert np.all(alpha >= data.alpha_bounds_rad[0] - tol)
    assert np.all(alpha <= data.alpha_bounds_rad[1] + tol)
    assert np.all(gamma >= data.gamma_bounds_rad[0] - tol)
    assert np.all(gamma <= data.gamma_bounds_rad[1] + tol)
    assert np.all(altitude_ft >= data.altitude_bounds_ft[0] - 1e-3)
    assert np.all(altitude_ft <= data.altitude_bounds_ft[1] + 1e-3)
    assert np.all(mach_history(solution) <= data.aero_mach[-1] + 1e-6)
    np.testing.assert_allclose(solution.states[0, :3], data.initial_state, atol=1e-6)
    np.testing.assert_allclose(solution.states[-1, :3], data.final_state, atol=1e-4)
    mass = solution.state("mass_slug")
    assert np.all(np.diff(mass) < 0.0)  # burning fuel all the way
    assert solution.max_constraint_violation < 1e-6
    assert solution.time_s[0] == 0.0
    assert solution.time_s[-1] == pytest.approx(solution.final_time_s)


def test_radau_agrees_with_hermite_simpson(solution):
    radau = solve_bryson_f4(n_intervals=40, method="radau", degree=3)
    assert radau.success
    assert radau.final_time_s == pytest.approx(solution.final_time_s, rel=1e-3)


def test_flat_earth_variant_is_close():
    flat = solve_bryson_f4(n_intervals=40, round_earth=False)
    assert flat.success
    assert flat.final_time_s == pytest.approx(PUBLISHED_TIME_S, rel=0.01)


def test_smooth_atmosphere_matches_runtime_atmosphere():
    altitude_ft = np.linspace(-500.0, 80_000.0, 1617)
    smooth = evaluate_smooth_atmosphere(altitude_ft)
    reference = {
        "density_slug_ft3": np.array([atmosphere.density_slug_ft3(h) for h in altitude_ft]),
        "speed_of_sound_fps": np.array([atmosphere.speed_of_sound_fps(h) for h in altitude_ft]),
        "pressure_psf": np.array([atmosphere.pressure_psf(h) for h in altitude_ft]),
        "temperature_r": np.array([atmosphere.temperature_r(h) for h in altitude_ft]),
    }
    for name, values in reference.items():
        np.testing.assert_allclose(smooth[name], values, rtol=1e-3, err_msg=name)
    # Away from the layer joins the two are the same formulas.
    away = np.abs(altitude_ft - 36_152.0) > 3000.0
    away &= np.abs(altitude_ft - 65_822.0) > 3000.0
    for name, values in reference.items():
        np.testing.assert_allclose(smooth[name][away], values[away], rtol=1e-9, err_msg=name)


def test_missing_casadi_gives_install_hint(monkeypatch):
    monkeypatch.setitem(sys.modules, "casadi", None)
    with pytest.raises(ImportError, match=r"lucontrol\[trajopt\]"):
        require_casadi()
