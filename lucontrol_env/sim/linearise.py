"""Discrete-time linearisation of the nominal model along a control sequence (compiled).

For a sequence of intervals ``k = 0 .. N-1`` of lengths ``h_k``, each flown with the control
``u_k`` held and ``n_k`` RK4 sub-steps (``lucontrol_env.model.integrate.rk4_step`` compiled flat as the
environments fly it, ``lucontrol_env.sim.kernel``, nominal model: no wind, aerodynamic scale 1), the step map
``x_{k+1} = Phi_k(x_k, u_k)`` and its Jacobians

    A_k = d Phi_k / d x (x_k, u_k),      B_k = d Phi_k / d u (x_k, u_k)

are computed by central differences with steps ``eps_x`` (per state) and ``eps_u`` (per control).
Used by the NMPC policy (a Gauss-Newton step on its horizon) and the oracle's tracking correction.

``propagate`` and ``propagate_with_jacobians`` take a constant drift ``w`` (per second, one entry per
state): after every RK4 sub-step of length ``dt`` the state moves by ``dt w`` (an additive
disturbance on the state derivative, ``x_dot = f(x, u) + w``, held over the horizon). ``w = 0`` is
the nominal model exactly (adding zero changes no bit); ``A_k`` and ``B_k`` do not depend on ``w``
beyond the sub-steps' states it moves.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from lucontrol_env.model.airframe import ModelArrays
from lucontrol_env.sim.kernel import FLAT_RK4_STEP as rk4_step

#: Central-difference steps: V ft/s, alpha rad, theta rad, q rad/s, h ft, d ft; stabilator rad, throttle deg.
EPS_X = np.array([1e-2, 1e-5, 1e-5, 1e-5, 1e-2, 1e-2])
EPS_U = np.array([1e-5, 1e-3])
_UNUSED = np.array([0.0, 1.0])
_NOMINAL = np.ones(3)
_NO_DRIFT = np.zeros(6)


@njit(cache=True)
def _flow(m: ModelArrays, x: np.ndarray, u: np.ndarray, h_s: float, n_sub: int,
          drift: np.ndarray, work: np.ndarray, out: np.ndarray) -> None:  # fmt: skip
    for i in range(6):
        out[i] = x[i]
    step = h_s / n_sub
    for _ in range(n_sub):
        rk4_step(m, out, u, step, 0, _UNUSED, _UNUSED, _NOMINAL, work)
        for i in range(6):
            out[i] += step * drift[i]


@njit(cache=True)
def propagate(m: ModelArrays, x0: np.ndarray, controls: np.ndarray, durations_s: np.ndarray,
              substeps: np.ndarray, drift: np.ndarray, states: np.ndarray) -> None:  # fmt: skip
    """``states[0] = x0``, ``states[k + 1] = Phi_k(states[k], controls[k])`` with the drift."""
    work = np.empty((5, 6))
    for i in range(6):
        states[0, i] = x0[i]
    for k in range(controls.shape[0]):
        _flow(m, states[k], controls[k], durations_s[k], substeps[k], drift, work, states[k + 1])


@njit(cache=True)
def propagate_with_jacobians(m: ModelArrays, x0: np.ndarray, controls: np.ndarray,
                             durations_s: np.ndarray, substeps: np.ndarray, eps_x: np.ndarray,
                             eps_u: np.ndarray, drift: np.ndarray, states: np.ndarray,
                             a: np.ndarray, b: np.ndarray) -> None:  # fmt: skip
    """``propagate`` with the drift, and ``a[k] = A_k`` (6, 6), ``b[k] = B_k`` (6, 2) along it."""
    work = np.empty((5, 6))
    plus, minus = np.empty(6), np.empty(6)
    xp, up = np.empty(6), np.empty(2)
    for i in range(6):
        states[0, i] = x0[i]
    for k in range(controls.shape[0]):
        h, n = durations_s[k], substeps[k]
        x, u = states[k], controls[k]
        _flow(m, x, u, h, n, drift, work, states[k + 1])
        for j in range(6):
            for i in range(6):
                xp[i] = x[i]
            xp[j] = x[j] + eps_x[j]
            _flow(m, xp, u, h, n, drift, work, plus)
            xp[j] = x[j] - eps_x[j]
            _flow(m, xp, u, h, n, drift, work, minus)
            for i in range(6):
                a[k, i, j] = (plus[i] - minus[i]) / (2.0 * eps_x[j])
        for j in range(2):
            up[0], up[1] = u[0], u[1]
            up[j] = u[j] + eps_u[j]
            _flow(m, x, up, h, n, drift, work, plus)
            up[j] = u[j] - eps_u[j]
            _flow(m, x, up, h, n, drift, work, minus)
            for i in range(6):
                b[k, i, j] = (plus[i] - minus[i]) / (2.0 * eps_u[j])


@njit(cache=True)
def jacobians_along(m: ModelArrays, states: np.ndarray, controls: np.ndarray, h_s: float,
                    n_sub: int, eps_x: np.ndarray, eps_u: np.ndarray, a: np.ndarray,
                    b: np.ndarray) -> None:  # fmt: skip
    """``A_k, B_k`` of one step of ``h_s`` at the given ``(states[k], controls[k])`` (no propagation)."""
    work = np.empty((5, 6))
    plus, minus = np.empty(6), np.empty(6)
    xp, up = np.empty(6), np.empty(2)
    for k in range(controls.shape[0]):
        x, u = states[k], controls[k]
        for j in range(6):
            for i in range(6):
                xp[i] = x[i]
            xp[j] = x[j] + eps_x[j]
            _flow(m, xp, u, h_s, n_sub, _NO_DRIFT, work, plus)
            xp[j] = x[j] - eps_x[j]
            _flow(m, xp, u, h_s, n_sub, _NO_DRIFT, work, minus)
            for i in range(6):
                a[k, i, j] = (plus[i] - minus[i]) / (2.0 * eps_x[j])
        for j in range(2):
            up[0], up[1] = u[0], u[1]
            up[j] = u[j] + eps_u[j]
            _flow(m, x, up, h_s, n_sub, _NO_DRIFT, work, plus)
            up[j] = u[j] - eps_u[j]
            _flow(m, x, up, h_s, n_sub, _NO_DRIFT, work, minus)
            for i in range(6):
                b[k, i, j] = (plus[i] - minus[i]) / (2.0 * eps_u[j])
