"""Energy-state (Rutowski) estimate: P_s against trimmed level flight, and the climb against it."""

from __future__ import annotations

import numpy as np
import pytest

from lucontrol_env.model.airframe import load_airframe, thrust_lbf
from lucontrol_env.model.energy_state import (
    energy_climb_estimate,
    energy_height_ft,
    specific_excess_power_fps,
)
from lucontrol_env.model.state import IH, IV
from lucontrol_env.model.trim import solve_trim
from lucontrol_env.tasks.climb_data import load_climb_reference


@pytest.fixture(scope="module")
def airframe():
    return load_airframe()


@pytest.mark.parametrize(("altitude_ft", "mach"), [(0.0, 0.9), (20_000.0, 0.8), (40_000.0, 1.5)])
def test_excess_power_matches_trimmed_level_flight(airframe, altitude_ft, mach) -> None:
    """P_s = V (T_max - T_level) / W, with the level-flight thrust from the trim solver."""
    trim = solve_trim(airframe, altitude_ft, mach)
    assert trim.feasible
    t_max = thrust_lbf(airframe.arrays, 135.0, altitude_ft, mach)
    alpha = np.radians(trim.alpha_deg)
    expected = trim.velocity_fps * (t_max - trim.thrust_lbf) * np.cos(alpha) / airframe.weight_lbf
    ps = specific_excess_power_fps(airframe, np.array([altitude_ft]), mach, 135.0)[0]
    assert ps == pytest.approx(expected, rel=0.03)


def test_optimal_climb_is_not_faster_than_the_energy_state_estimate(airframe) -> None:
    ref = load_climb_reference()
    x = ref.state
    est = energy_climb_estimate(
        airframe,
        float(energy_height_ft(x[0, IH], x[0, IV])),
        float(energy_height_ft(x[-1, IH], x[-1, IV])),
        float(ref.metadata.get("throttle_max_deg", 127.0)),
    )
    assert 0.0 < est.time_s <= ref.duration_s
    assert np.all(np.diff(est.energy_ft) > 0.0)
    assert np.all(est.specific_excess_power_fps > 0.0)


def test_estimate_refuses_an_unreachable_energy(airframe) -> None:
    with pytest.raises(ValueError, match="no positive specific excess power"):
        energy_climb_estimate(airframe, 2_000.0, 400_000.0, 135.0, energy_step_ft=2_000.0)
