"""A smooth (infinitely differentiable) U.S. Standard Atmosphere 1976 for the optimiser.

The standard atmosphere is piecewise: on each layer the temperature is linear in geopotential
altitude ``H``, ``T = T_b + L_b (H - H_b)``, and hydrostatic balance gives the pressure

    p = p_b (T / T_b)^(-g0 / (R L_b))          (L_b != 0),
    p = p_b exp(-g0 (H - H_b) / (R T_b))       (L_b == 0).

Temperature has kinks at the layer bases, so density and speed of sound have discontinuous
slopes, which an interior-point solver dislikes. Here each layer's closed form is continued past
its base and neighbouring layers are blended with ``s = (1 + tanh((H - H_b) / w)) / 2`` in
temperature and in log-pressure; the result differs from the piecewise model by well under
0.1 % for the default width ``w = 250 ft`` and has continuous derivatives of every order.
Geometric altitude ``h`` maps to geopotential altitude by ``H = r0 h / (r0 + h)``.
Valid from -5,000 ft to 150,000 ft (layers to 47 km geopotential).

Units: altitude ft, temperature deg R, pressure lbf/ft^2, density slug/ft^3, speed of sound
ft/s. The physical constants are those of ``lucontrol_env.model.atmosphere`` (the run-time,
piecewise model); the layer bases and lapse rates are the standard's, converted exactly.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lucontrol_env.model.atmosphere import (
    EARTH_RADIUS_FT,
    GAS_CONSTANT_FT2_S2_R,
    SEA_LEVEL_PRESSURE_PSF,
    SEA_LEVEL_TEMPERATURE_R,
)
from lucontrol_env.model.atmosphere import G0_FPS2 as STANDARD_GRAVITY_FPS2
from lucontrol_env.model.atmosphere import GAMMA_AIR as HEAT_CAPACITY_RATIO
from lucontrol_env.trajopt._casadi import require_casadi

_FT = 0.3048
_R_PER_K = 1.8
# Layer bases (geopotential ft) and lapse rates (R/ft) of the 1976 standard up to 47 km.
_LAYER_BASE_FT = tuple(x / _FT for x in (0.0, 11000.0, 20000.0, 32000.0))
_LAYER_LAPSE_R_PER_FT = tuple(x * _R_PER_K * _FT for x in (-0.0065, 0.0, 0.001, 0.0028))


def _layer_bases() -> list[tuple[float, float, float, float]]:
    """(H_b ft, L_b R/ft, T_b R, ln p_b) of every layer, integrated from sea level."""
    layers = []
    t_b, ln_p_b = SEA_LEVEL_TEMPERATURE_R, float(np.log(SEA_LEVEL_PRESSURE_PSF))
    for i, (h_b, lapse) in enumerate(zip(_LAYER_BASE_FT, _LAYER_LAPSE_R_PER_FT, strict=True)):
        layers.append((h_b, lapse, t_b, ln_p_b))
        if i + 1 < len(_LAYER_BASE_FT):
            dh = _LAYER_BASE_FT[i + 1] - h_b
            t_top = t_b + lapse * dh
            if lapse == 0.0:
                ln_p_b += -STANDARD_GRAVITY_FPS2 * dh / (GAS_CONSTANT_FT2_S2_R * t_b)
            else:
                exponent = -STANDARD_GRAVITY_FPS2 / (GAS_CONSTANT_FT2_S2_R * lapse)
                ln_p_b += exponent * float(np.log(t_top / t_b))
            t_b = t_top
    return layers


_LAYERS = _layer_bases()


def smooth_atmosphere(altitude_ft: Any, blend_width_ft: float = 250.0) -> tuple[Any, Any, Any, Any]:
    """Smooth standard atmosphere as CasADi expressions (or floats).

    Args:
        altitude_ft: Geometric altitude h, ft (CasADi SX/MX/DM or a float).
        blend_width_ft: Width ``w`` of the tanh blend at each layer base, ft.

    Returns:
        ``(temperature_r, pressure_psf, density_slug_ft3, speed_of_sound_fps)`` with
        ``rho = p / (R T)`` and ``a = sqrt(gamma R T)``.
    """
    ca = require_casadi()
    geopotential_ft = EARTH_RADIUS_FT * altitude_ft / (EARTH_RADIUS_FT + altitude_ft)
    temperature_r, ln_pressure = None, None
    for h_b, lapse, t_b, ln_p_b in _LAYERS:
        dh = geopotential_ft - h_b
        layer_t = t_b + lapse * dh
        if lapse == 0.0:
            layer_ln_p = ln_p_b - STANDARD_GRAVITY_FPS2 * dh / (GAS_CONSTANT_FT2_S2_R * t_b)
        else:
            exponent = -STANDARD_GRAVITY_FPS2 / (GAS_CONSTANT_FT2_S2_R * lapse)
            layer_ln_p = ln_p_b + exponent * ca.log(ca.fmax(layer_t, 1.0) / t_b)
        if temperature_r is None:
            temperature_r, ln_pressure = layer_t, layer_ln_p
            continue
        s = 0.5 * (1.0 + ca.tanh(dh / blend_width_ft))
        temperature_r = temperature_r + s * (layer_t - temperature_r)
        ln_pressure = ln_pressure + s * (layer_ln_p - ln_pressure)
    pressure_psf = ca.exp(ln_pressure)
    density_slug_ft3 = pressure_psf / (GAS_CONSTANT_FT2_S2_R * temperature_r)
    speed_of_sound_fps = ca.sqrt(HEAT_CAPACITY_RATIO * GAS_CONSTANT_FT2_S2_R * temperature_r)
    return temperature_r, pressure_psf, density_slug_ft3, speed_of_sound_fps


def evaluate_smooth_atmosphere(
    altitude_ft: np.ndarray, blend_width_ft: float = 250.0
) -> dict[str, np.ndarray]:
    """Numerical values of ``smooth_atmosphere`` on an array of altitudes.

    Args:
        altitude_ft: Geometric altitudes, ft, any shape.
        blend_width_ft: Blend width, ft.

    Returns:
        Arrays (same shape as ``altitude_ft``) keyed ``temperature_r``, ``pressure_psf``,
        ``density_slug_ft3``, ``speed_of_sound_fps``.
    """
    ca = require_casadi()
    h = ca.SX.sym("h")
    function = ca.Function("atmosphere", [h], list(smooth_atmosphere(h, blend_width_ft)))
    flat = np.asarray(altitude_ft, dtype=float).ravel()
    outputs = function.map(flat.size)(flat[None, :])
    names = ("temperature_r", "pressure_psf", "density_slug_ft3", "speed_of_sound_fps")
    shape = np.shape(altitude_ft)
    return {n: np.asarray(o).ravel().reshape(shape) for n, o in zip(names, outputs, strict=True)}
