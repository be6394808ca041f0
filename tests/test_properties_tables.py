"""Property-based tests (Hypothesis) of the model's look-ups: table look-ups beyond an edge hold
the edge value (``lucontrol_env.model.interp``, ``lucontrol_env.model.airframe``), so the model
never extrapolates; a look-up at a grid point is the table entry; interpolation stays between
neighbours; the wind profile and the references hold their end values beyond their ends. The
episode and energy properties: ``tests/test_properties.py``.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import lucontrol_env
from lucontrol_env.model.airframe import (
    aero_coefficients,
    load_airframe,
    pitch_damping_per_rad,
    thrust_lbf,
)
from lucontrol_env.model.interp import interp1, locate
from lucontrol_env.model.wind import make_wind
from lucontrol_env.tasks.climb_data import CLIMB_FILE

ENV_IDS = [e for e in lucontrol_env.ENV_IDS if e != "LuClimb-v0" or CLIMB_FILE.exists()]
M = load_airframe().arrays
QUICK = settings(max_examples=100, deadline=None)


# ------------------------------------------------------------------------------ table edges
alphas = st.floats(-math.pi, math.pi, allow_nan=False)
machs = st.floats(-1.0, 5.0, allow_nan=False)
stabs = st.floats(-1.0, 1.0, allow_nan=False)


def _clamp(grid: np.ndarray, x: float) -> float:
    return float(min(max(x, grid[0]), grid[-1]))


@QUICK
@given(alpha=alphas, mach=machs, stab=stabs)
def test_aero_lookup_beyond_an_edge_holds_the_edge_value(alpha, mach, stab):
    clamped = (_clamp(M.alpha_rad, alpha), _clamp(M.mach, mach), _clamp(M.stabilator_rad, stab))
    assert aero_coefficients(M, alpha, mach, stab) == aero_coefficients(M, *clamped)
    assert pitch_damping_per_rad(M, mach) == pitch_damping_per_rad(M, _clamp(M.cmq_mach, mach))


@QUICK
@given(
    throttle=st.floats(-50, 300),
    altitude=st.floats(-10000, 200000),
    mach=machs,
)
def test_thrust_lookup_beyond_an_edge_holds_the_edge_value(throttle, altitude, mach):
    clamped = (
        _clamp(M.throttle_deg, throttle),
        _clamp(M.thrust_altitude_ft, altitude),
        _clamp(M.thrust_mach, mach),
    )
    value = thrust_lbf(M, throttle, altitude, mach)
    assert value == thrust_lbf(M, *clamped)
    # Net thrust may be negative at idle: the F100 deck's idle column is below zero at high Mach
    # and low altitude, where ram drag exceeds the gross thrust (-3,600 lbf per engine at sea
    # level, Mach 1.0).
    # A convex combination of the table's values, to the rounding of its weights.
    tol = 1e-9 * float(np.abs(M.thrust_lbf).max())
    assert M.thrust_lbf.min() - tol <= value <= M.thrust_lbf.max() + tol


@QUICK
@given(
    i=st.integers(0, M.alpha_rad.size - 1),
    j=st.integers(0, M.mach.size - 1),
    k=st.integers(0, M.stabilator_rad.size - 1),
)
def test_aero_lookup_at_a_grid_point_is_the_table_entry(i, j, k):
    cl, cd, cm = aero_coefficients(M, M.alpha_rad[i], M.mach[j], M.stabilator_rad[k])
    assert cl == pytest.approx(M.cl[i, j, k], abs=1e-12)
    assert cd == pytest.approx(M.cd[i, j, k], abs=1e-12)
    assert cm == pytest.approx(M.cm[i, j, k], abs=1e-12)


grids = st.lists(st.floats(-1e4, 1e4), min_size=2, max_size=12, unique=True).map(
    lambda g: np.array(sorted(g))
)


@QUICK
@given(grid=grids, data=st.data())
def test_interp1_holds_edges_and_stays_between_neighbours(grid, data):
    assume(np.all(np.diff(grid) > 1e-6))
    values = np.array(
        data.draw(st.lists(st.floats(-1e3, 1e3), min_size=grid.size, max_size=grid.size))
    )
    x = data.draw(st.floats(-2e4, 2e4))
    i, t = locate(grid, x)
    assert 0 <= i <= grid.size - 2 and 0.0 <= t <= 1.0
    y = interp1(grid, values, x)
    if x <= grid[0]:
        assert y == values[0]
    elif x >= grid[-1]:
        assert y == values[-1]
    else:
        assert grid[i] <= x <= grid[i + 1]
        lo, hi = sorted((values[i], values[i + 1]))
        assert lo - 1e-9 <= y <= hi + 1e-9


@QUICK
@given(
    winds_fps=st.lists(st.floats(-200, 200), min_size=2, max_size=6),
    altitude=st.floats(-1e5, 2e5),
)
def test_wind_profile_beyond_its_ends_holds_the_end_value_and_no_shear(winds_fps, altitude):
    alt = np.arange(len(winds_fps)) * 10000.0
    profile = make_wind({"altitude_ft": alt, "wind_fps": winds_fps})
    w, dw = profile.at(altitude)
    if altitude <= alt[0]:
        assert (w, dw) == (winds_fps[0], 0.0)
    elif altitude >= alt[-1]:
        assert (w, dw) == (winds_fps[-1], 0.0)
    else:
        assert min(winds_fps) - 1e-9 <= w <= max(winds_fps) + 1e-9


@pytest.mark.parametrize("env_id", ENV_IDS)
@settings(max_examples=20, deadline=None)
@given(t=st.floats(-1e6, 1e6))
def test_reference_beyond_its_ends_holds_the_end_sample(env_id, t):
    ref = _reference(env_id)
    s, sd, sdd = ref.at(t)
    if t <= 0.0:
        np.testing.assert_array_equal(s, ref.state[0])
    elif t >= ref.duration_s:
        np.testing.assert_array_equal(s, ref.state[-1])
        np.testing.assert_array_equal(sd, ref.state_dot[-1])
        np.testing.assert_array_equal(sdd, ref.state_ddot[-1])
    assert np.all(np.isfinite(s)) and np.all(np.isfinite(sd)) and np.all(np.isfinite(sdd))


_REFERENCES: dict = {}


def _reference(env_id: str):
    if env_id not in _REFERENCES:
        _REFERENCES[env_id] = gym.make(env_id).unwrapped.reference
    return _REFERENCES[env_id]
