"""U.S. Standard Atmosphere 1976 against the standard's published values.

Reference values are quoted from U.S. Standard Atmosphere, 1976 (NOAA-S/T 76-1562,
NOAA/NASA/USAF), Table 4 (layer reference levels, defined in geopotential altitude) and Table I
(properties tabulated against geometric altitude), converted to English units where the table
is metric (1 ft = 0.3048 m, 1 lbf/ft^2 = 47.880259 Pa, 1 slug/ft^3 = 515.379 kg/m^3,
1 K = 1.8 R). The cited figures carry four to five significant digits, so the comparisons use
a relative tolerance of 5e-4 (1e-3 where the table is rounded to four digits).
"""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from lucontrol_env.model.atmosphere import (
    EARTH_RADIUS_FT,
    MAX_ALTITUDE_FT,
    MIN_ALTITUDE_FT,
    density_slug_ft3,
    pressure_psf,
    speed_of_sound_fps,
    temperature_r,
)

# (geometric altitude ft, temperature R, pressure psf, density slug/ft^3, speed of sound ft/s, rel)
PUBLISHED = [
    # Sea level (Table 4, b = 0): 288.15 K, 101,325 Pa, 1.2250 kg/m^3, 340.29 m/s.
    (0.0, 518.67, 2116.22, 2.3769e-3, 1116.45, 5e-4),
    # 10,000 ft (Table I): 23.36 F = 483.03 R, 10.108 psia = 1455.6 psf, 1.7556e-3 slug/ft^3,
    # 1077.4 ft/s.
    (10_000.0, 483.03, 1455.6, 1.7556e-3, 1077.4, 5e-4),
    # Tropopause (Table 4, b = 1): 11,000 m geopotential = 36,089 ft geopotential, i.e.
    # 36,152 ft geometric: 216.65 K = 389.97 R, 22,632.06 Pa = 472.68 psf,
    # 0.36392 kg/m^3 = 7.0611e-4 slug/ft^3, 295.07 m/s = 968.08 ft/s.
    (36_152.0, 389.97, 472.68, 7.0611e-4, 968.08, 5e-4),
    # 50,000 ft (Table I): -69.70 F = 389.97 R, 1.692 psia = 243.6 psf, 3.639e-4 slug/ft^3,
    # 968.1 ft/s.
    (50_000.0, 389.97, 243.6, 3.639e-4, 968.1, 1e-3),
    # 65,000 ft (Table I): 389.97 R, 0.826 psia = 118.9 psf, 1.777e-4 slug/ft^3, 968.1 ft/s.
    (65_000.0, 389.97, 118.9, 1.777e-4, 968.1, 1e-3),
]


@pytest.mark.parametrize(("altitude_ft", "t_r", "p_psf", "rho", "a_fps", "rel"), PUBLISHED)
def test_matches_published_values(
    altitude_ft: float, t_r: float, p_psf: float, rho: float, a_fps: float, rel: float
) -> None:
    assert temperature_r(altitude_ft) == pytest.approx(t_r, rel=rel)
    assert pressure_psf(altitude_ft) == pytest.approx(p_psf, rel=rel)
    assert density_slug_ft3(altitude_ft) == pytest.approx(rho, rel=rel)
    assert speed_of_sound_fps(altitude_ft) == pytest.approx(a_fps, rel=rel)


def test_36089_ft_geometric_is_just_below_the_tropopause() -> None:
    # 36,089 ft geometric is 36,027 ft geopotential: still troposphere, about 0.2 R warmer.
    assert 389.97 < temperature_r(36_089.0) < 390.3
    assert pressure_psf(36_089.0) == pytest.approx(472.68, rel=5e-3)


def test_middle_stratosphere_layer() -> None:
    # Table 4, b = 2: 20,000 m geopotential, 216.65 K, 5474.89 Pa = 114.35 psf; lapse +1 K/km.
    h_join_ft = _geometric_ft(20_000.0 / 0.3048)
    assert pressure_psf(h_join_ft) == pytest.approx(114.35, rel=5e-4)
    assert temperature_r(h_join_ft + 5_000.0) > temperature_r(h_join_ft) + 2.5


def _geometric_ft(geopotential_ft: float) -> float:
    return EARTH_RADIUS_FT * geopotential_ft / (EARTH_RADIUS_FT - geopotential_ft)


def test_monotonic_profiles() -> None:
    altitudes = np.linspace(MIN_ALTITUDE_FT, MAX_ALTITUDE_FT, 4001)
    p = np.array([pressure_psf(h) for h in altitudes])
    rho = np.array([density_slug_ft3(h) for h in altitudes])
    t = np.array([temperature_r(h) for h in altitudes])
    assert np.all(np.diff(p) < 0.0)
    assert np.all(np.diff(rho) < 0.0)
    tropopause = _geometric_ft(11_000.0 / 0.3048)
    layer2 = _geometric_ft(20_000.0 / 0.3048)
    assert np.all(np.diff(t[altitudes < tropopause]) < 0.0)
    iso = (altitudes > tropopause) & (altitudes < layer2)
    assert np.ptp(t[iso]) < 1e-9
    assert np.all(np.diff(t[altitudes > layer2]) > 0.0)


@pytest.mark.parametrize("geopotential_m", [11_000.0, 20_000.0])
def test_continuous_at_layer_joins(geopotential_m: float) -> None:
    h = _geometric_ft(geopotential_m / 0.3048)
    eps = 1e-3
    for fn in (temperature_r, pressure_psf, density_slug_ft3, speed_of_sound_fps):
        assert fn(h - eps) == pytest.approx(fn(h + eps), rel=1e-7)


def test_held_outside_valid_range() -> None:
    for fn in (temperature_r, pressure_psf, density_slug_ft3, speed_of_sound_fps):
        assert fn(150_000.0) == fn(MAX_ALTITUDE_FT)
        assert fn(-5_000.0) == fn(MIN_ALTITUDE_FT)
    # Below sea level the troposphere formula continues: denser and warmer than sea level.
    assert density_slug_ft3(-500.0) > density_slug_ft3(0.0)
    assert temperature_r(-500.0) > temperature_r(0.0)


def test_callable_from_compiled_code() -> None:
    @njit
    def dynamic_pressure_psf(altitude_ft: float, mach: float) -> float:
        a = speed_of_sound_fps(altitude_ft)
        return 0.5 * density_slug_ft3(altitude_ft) * (mach * a) ** 2

    expected = 0.5 * density_slug_ft3(30_000.0) * (0.8 * speed_of_sound_fps(30_000.0)) ** 2
    assert dynamic_pressure_psf(30_000.0, 0.8) == pytest.approx(expected, rel=1e-12)
