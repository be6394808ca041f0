"""Offset-free prediction for the NMPC: a disturbance on the state derivative, estimated from the
observations alone.

The prediction model is ``x_dot = f(x, u) + w`` with ``f`` the nominal model (no wind, aerodynamic
scale 1) and ``w`` a constant disturbance on the dynamic states ``(V, alpha, q)`` (the kinematic
rows ``theta_dot = q`` and ``h_dot = V sin(gamma)`` hold exactly in the truth model too). At each
control step, with the previous observed state ``x_prev``, the control ``u_prev`` that was applied
over the interval ``dt`` since (the observation's previous action) and the observed state ``x``,

    w <- w + g (x - Phi_dt(x_prev, u_prev; w)) / dt,          0 <= g <= 1,

(``Phi_dt(.; w)``: the flow over ``dt`` of the prediction model with the present estimate, as the
NMPC predicts), each entry clipped to ``DRIFT_LIMITS``: an observer driven by the one-step
prediction error, whose fixed point is the ``w`` with which the prediction model reproduces the
observed step.
Everything used is in the observation (state, previous action, time): the env's wind, aerodynamic
scale and start perturbation are never read. ``g = 0`` turns the estimate off.
"""

from __future__ import annotations

import numpy as np

from lucontrol_env.model.airframe import ModelArrays
from lucontrol_env.model.state import IALPHA, IQ, IV
from lucontrol_env.sim.linearise import propagate

#: The states the disturbance acts on.
DRIFT_STATES = (IV, IALPHA, IQ)
#: Largest estimate per state (per second): 1 g on V, 0.3 rad/s on alpha, 2 rad/s^2 on q.
DRIFT_LIMITS = np.array([32.2, 0.3, 0.0, 2.0, 0.0, 0.0])
#: Longest interval between two observations that still updates the estimate.
MAX_INTERVAL_S = 1.0
_SUBSTEP_S = 0.1
_ZERO = np.zeros(6)


class DriftEstimator:
    """Per-row (per-env) estimate of ``w`` (module docstring)."""

    def __init__(self, m: ModelArrays, gain: float) -> None:
        self._m = m
        self.gain = float(gain)
        self._rows: dict[int, tuple[float, np.ndarray, np.ndarray]] = {}

    def forget(self, row: int) -> None:
        """Drop a row's history (a new episode)."""
        self._rows.pop(row, None)

    def update(self, row: int, t_s: float, x: np.ndarray, u_prev: np.ndarray) -> np.ndarray:
        """The estimate after observing ``x`` at ``t_s``, ``u_prev`` having been applied since the
        row's previous observation; returns ``w`` (6,) (zeros until two observations are in)."""
        if self.gain == 0.0:
            return _ZERO
        w = _ZERO.copy()
        prev = self._rows.get(row)
        if prev is not None:
            t_prev, x_prev, w = prev
            dt = t_s - t_prev
            if 0.0 < dt <= MAX_INTERVAL_S:
                n_sub = max(1, int(np.ceil(dt / _SUBSTEP_S - 1e-9)))
                states = np.empty((2, 6))
                propagate(self._m, x_prev, np.ascontiguousarray(u_prev[None, :], dtype=np.float64),
                          np.array([dt]), np.array([n_sub], dtype=np.int64), w, states)  # fmt: skip
                innovation = (x - states[1]) / dt
                w = w.copy()
                for i in DRIFT_STATES:
                    if np.isfinite(innovation[i]):
                        w[i] += self.gain * innovation[i]
                w = np.clip(w, -DRIFT_LIMITS, DRIFT_LIMITS)
        self._rows[row] = (t_s, x.copy(), w)
        return w
