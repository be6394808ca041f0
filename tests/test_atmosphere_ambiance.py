"""The US Standard Atmosphere 1976 of ``lucontrol_env.model.atmosphere`` against ``ambiance``.

``ambiance`` implements the ICAO Standard Atmosphere 1993, which is the US 1976 atmosphere up to
32 km geopotential (about 105,000 ft, the top of our model). It takes geometric altitude in m and
gives K, Pa, kg/m^3 and m/s; we compare in the model's units: ft (h_m = 0.3048 h_ft), Rankine
(T_R = 1.8 T_K), lbf/ft^2 (p_psf = p_Pa / 47.880259), slug/ft^3 (rho = rho_SI / 515.378818) and
ft/s (a_fps = a / 0.3048). Temperature agrees to rounding; pressure and density differ by up to
5e-6 relative (ambiance's gas constant 287.05287 J/(kg K) against US 1976's 8314.32 / 28.9644 =
287.0531), speed of sound by 4e-7; ``RTOL`` = 1e-5.
"""

from __future__ import annotations

import numpy as np
import pytest

from lucontrol_env.model import atmosphere

ambiance = pytest.importorskip("ambiance")

RTOL = 1e-5
PA_PER_PSF = 4.4482216152605 / 0.3048**2
KG_M3_PER_SLUG_FT3 = 14.593902937206364 / 0.3048**3
#: Sea level to just below 32 km geopotential, through both layer boundaries (11 km, 20 km).
ALTITUDES_FT = np.concatenate([np.linspace(-1_000.0, 104_000.0, 211), [36_089.24, 65_616.8]])


@pytest.mark.parametrize("altitude_ft", ALTITUDES_FT)
def test_atmosphere_matches_ambiance(altitude_ft):
    ref = ambiance.Atmosphere(altitude_ft * 0.3048)
    assert atmosphere.temperature_r(altitude_ft) == pytest.approx(
        1.8 * float(ref.temperature[0]), rel=RTOL
    )
    assert atmosphere.pressure_psf(altitude_ft) == pytest.approx(
        float(ref.pressure[0]) / PA_PER_PSF, rel=RTOL
    )
    assert atmosphere.density_slug_ft3(altitude_ft) == pytest.approx(
        float(ref.density[0]) / KG_M3_PER_SLUG_FT3, rel=RTOL
    )
    assert atmosphere.speed_of_sound_fps(altitude_ft) == pytest.approx(
        float(ref.speed_of_sound[0]) / 0.3048, rel=RTOL
    )
