"""U.S. Standard Atmosphere 1976 in engineering units (ft, slug, lbf, degrees Rankine).

The three lowest layers of the standard (NOAA-S/T 76-1562, Table 4, reference levels) are
implemented; they cover geometric altitudes up to about 105,000 ft:

| layer | geopotential base, ft | base temperature | lapse dT/dH |
|---|---|---|---|
| troposphere | 0 | 518.67 R (288.15 K) | -6.5 K/km = -0.00356616 R/ft |
| lower stratosphere | 36,089.24 (11 km) | 389.97 R (216.65 K) | 0 (isothermal) |
| middle stratosphere | 65,616.80 (20 km) | 389.97 R | +1.0 K/km = +0.00054864 R/ft |

The argument of every function is the *geometric* altitude ``h`` in ft, as in the standard's
published tables. It is converted to geopotential altitude ``H = r0 h / (r0 + h)`` with the
standard's effective Earth radius r0 = 6,356,766 m; temperature is linear in ``H`` within a
layer and the hydrostatic equation in ``H`` gives the pressure:

* gradient layer (lapse ``L`` != 0): ``p = p_b (T / T_b) ** (-g0 / (R L))``
* isothermal layer: ``p = p_b exp(-g0 (H - H_b) / (R T_b))``

with ``T = T_b + L (H - H_b)``, density ``rho = p / (R T)`` and speed of sound
``a = sqrt(gamma R T)``. Layer base pressures are derived from the sea-level value with the same
formulas, so the profile is continuous at the layer joins.

Edge behaviour (documented, deliberate):

* above 105,000 ft geometric the properties are held at their 105,000 ft values (the model
  is not meant to fly there; holding keeps the dynamics finite instead of raising inside
  compiled code);
* below sea level the troposphere formula is used unchanged down to -1,000 ft (the standard
  itself defines the troposphere down to -5 km); below -1,000 ft the values are held at their
  -1,000 ft values.

All functions are Numba ``@njit(cache=True)`` scalar functions so the compiled dynamics can
call them; they also work from plain Python.
"""

from __future__ import annotations

import math

from numba import njit

# --- Constants of the standard (NOAA-S/T 76-1562), converted exactly to ft/slug/R ---------------
FT_PER_M = 1.0 / 0.3048
"""Feet per metre (exact, international foot)."""
EARTH_RADIUS_FT = 6_356_766.0 * FT_PER_M
"""Effective Earth radius r0 of the geopotential conversion, ft (6,356.766 km)."""
G0_FPS2 = 9.80665 * FT_PER_M
"""Standard gravity g0, ft/s^2 (9.80665 m/s^2)."""
GAS_CONSTANT_FT2_S2_R = (8314.32 / 28.9644) * FT_PER_M**2 / 1.8
"""Specific gas constant of air R = R*/M0, ft*lbf/(slug*R) = ft^2/(s^2*R) (about 1716.56)."""
GAMMA_AIR = 1.4
"""Ratio of specific heats of air (dimensionless)."""

SEA_LEVEL_TEMPERATURE_R = 288.15 * 1.8
"""Sea-level temperature T0, degrees Rankine (288.15 K = 518.67 R)."""
SEA_LEVEL_PRESSURE_PSF = 101_325.0 / (4.4482216152605 / 0.3048**2)
"""Sea-level pressure p0, lbf/ft^2 (101,325 Pa = 2116.22 psf)."""

# Layer bases (geopotential ft) and lapse rates (R per geopotential ft)
_H1_FT = 11_000.0 * FT_PER_M
_H2_FT = 20_000.0 * FT_PER_M
_H3_FT = 32_000.0 * FT_PER_M
_LAPSE0_R_FT = -6.5e-3 * 1.8 / FT_PER_M
_LAPSE2_R_FT = 1.0e-3 * 1.8 / FT_PER_M

_T1_R = SEA_LEVEL_TEMPERATURE_R + _LAPSE0_R_FT * _H1_FT
_P1_PSF = SEA_LEVEL_PRESSURE_PSF * (_T1_R / SEA_LEVEL_TEMPERATURE_R) ** (
    -G0_FPS2 / (GAS_CONSTANT_FT2_S2_R * _LAPSE0_R_FT)
)
_P2_PSF = _P1_PSF * math.exp(-G0_FPS2 * (_H2_FT - _H1_FT) / (GAS_CONSTANT_FT2_S2_R * _T1_R))

MIN_ALTITUDE_FT = -1_000.0
"""Lowest geometric altitude evaluated, ft; values are held below it."""
MAX_ALTITUDE_FT = 105_000.0
"""Highest geometric altitude evaluated, ft; values are held above it."""


@njit(cache=True)
def geopotential_altitude_ft(altitude_ft: float) -> float:
    """Geopotential altitude of a geometric altitude, clipped to the valid range.

    ``H = r0 h / (r0 + h)`` with ``h`` clipped to [-1,000, 105,000] ft.

    Args:
        altitude_ft: geometric altitude above mean sea level, ft.

    Returns:
        Geopotential altitude, ft.
    """
    h = min(max(altitude_ft, MIN_ALTITUDE_FT), MAX_ALTITUDE_FT)
    return EARTH_RADIUS_FT * h / (EARTH_RADIUS_FT + h)


@njit(cache=True)
def temperature_r(altitude_ft: float) -> float:
    """Static air temperature of the U.S. Standard Atmosphere 1976.

    Args:
        altitude_ft: geometric altitude above mean sea level, ft (held outside
            [-1,000, 105,000] ft).

    Returns:
        Temperature, degrees Rankine.
    """
    h_geo = geopotential_altitude_ft(altitude_ft)
    if h_geo <= _H1_FT:
        return SEA_LEVEL_TEMPERATURE_R + _LAPSE0_R_FT * h_geo
    if h_geo <= _H2_FT:
        return _T1_R
    return _T1_R + _LAPSE2_R_FT * (h_geo - _H2_FT)


@njit(cache=True)
def pressure_psf(altitude_ft: float) -> float:
    """Static air pressure of the U.S. Standard Atmosphere 1976 (hydrostatic in H).

    Args:
        altitude_ft: geometric altitude above mean sea level, ft (held outside
            [-1,000, 105,000] ft).

    Returns:
        Pressure, lbf/ft^2.
    """
    h_geo = geopotential_altitude_ft(altitude_ft)
    if h_geo <= _H1_FT:
        t_r = SEA_LEVEL_TEMPERATURE_R + _LAPSE0_R_FT * h_geo
        exponent = -G0_FPS2 / (GAS_CONSTANT_FT2_S2_R * _LAPSE0_R_FT)
        return SEA_LEVEL_PRESSURE_PSF * (t_r / SEA_LEVEL_TEMPERATURE_R) ** exponent
    if h_geo <= _H2_FT:
        return _P1_PSF * math.exp(-G0_FPS2 * (h_geo - _H1_FT) / (GAS_CONSTANT_FT2_S2_R * _T1_R))
    t_r = _T1_R + _LAPSE2_R_FT * (h_geo - _H2_FT)
    exponent = -G0_FPS2 / (GAS_CONSTANT_FT2_S2_R * _LAPSE2_R_FT)
    return _P2_PSF * (t_r / _T1_R) ** exponent


@njit(cache=True)
def density_slug_ft3(altitude_ft: float) -> float:
    """Air density from the equation of state, ``rho = p / (R T)``.

    Args:
        altitude_ft: geometric altitude above mean sea level, ft (held outside
            [-1,000, 105,000] ft).

    Returns:
        Density, slug/ft^3.
    """
    return pressure_psf(altitude_ft) / (GAS_CONSTANT_FT2_S2_R * temperature_r(altitude_ft))


@njit(cache=True)
def speed_of_sound_fps(altitude_ft: float) -> float:
    """Speed of sound, ``a = sqrt(gamma R T)``.

    Args:
        altitude_ft: geometric altitude above mean sea level, ft (held outside
            [-1,000, 105,000] ft).

    Returns:
        Speed of sound, ft/s.
    """
    return math.sqrt(GAMMA_AIR * GAS_CONSTANT_FT2_S2_R * temperature_r(altitude_ft))
