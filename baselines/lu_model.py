"""The nominal model in Lu's control-affine form, built from one observation (compiled).

The paper (Sec. II, Eqs. 1-2) writes the system as

    x1_dot = f1(x),                 x1 = (theta, h, d)          (kinematics, Eqs. 17, 19, 20)
    x2_dot = f2(x) + B(x) u,        x2 = (V, alpha, q)          (dynamics, Eqs. 15, 16, 18)

with ``u = (delta_H, delta_T)`` (stabilator rad, throttle deg). With ``gamma = theta - alpha``:

    f1 = (q, V sin(gamma), V cos(gamma))

    F11 = df1/dx1 = [[0, 0, 0], [V cos(gamma), 0, 0], [-V sin(gamma), 0, 0]]
    F12 = df1/dx2 = [[0, 0, 1], [sin(gamma), -V cos(gamma), 0], [cos(gamma), V sin(gamma), 0]]

(columns of F11 in the order theta, h, d; of F12 in the order V, alpha, q), both analytic.

**How the control-affine form is obtained from the tables.** The aerodynamic coefficients are
trilinear in ``(alpha, Mach, delta_H)`` and the thrust trilinear in ``(delta_T, h, Mach)``. At a
fixed state each coefficient is therefore piecewise *affine* in ``delta_H`` (one slope per table
cell along the stabilator axis) and the thrust piecewise affine in ``delta_T``; and ``f2`` is a sum
of a part that depends on ``delta_H`` only (L, D, M) and a part that depends on ``delta_T`` only
(T). B is taken as the cell-local control sensitivity at the current state ``x`` and the current
control ``u_prev`` (the previous action, which is the control now applied):

    dV_dot/d delta_H     = -qbar S dCD/d delta_H / m
    dV_dot/d delta_T     =  cos(alpha) dT/d delta_T / m
    dalpha_dot/d delta_H = -qbar S dCL/d delta_H / (m V)
    dalpha_dot/d delta_T = -sin(alpha) dT/d delta_T / (m V)
    dq_dot/d delta_H     =  qbar S c dCm/d delta_H / I_y
    dq_dot/d delta_T     =  0

(chain rule through L = qbar S CL, D = qbar S CD, M_y = qbar S c (Cm + ...), and Eqs. 15, 16, 18),
with the slopes of ``lucontrol_env.model.airframe.aero_stabilator_slopes`` and
``lucontrol_env.model.airframe.thrust_throttle_slope``. Then

    f2(x, u) ~ f2(x, u_prev) + B (u - u_prev),

i.e. Eq. 2 with ``f2(x) := f2(x, u_prev) - B u_prev``. This is **exact** whenever ``delta_H`` stays
within the stabilator cell of ``u_prev`` and ``delta_T`` within its throttle cell (the two controls
enter separably, so the cells are independent); across a grid line it is the first-order (one
cell's slope) approximation. When ``u_prev`` lies on a grid line the cell above it is used. Beyond
a table's stabilator or throttle range the tables hold their edge values (zero slope); ``u_prev``
is clamped into the grid first, so B is the slope of the edge cell there rather than zero.

The laws work in the increment ``du = u - u_prev`` with ``f2(x, u_prev)``; that is algebraically the
same as Eq. 9 / Eq. 25 with ``f2(x) = f2(x, u_prev) - B u_prev`` and better conditioned (throttle
is ~100 deg). Everything is the nominal model: no wind, aerodynamic scale 1.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from lucontrol_env.model.airframe import (
    ModelArrays,
    aero_stabilator_slopes,
    thrust_throttle_slope,
)
from lucontrol_env.model.atmosphere import density_slug_ft3, speed_of_sound_fps
from lucontrol_env.model.dynamics import state_derivative_into
from lucontrol_env.model.state import STATE_OBS_SCALE
from lucontrol_env.sim.action import clip_and_map
from lucontrol_env.sim.observation import (
    DDOT_TIME_S2,
    DOT_TIME_S,
    ERROR_SCALE,
    OBS_ERROR,
    OBS_MASK,
    OBS_PREVIOUS_ACTION,
    OBS_REFERENCE_DDOT,
    OBS_REFERENCE_DOT,
    OBS_STATE,
)

#: Rows of the per-evaluation work array (shape ``(N_WORK_ROWS, 9)``), each a small vector. Row
#: ``W_U`` holds the control now applied ``u_prev`` in columns 0:2 and the previous action it maps
#: from, clipped into [-1, 1], in columns 2:4.
W_X, W_E, W_SD, W_SDD, W_MASK, W_XDOT, W_U = 0, 1, 2, 3, 4, 5, 6
W_E1, W_E1D, W_P, W_E2, W_R2, W_G0, W_G1, W_B0, W_B1 = 7, 8, 9, 10, 11, 12, 13, 14, 15
W_R, W_M0, W_M1, W_Q = 16, 17, 18, 19
N_WORK_ROWS = 20

_STATE_SCALE = np.ascontiguousarray(STATE_OBS_SCALE, dtype=np.float64)
_ERROR_SCALE = np.ascontiguousarray(ERROR_SCALE, dtype=np.float64)
_NOMINAL_SCALE = np.ones(3)
_MIN_SPEED_FPS = 1.0


def new_work() -> np.ndarray:
    """A work array for ``prepare_terms`` (Python callers; compiled code allocates its own)."""
    return np.zeros((N_WORK_ROWS, 9))


@njit(cache=True)
def control_sensitivity(
    m: ModelArrays, x: np.ndarray, u_prev: np.ndarray, b0: np.ndarray, b1: np.ndarray
) -> None:
    """Cell-local B(x) at control ``u_prev``: columns ``b0`` (per rad stabilator) and ``b1`` (per deg
    throttle), rows ``(V_dot, alpha_dot, q_dot)``; see the module docstring."""
    v_fps = max(x[0], _MIN_SPEED_FPS)
    alpha, h_ft = x[1], x[4]
    mach = v_fps / speed_of_sound_fps(h_ft)
    qbar_s = 0.5 * density_slug_ft3(h_ft) * v_fps * v_fps * m.wing_area_ft2
    gs = m.stabilator_rad
    stab = min(max(u_prev[0], gs[0]), gs[gs.shape[0] - 1])
    gt = m.throttle_deg
    thr = min(max(u_prev[1], gt[0]), gt[gt.shape[0] - 1])
    dcl, dcd, dcm = aero_stabilator_slopes(m, alpha, mach, stab)
    dt = thrust_throttle_slope(m, thr, h_ft, mach)
    mass = m.mass_slug
    b0[0] = -qbar_s * dcd / mass
    b0[1] = -qbar_s * dcl / (mass * v_fps)
    b0[2] = qbar_s * m.mac_ft * dcm / m.inertia_yy_slug_ft2
    b1[0] = np.cos(alpha) * dt / mass
    b1[1] = -np.sin(alpha) * dt / (mass * v_fps)
    b1[2] = 0.0


@njit(cache=True)
def prepare_terms(
    m: ModelArrays, obs: np.ndarray, lower: np.ndarray, upper: np.ndarray, w: np.ndarray
) -> bool:
    """Decode one observation and compute every state-dependent term of the laws into ``w``.

    Writes x, e = (x - s) masked, s_dot, s_ddot, mask, f(x, u_prev), u_prev and

        e1, e1_dot = f1(x) - s1_dot, P = F11 f1 + F12 f2(x, u_prev) - s1_ddot,
        e2, r2 = f2(x, u_prev) - s2_dot, G = F12 B, B.

    Args:
        m: Nominal model arrays.
        obs: One observation (40,), the layout of ``lucontrol_env.sim.observation``.
        lower: Lower control limits ``(stabilator_rad, throttle_deg)``, ``ActionMap.lower``.
        upper: Upper control limits, ``ActionMap.upper``.
        w: Work array ``(N_WORK_ROWS, 9)``.

    Returns:
        ``False`` if the decoded state is not finite or not flyable by the law (then only
        ``w[W_U]`` is valid), else ``True``.
    """
    for i in range(6):
        sc = _STATE_SCALE[i]
        w[W_X, i] = obs[OBS_STATE + i] * sc
        w[W_SD, i] = obs[OBS_REFERENCE_DOT + i] * sc / DOT_TIME_S
        w[W_SDD, i] = obs[OBS_REFERENCE_DDOT + i] * sc / DDOT_TIME_S2
        w[W_E, i] = obs[OBS_ERROR + i] * _ERROR_SCALE[i]
        w[W_MASK, i] = obs[OBS_MASK + i]
    # u_prev through the env's action map (ActionMap.to_control, compiled).
    prev = obs[OBS_PREVIOUS_ACTION : OBS_PREVIOUS_ACTION + 2]
    clip_and_map(prev, lower, upper, w[W_U, :2], w[W_U, 2:4])
    for i in range(6):
        if not (np.isfinite(w[W_X, i]) and np.isfinite(w[W_E, i])):
            return False
        if not (np.isfinite(w[W_SD, i]) and np.isfinite(w[W_SDD, i])):
            return False
    x = w[W_X, :6]
    if x[0] < _MIN_SPEED_FPS:
        return False
    u = w[W_U, :2]
    xdot = w[W_XDOT, :6]
    state_derivative_into(m, x, u, 0.0, 0.0, _NOMINAL_SCALE, xdot)
    b0, b1 = w[W_B0, :3], w[W_B1, :3]
    control_sensitivity(m, x, u, b0, b1)
    v_fps, alpha, theta, q = x[0], x[1], x[2], x[3]
    sg, cg = np.sin(theta - alpha), np.cos(theta - alpha)
    e, sd, sdd, mask = w[W_E], w[W_SD], w[W_SDD], w[W_MASK]
    f2v, f2a, f2q = xdot[0], xdot[1], xdot[3]
    # x1 = (theta, h, d): state indices 2, 4, 5; x2 = (V, alpha, q): 0, 1, 3.
    w[W_E1, 0], w[W_E1, 1], w[W_E1, 2] = e[2], e[4], e[5]
    w[W_E1D, 0] = (q - sd[2]) * mask[2]
    w[W_E1D, 1] = (v_fps * sg - sd[4]) * mask[4]
    w[W_E1D, 2] = (v_fps * cg - sd[5]) * mask[5]
    w[W_P, 0] = f2q - sdd[2]
    w[W_P, 1] = v_fps * cg * q + sg * f2v - v_fps * cg * f2a - sdd[4]
    w[W_P, 2] = -v_fps * sg * q + cg * f2v + v_fps * sg * f2a - sdd[5]
    w[W_E2, 0], w[W_E2, 1], w[W_E2, 2] = e[0], e[1], e[3]
    w[W_R2, 0] = f2v - sd[0]
    w[W_R2, 1] = f2a - sd[1]
    w[W_R2, 2] = f2q - sd[3]
    for col in range(2):
        b = b0 if col == 0 else b1
        g = w[W_G0 + col]
        g[0] = b[2]
        g[1] = sg * b[0] - v_fps * cg * b[1]
        g[2] = cg * b[0] + v_fps * sg * b[1]
    for i in range(3):
        if not (np.isfinite(w[W_P, i]) and np.isfinite(w[W_G0, i]) and np.isfinite(w[W_G1, i])):
            return False
        if not (np.isfinite(w[W_R2, i]) and np.isfinite(w[W_E1D, i])):
            return False
    return True
