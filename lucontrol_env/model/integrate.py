"""Fixed-step integration used by the environments and the controllers alike.

Each control interval ``dt_control`` is split into ``n_substeps`` classical fourth-order Runge-Kutta
steps of ``h = dt_control / n_substeps``; the control command is held over the interval (zero-order
hold). Optional actuator models, both off by default as in the paper, act on each sub-step:

* stabilator rate limit ``r`` (rad/s): ``delta <- delta + clip(delta_cmd - delta, -r h, r h)``;
* first-order engine lag ``tau`` (s): ``delta_T <- delta_T + (delta_T,cmd - delta_T)(1 - exp(-h/tau))``.

The wind ``W_x(h)`` and its gradient are evaluated at every Runge-Kutta stage.

The environments use sub-steps of at most ``MAX_SUBSTEP_S`` = 0.02 s (``substeps_for``),
one per step at their default 0.02 s control interval. At that step the largest eigenvalue
modulus of the model's Jacobian over the envelope (sea level to 50,000 ft, 300-2,300 ft/s, alpha
-5..20 deg) is 15.5 1/s, so ``h |lambda|`` <= 0.31 against RK4's stability bound of about 2.8, and
over the whole minimum-time climb under its stored controls the altitude differs from a DOP853
solution (rtol 1e-10) by 0.006 ft (0.0004 ft at 0.01 s); ``tests/test_dynamics.py`` checks both.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from lucontrol_env.model.airframe import ModelArrays
from lucontrol_env.model.dynamics import state_derivative_into
from lucontrol_env.model.wind import wind_at

#: Longest Runge-Kutta sub-step of the environments and of the stored climb reference, s.
MAX_SUBSTEP_S = 0.02


def substeps_for(dt_control_s: float) -> int:
    """Number of RK4 sub-steps of a control interval: ``ceil(dt / MAX_SUBSTEP_S)``, at least 1."""
    return max(1, int(np.ceil(dt_control_s / MAX_SUBSTEP_S - 1e-9)))


@njit(cache=True)
def _deriv(m, x, u, wk, wa, ww, k, out):
    w, dw = wind_at(wk, wa, ww, x[4])
    state_derivative_into(m, x, u, w, dw, k, out)


@njit(cache=True)
def rk4_step(
    m: ModelArrays,
    x: np.ndarray,
    u: np.ndarray,
    h_s: float,
    wind_kind: int,
    wind_altitude_ft: np.ndarray,
    wind_fps: np.ndarray,
    aero_scale: np.ndarray,
    work: np.ndarray,
) -> None:
    """Advance ``x`` in place by one RK4 step of ``h_s`` seconds under constant control ``u``.

    Args:
        work: Scratch array of shape (5, 6).
    """
    k1, k2, k3, k4, xt = work[0], work[1], work[2], work[3], work[4]
    _deriv(m, x, u, wind_kind, wind_altitude_ft, wind_fps, aero_scale, k1)
    for i in range(6):
        xt[i] = x[i] + 0.5 * h_s * k1[i]
    _deriv(m, xt, u, wind_kind, wind_altitude_ft, wind_fps, aero_scale, k2)
    for i in range(6):
        xt[i] = x[i] + 0.5 * h_s * k2[i]
    _deriv(m, xt, u, wind_kind, wind_altitude_ft, wind_fps, aero_scale, k3)
    for i in range(6):
        xt[i] = x[i] + h_s * k3[i]
    _deriv(m, xt, u, wind_kind, wind_altitude_ft, wind_fps, aero_scale, k4)
    for i in range(6):
        x[i] += h_s / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True)
def advance(
    m: ModelArrays,
    x: np.ndarray,
    actuator: np.ndarray,
    command: np.ndarray,
    dt_control_s: float,
    n_substeps: int,
    wind_kind: int,
    wind_altitude_ft: np.ndarray,
    wind_fps: np.ndarray,
    aero_scale: np.ndarray,
    stabilator_rate_limit_rad_s: float,
    engine_lag_s: float,
    work: np.ndarray,
) -> None:
    """Advance the state ``x`` and the actuator positions over one control interval, in place.

    Args:
        m: Model arrays.
        x: State (6,), updated in place.
        actuator: Actual control positions ``(stabilator_rad, throttle_deg)``, updated in place.
        command: Commanded controls, already within their limits.
        dt_control_s: Control interval.
        n_substeps: RK4 steps per control interval.
        wind_kind, wind_altitude_ft, wind_fps: Wind option (see ``lucontrol_env.model.wind``).
        aero_scale: ``(k_L, k_D, k_m)``.
        stabilator_rate_limit_rad_s: Rate limit; zero or negative for none.
        engine_lag_s: Engine time constant; zero or negative for none.
        work: Scratch array of shape (5, 6).
    """
    h_s = dt_control_s / n_substeps
    for _ in range(n_substeps):
        if stabilator_rate_limit_rad_s > 0.0:
            step = stabilator_rate_limit_rad_s * h_s
            delta = command[0] - actuator[0]
            actuator[0] += min(max(delta, -step), step)
        else:
            actuator[0] = command[0]
        if engine_lag_s > 0.0:
            actuator[1] += (command[1] - actuator[1]) * (1.0 - np.exp(-h_s / engine_lag_s))
        else:
            actuator[1] = command[1]
        rk4_step(m, x, actuator, h_s, wind_kind, wind_altitude_ft, wind_fps, aero_scale, work)


def simulate(
    m: ModelArrays,
    x0: np.ndarray,
    controls: np.ndarray,
    dt_control_s: float,
    n_substeps: int | None = None,
    aero_scale: np.ndarray | None = None,
) -> np.ndarray:
    """Open-loop simulation of the nominal model (no wind) under a control sequence.

    Args:
        m: Model arrays.
        x0: Initial state (6,).
        controls: Commands per control interval, shape (N, 2).
        dt_control_s: Control interval.
        n_substeps: RK4 steps per interval; the environments' ``substeps_for`` when ``None``.
        aero_scale: ``(k_L, k_D, k_m)``; default nominal.

    Returns:
        States at the interval boundaries, shape (N + 1, 6).
    """
    if n_substeps is None:
        n_substeps = substeps_for(dt_control_s)
    x = np.array(x0, dtype=np.float64)
    act = np.array(controls[0], dtype=np.float64)
    k = np.ones(3) if aero_scale is None else np.asarray(aero_scale, dtype=np.float64)
    work = np.empty((5, 6))
    out = np.empty((len(controls) + 1, 6))
    out[0] = x
    unused = np.array([0.0, 1.0])
    for i, u in enumerate(np.asarray(controls, dtype=np.float64)):
        advance(m, x, act, u, dt_control_s, n_substeps, 0, unused, unused, k, 0.0, 0.0, work)
        out[i + 1] = x
    return out
