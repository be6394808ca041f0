"""Nonlinear model-predictive control (``nmpc``): a receding-horizon Gauss-Newton SQP on the
project's own dynamics.

At every control step the policy solves, over a horizon of ``N`` intervals of lengths ``h_k``
(default 4 x 0.1 s, 4 x 0.2 s, 5 x 0.4 s, 3 x 0.8 s: 5.6 s), with one control ``u_k`` held on
each interval (multiple shooting of the prediction, condensed),

    minimise  sum_k (h_k / H) [ (h_k - h*_k)^2 / s_h^2 + (V_k - V*_k)^2 / s_V^2
                                + (theta_k - theta*_k)^2 / s_theta^2 ]
              + sum_k ((u_k - u_{k-1}) / s_du)^2
    subject to  x_{k+1} = Phi_k(x_k, u_k),  u_lo <= u_k <= u_hi,

with ``x_0`` the observed state, ``u_{-1}`` the control now applied, ``H = sum h_k``, the errors at
the interval ends and the reference read at those times. ``Phi_k`` is the environments' RK4
(sub-steps of at most 0.1 s) on the nominal model's run-time tables (no wind, aero scale 1).
Weights: ``s_h = 5 ft``, ``s_V = 4 ft/s`` (0.004 Mach at 1,000 ft/s: the Mach limit is 0.01),
``s_theta = 20 deg`` (a weak regulariser: the tasks score altitude and Mach, and the Eq. 37 pitch
reference does not follow the altitude reference), ``s_du = (2 deg, 20 deg)`` per interval.

Solver: a real-time-iteration scheme. The previous plan, shifted by one control interval, is the
linearisation point (warm start); the prediction and its Jacobians ``A_k, B_k``
(``lucontrol_env.sim.linearise``, central differences) are condensed into a bounded linear
least-squares problem in the control increments, solved exactly by ``scipy.optimize.lsq_linear``
(bounded-variable least squares), with a small Levenberg-Marquardt damping. ``sqp_iterations``
such Gauss-Newton steps are taken per control step (default 1). The compute time of each step is
kept in ``policy.step_times_s`` and ``policy.last_extras["nmpc_step_ms"]``.

Reference preview: with the env at hand (``make_policy("nmpc", env_id, env)``) the policy reads the
env's reference table ahead, as model-predictive control of a known reference does; without it, it
extrapolates from the observation (Eq. 37 from ``s, s_dot, s_ddot``: ``tau = -s_dot / s_ddot``,
``s_f = s + tau s_dot``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.optimize import lsq_linear

from baselines.policy import BasePolicy
from lucontrol_env.model.airframe import Airframe, load_airframe
from lucontrol_env.model.state import IH, ITHETA, IV
from lucontrol_env.sim.action import ActionMap
from lucontrol_env.sim.linearise import EPS_U, EPS_X, propagate_with_jacobians
from lucontrol_env.sim.observation import decode_observation
from lucontrol_env.tasks.references import Reference

_DEG = np.pi / 180.0
DEFAULT_HORIZON_S: tuple[float, ...] = (0.1,) * 4 + (0.2,) * 4 + (0.4,) * 5 + (0.8,) * 3
MAX_PREDICTION_SUBSTEP_S = 0.1
_TRACKED = (IH, IV, ITHETA)


class NMPCPolicy(BasePolicy):
    """Receding-horizon NMPC with SB3's ``predict`` (see the module docstring).

    Args:
        horizon_s: Interval lengths ``h_k`` of the horizon (s).
        sigma_altitude_ft: ``s_h``.
        sigma_velocity_fps: ``s_V``.
        sigma_theta_deg: ``s_theta``.
        sigma_control_step: ``s_du`` as ``(stabilator_deg, throttle_deg)``.
        sqp_iterations: Gauss-Newton steps per control step.
        damping: Levenberg-Marquardt weight on the scaled control increments.
        control_dt_s: The control interval the policy is meant to fly at (the leaderboard flies
            it there); it works at any interval.
        reference: The task's reference (preview); ``None`` extrapolates from the observation.
        airframe: Nominal model tables.
    """

    name = "nmpc"

    def __init__(
        self,
        horizon_s: Sequence[float] = DEFAULT_HORIZON_S,
        *,
        sigma_altitude_ft: float = 5.0,
        sigma_velocity_fps: float = 4.0,
        sigma_theta_deg: float = 20.0,
        sigma_control_step: tuple[float, float] = (2.0, 20.0),
        sqp_iterations: int = 1,
        damping: float = 1e-4,
        control_dt_s: float = 0.1,
        reference: Reference | None = None,
        airframe: Airframe | None = None,
    ) -> None:
        h = np.asarray(horizon_s, dtype=np.float64)
        if h.ndim != 1 or h.size < 1 or not np.all(np.isfinite(h)) or np.any(h <= 0.0):
            raise ValueError(f"horizon_s must be positive interval lengths; got {horizon_s!r}")
        sig = [sigma_altitude_ft, sigma_velocity_fps, sigma_theta_deg, *sigma_control_step]
        if not all(np.isfinite(s) and s > 0.0 for s in sig):
            raise ValueError(f"every sigma must be positive; got {sig}")
        if not (isinstance(sqp_iterations, int) and sqp_iterations >= 1):
            raise ValueError(f"sqp_iterations must be an integer >= 1; got {sqp_iterations!r}")
        self.horizon_s = h
        self.substeps = np.maximum(1, np.ceil(h / MAX_PREDICTION_SUBSTEP_S - 1e-9)).astype(np.int64)
        self.node_time_s = np.cumsum(h)
        self.sigma = np.array([sigma_altitude_ft, sigma_velocity_fps, sigma_theta_deg * _DEG])
        self.sigma_du = np.array([sigma_control_step[0] * _DEG, sigma_control_step[1]])
        self.sqp_iterations = sqp_iterations
        self.damping = float(damping)
        self.control_dt_s = float(control_dt_s)
        self.reference = reference
        self.airframe = airframe or load_airframe()
        self._m = self.airframe.arrays
        self.action_map = ActionMap.of(self.airframe)
        self._lo, self._hi = self.action_map.lower, self.action_map.upper
        # Controls per unit of action (the slope of the action map): the solver's scaled controls.
        self._scale = 0.5 * (self._hi - self._lo)
        self._plans: dict[int, tuple[float, np.ndarray]] = {}
        self.step_times_s: list[float] = []
        self.last_extras: dict[str, np.ndarray] = {}

    # ------------------------------------------------------------------ reference preview
    def _preview(self, obs_row: Any, t_s: float) -> np.ndarray:
        """``(h*, V*, theta*)`` at the horizon's node times, shape ``(N, 3)``."""
        times = t_s + self.node_time_s
        if self.reference is not None:
            ref = self.reference
            grid = ref.time_s
            return np.column_stack([np.interp(times, grid, ref.state[:, i]) for i in _TRACKED])
        out = np.empty((times.size, 3))
        ahead = self.node_time_s
        for c, i in enumerate(_TRACKED):
            y, yd, ydd = obs_row.reference[i], obs_row.reference_dot[i], obs_row.reference_ddot[i]
            if abs(ydd) > 1e-12 and -yd / ydd > 0.0:
                tau = -yd / ydd
                yf = y + tau * yd
                out[:, c] = yf + (y - yf) * np.exp(-ahead / tau)
            else:
                out[:, c] = y + yd * ahead
        return out

    # ------------------------------------------------------------------ one solve
    def _shifted_plan(self, key: int, t_s: float, u_now: np.ndarray) -> np.ndarray:
        n = self.horizon_s.size
        if key not in self._plans:
            return np.tile(u_now, (n, 1))
        t_plan, plan = self._plans[key]
        starts = np.concatenate([[0.0], self.node_time_s[:-1]])
        when = starts + (t_s - t_plan)
        idx = np.searchsorted(self.node_time_s, when, side="right")
        return plan[np.minimum(idx, n - 1)].copy()

    def solve(self, x0: np.ndarray, u_now: np.ndarray, target: np.ndarray, plan: np.ndarray,
              mask: np.ndarray) -> np.ndarray:  # fmt: skip
        """The optimal control plan ``(N, 2)`` from state ``x0`` (see the module docstring).

        Args:
            x0: Observed state (6,).
            u_now: Control now applied (2,).
            target: Reference at the node times, ``(N, 3)`` (h, V, theta).
            plan: Linearisation point (warm start), ``(N, 2)``.
            mask: Which of ``(h, V, theta)`` the task defines (3,) 0/1.
        """
        n = self.horizon_s.size
        states = np.empty((n + 1, 6))
        a = np.empty((n, 6, 6))
        b = np.empty((n, 6, 2))
        w_node = np.sqrt(self.horizon_s / self.horizon_s.sum())
        sel = np.array(_TRACKED)
        u = self.action_map.clip_control(plan)
        for _ in range(self.sqp_iterations):
            propagate_with_jacobians(
                self._m, x0, u, self.horizon_s, self.substeps, EPS_X, EPS_U, states, a, b
            )
            if not np.all(np.isfinite(states)):
                break
            # G[k] = d x_{k+1} / d v (scaled controls), condensed by recursion.
            g = np.zeros((n, 6, 2 * n))
            acc = np.zeros((6, 2 * n))
            for k in range(n):
                acc = a[k] @ acc
                acc[:, 2 * k : 2 * k + 2] += b[k] * self._scale
                g[k] = acc
            weight = (w_node[:, None] * mask[None, :]) / self.sigma[None, :]  # (N, 3)
            r_track = ((states[1:, sel] - target) * weight).ravel()
            j_track = (g[:, sel, :] * weight[:, :, None]).reshape(3 * n, 2 * n)
            # Control steps: (u_k - u_{k-1}) / s_du with u_{-1} = u_now.
            d = np.eye(n) - np.eye(n, k=-1)
            prev = np.vstack([u_now, u[:-1]])
            r_du = ((u - prev) / self.sigma_du).ravel()
            j_du = np.zeros((2 * n, 2 * n))
            for c in range(2):
                j_du[c::2, c::2] = d * (self._scale[c] / self.sigma_du[c])
            lm = np.sqrt(self.damping)
            jac = np.vstack([j_track, j_du, lm * np.eye(2 * n)])
            res = np.concatenate([r_track, r_du, np.zeros(2 * n)])
            lo_v = ((self._lo - u) / self._scale).ravel()
            hi_v = ((self._hi - u) / self._scale).ravel()
            hi_v = np.maximum(hi_v, lo_v + 1e-12)
            sol = lsq_linear(jac, -res, bounds=(lo_v, hi_v), method="bvls")
            u = self.action_map.clip_control(u + sol.x.reshape(n, 2) * self._scale)
        return u

    # ------------------------------------------------------------------ policy interface
    def _predict_batch(self, obs: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        """One solve per row; a row that starts an episode drops its previous plan."""
        rows = decode_observation(obs)
        n_rows = obs.shape[0]
        action = np.empty((n_rows, 2), dtype=np.float32)
        times = np.empty(n_rows)
        for i in range(n_rows):
            t0 = time.perf_counter()
            if episode_start[i]:
                self._plans.pop(i, None)
            row = _Row(rows, i)
            t_s = float(rows.time_s[i])
            prev_action = rows.previous_action[i]
            u_now = self.action_map.to_control(prev_action)
            x0 = rows.state[i].copy()
            target = self._preview(row, t_s)
            mask = rows.mask[i][list(_TRACKED)]
            plan = self.solve(x0, u_now, target, self._shifted_plan(i, t_s, u_now), mask)
            self._plans[i] = (t_s, plan)
            action[i] = np.clip(self.action_map.to_action(plan[0]), -1.0, 1.0)
            times[i] = time.perf_counter() - t0
        self.step_times_s.extend(times.tolist())
        self.last_extras = {"nmpc_step_ms": times * 1e3}
        return action

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(horizon={self.node_time_s[-1]:.2f} s in {self.horizon_s.size})"
        )


class _Row:
    """One row of a decoded batch, with the attribute names of the decoded observation."""

    def __init__(self, rows: Any, i: int) -> None:
        self.reference = rows.reference[i]
        self.reference_dot = rows.reference_dot[i]
        self.reference_ddot = rows.reference_ddot[i]


def make_nmpc(env_id: str | None = None, env: Any = None, **kwargs: Any) -> NMPCPolicy:
    """The ``nmpc`` policy for an env: its reference (preview) and nominal tables when at hand."""
    base = getattr(env, "unwrapped", env)
    reference = getattr(base, "reference", None)
    airframe = getattr(base, "airframe", None)
    kwargs.setdefault("reference", reference if isinstance(reference, Reference) else None)
    kwargs.setdefault("airframe", airframe if isinstance(airframe, Airframe) else None)
    return NMPCPolicy(**kwargs)
