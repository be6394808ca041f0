"""Longitudinal equations of motion: Eqs. 15-20, and the wind form Eqs. 33-36.

State ``x = (V, alpha, theta, q, h, d)`` (ft/s, rad, rad, rad/s, ft, ft), control
``u = (delta_H, delta_T)`` (stabilator rad, throttle deg). With ``gamma = theta - alpha``,
dynamic pressure ``qbar = rho(h) V^2 / 2`` and Mach ``M = V / a(h)``:

    L = k_L qbar S CL(alpha, M, delta_H)       D = k_D qbar S CD(alpha, M, delta_H)
    M_y = k_m qbar S c [Cm(alpha, M, delta_H) + Cmq(M) q c / (2V)]      T = T(delta_T, h, M)

    V_dot     = [T cos(alpha) - D - m g sin(gamma)] / m - W_x_dot cos(gamma)            (15, 33)
    alpha_dot = [-T sin(alpha) - L + m g cos(gamma)] / (m V) - W_x_dot sin(gamma) / V + q (16, 34)
    theta_dot = q                                                                       (17)
    q_dot     = M_y / I_y                                                               (18)
    h_dot     = V sin(gamma)                                                            (19)
    d_dot     = V cos(gamma) + W_x                                                      (20, 35)

with ``W_x_dot = (dW_x/dh) h_dot`` (36). V is the airspeed. Without wind the wind terms vanish and
the equations are exactly Eqs. 15-20. ``k_L, k_D, k_m`` are the aerodynamic-uncertainty scale
factors of the truth model (the paper's +-30 % case scales all three together); ``k_m`` scales the
whole pitching moment, damping included. The nominal model has ``k = (1, 1, 1)`` and no wind.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from lucontrol_env.model.airframe import (
    G_FPS2,
    Airframe,
    ModelArrays,
    aero_coefficients,
    pitch_damping_per_rad,
    thrust_lbf,
)
from lucontrol_env.model.atmosphere import density_slug_ft3, speed_of_sound_fps

NOMINAL_AERO_SCALE = np.ones(3)


@njit(cache=True)
def state_derivative_into(
    m: ModelArrays,
    x: np.ndarray,
    u: np.ndarray,
    wind_fps: float,
    wind_gradient_per_s: float,
    aero_scale: np.ndarray,
    out: np.ndarray,
) -> None:
    """Write ``x_dot = f(x, u)`` into ``out`` (see the module docstring for the equations).

    Args:
        m: Model arrays.
        x: State (6,).
        u: Control ``(stabilator_rad, throttle_deg)``.
        wind_fps: Horizontal wind W_x at the current altitude (tail wind positive).
        wind_gradient_per_s: dW_x/dh (ft/s per ft).
        aero_scale: ``(k_L, k_D, k_m)``.
        out: Output array (6,).
    """
    v_fps, alpha, theta, q = x[0], x[1], x[2], x[3]
    h_ft = x[4]
    rho = density_slug_ft3(h_ft)
    mach = v_fps / speed_of_sound_fps(h_ft)
    qbar_s = 0.5 * rho * v_fps * v_fps * m.wing_area_ft2
    cl, cd, cm = aero_coefficients(m, alpha, mach, u[0])
    cmq = pitch_damping_per_rad(m, mach)
    thrust = thrust_lbf(m, u[1], h_ft, mach)
    lift = aero_scale[0] * qbar_s * cl
    drag = aero_scale[1] * qbar_s * cd
    moment = aero_scale[2] * qbar_s * m.mac_ft * (cm + cmq * q * m.mac_ft / (2.0 * v_fps))
    gamma = theta - alpha
    sg, cg = np.sin(gamma), np.cos(gamma)
    sa, ca = np.sin(alpha), np.cos(alpha)
    mass = m.mass_slug
    h_dot = v_fps * sg
    w_dot = wind_gradient_per_s * h_dot
    out[0] = (thrust * ca - drag - mass * G_FPS2 * sg) / mass - w_dot * cg
    out[1] = (-thrust * sa - lift + mass * G_FPS2 * cg) / (mass * v_fps) - w_dot * sg / v_fps + q
    out[2] = q
    out[3] = moment / m.inertia_yy_slug_ft2
    out[4] = h_dot
    out[5] = v_fps * cg + wind_fps


@njit(cache=True)
def state_derivative(
    m: ModelArrays,
    x: np.ndarray,
    u: np.ndarray,
    wind_fps: float,
    wind_gradient_per_s: float,
    aero_scale: np.ndarray,
) -> np.ndarray:
    """``x_dot = f(x, u)`` as a new array; see ``state_derivative_into``."""
    out = np.empty(6)
    state_derivative_into(m, x, u, wind_fps, wind_gradient_per_s, aero_scale, out)
    return out


def state_derivative_nominal(airframe: Airframe, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Nominal model (no wind, no aero scale): ``x_dot = f(x, u)`` for Python callers."""
    return state_derivative(
        airframe.arrays,
        np.asarray(x, dtype=np.float64),
        np.asarray(u, dtype=np.float64),
        0.0,
        0.0,
        NOMINAL_AERO_SCALE,
    )


@njit(cache=True)
def flight_quantities(m: ModelArrays, x: np.ndarray) -> tuple[float, float]:
    """Mach number and dynamic pressure (lbf/ft^2) at state ``x``."""
    h_ft = x[4]
    return x[0] / speed_of_sound_fps(h_ft), 0.5 * density_slug_ft3(h_ft) * x[0] * x[0]
