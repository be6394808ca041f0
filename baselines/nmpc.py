"""Nonlinear model-predictive control (``nmpc``): a receding-horizon Gauss-Newton SQP on the
project's own dynamics.

At every control step the policy solves, over a horizon of ``N`` intervals of lengths ``h_k``
(default 4 x 0.1 s, 4 x 0.2 s, 5 x 0.4 s, 3 x 0.8 s: 5.6 s), with one control ``u_k`` held on
each interval (multiple shooting of the prediction, condensed),

    minimise  sum_k (h_k / H) [ (h_k - h*_k)^2 / s_h^2 + (V_k - V*_k)^2 / s_V^2
                                + (theta_k - theta*_k)^2 / s_theta^2 ]
              + sum_k ((u_k - u_{k-1}) / s_du)^2
    subject to  x_{k+1} = Phi_k(x_k, u_k) (+ the drift w),  u_lo <= u_k <= u_hi,
                the state constraints along x_1 .. x_N (exact penalty),

with ``x_0`` the observed state, ``u_{-1}`` the control now applied, ``H = sum h_k``, the errors at
the interval ends and the reference read at those times. ``Phi_k`` is the environments' RK4
(sub-steps of at most 0.1 s) on the nominal model's run-time tables (no wind, aero scale 1).
Weights: ``s_h = 5 ft``, ``s_V = 4 ft/s`` (0.004 Mach at 1,000 ft/s: the Mach limit is 0.01),
``s_theta = 20 deg`` (a weak regulariser: the tasks score altitude and Mach, and the Eq. 37 pitch
reference does not follow the altitude reference), ``s_du = (2 deg, 20 deg)`` per interval.

*State constraints* (``baselines.nmpc_constraints.StateLimits``): the ground with a pull-up
margin, angle of attack, Mach, load factor, pitch rate and pitch attitude, linearised along the
prediction. *Offset-free prediction* (``baselines.nmpc_disturbance``): a constant disturbance
``w`` on the derivatives of ``(V, alpha, q)``, estimated from the observations alone (the one-step
prediction error of the nominal model), is added to the prediction. Neither reads anything of the
env beyond the observation and the task's public definition (its reference and ground).

Solver: a real-time-iteration scheme. The previous plan, shifted by one control interval, is the
linearisation point (warm start); the prediction and its Jacobians ``A_k, B_k``
(``lucontrol_env.sim.linearise``, central differences) are condensed into a QP in the scaled
control increments ``dv`` (``baselines.nmpc_qp``: the least-squares Hessian, the control box, a
trust region ``|dv| <= trust_radius`` and the constraint rows, violated ones softened by an exact
L1 penalty), solved by DAQP through ``qpsolvers``, with a small Levenberg-Marquardt damping. If the
QP solver fails, the step is the bounded least squares without state constraints
(``scipy.optimize.lsq_linear``). ``sqp_iterations`` such Gauss-Newton steps are taken per control
step (default 1). The trust region (0.5 of the control half-range per step, i.e. 10 deg of
stabilator) keeps the one Gauss-Newton step inside the region where its linearisation holds:
without it, far from the reference, successive plans jump between the limits and the flight goes
into a pitch limit cycle. The compute time of each step is kept in ``policy.step_times_s`` and
``policy.last_extras["nmpc_step_ms"]``; ``last_extras`` also gives, per row, the lowest altitude
and angle of attack of the prediction it linearised about and the constraint rows it softened.

``NMPCPolicy(**UNCONSTRAINED)`` is the earlier form (no state constraints, no disturbance estimate,
no trust region), kept for the failure diagnosis (``lucontrol report nmpc-failures``).

Reference preview: with the env at hand (``make_policy("nmpc", env_id, env)``) the policy reads the
env's reference table ahead, as model-predictive control of a known reference does (the leaderboard
marks it so: the other entries read only the observation); without it, it extrapolates from the
observation (Eq. 37 from ``s, s_dot, s_ddot``: ``tau = -s_dot / s_ddot``, ``s_f = s + tau s_dot``),
which is exact on the Challenge tasks' references and costs the climb about 30 ft of E_max.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.optimize import lsq_linear

from baselines.nmpc_constraints import StateLimits, constraint_rows, lift_ratio, nominal_load_factor
from baselines.nmpc_disturbance import DriftEstimator
from baselines.nmpc_qp import DEFAULT_PENALTY, DEFAULT_SOLVER, solve_penalised_qp
from baselines.policy import BasePolicy
from lucontrol_env.model.airframe import Airframe, load_airframe
from lucontrol_env.model.state import IALPHA, IH, ITHETA, IV
from lucontrol_env.sim.action import ActionMap
from lucontrol_env.sim.linearise import EPS_U, EPS_X, propagate_with_jacobians
from lucontrol_env.sim.observation import decode_observation
from lucontrol_env.tasks.references import Reference

_DEG = np.pi / 180.0
DEFAULT_HORIZON_S: tuple[float, ...] = (0.1,) * 4 + (0.2,) * 4 + (0.4,) * 5 + (0.8,) * 3
MAX_PREDICTION_SUBSTEP_S = 0.1
_TRACKED = (IH, IV, ITHETA)
_NO_DRIFT = np.zeros(6)
DEFAULT_LIMITS = StateLimits()
#: The control interval the NMPC is meant to fly at (the leaderboard and the Monte-Carlo study fly it there).
CONTROL_DT_S = 0.1
#: The settings of the earlier, unconstrained NMPC: ``NMPCPolicy(**UNCONSTRAINED)``.
UNCONSTRAINED: dict[str, Any] = {"limits": None, "disturbance_gain": 0.0, "trust_radius": np.inf}
#: What the leaderboard says of an entry that reads more than the observation.
PRIVILEGED = "reads the task's reference 5.6 s ahead (the others read only the observation)"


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
        limits: State constraints; ``None`` for none.
        penalty: ``(rho, mu)`` of the exact penalty (``baselines.nmpc_qp``).
        qp_solver: A ``qpsolvers`` solver name.
        disturbance_gain: Gain ``g`` of the disturbance estimate in [0, 1]; 0 turns it off.
        trust_radius: Largest control change per Gauss-Newton step, in units of the control's
            half-range (``inf``: none).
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
        control_dt_s: float = CONTROL_DT_S,
        limits: StateLimits | None = DEFAULT_LIMITS,
        penalty: tuple[float, float] = DEFAULT_PENALTY,
        qp_solver: str = DEFAULT_SOLVER,
        disturbance_gain: float = 0.3,
        trust_radius: float = 0.5,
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
        if not (np.isfinite(disturbance_gain) and 0.0 <= disturbance_gain <= 1.0):
            raise ValueError(f"disturbance_gain must be in [0, 1]; got {disturbance_gain!r}")
        if not (len(penalty) == 2 and all(np.isfinite(p) and p > 0.0 for p in penalty)):
            raise ValueError(f"penalty must be two positive numbers (rho, mu); got {penalty!r}")
        if not (trust_radius > 0.0):
            raise ValueError(f"trust_radius must be positive (inf: none); got {trust_radius!r}")
        self.limits = limits
        self.trust_radius = float(trust_radius)
        self.privileged = PRIVILEGED if reference is not None else None
        self._bounds = None if limits is None else limits.bounds()
        self.penalty = (float(penalty[0]), float(penalty[1]))
        self.qp_solver = qp_solver
        self.reference = reference
        self.airframe = airframe or load_airframe()
        self._m = self.airframe.arrays
        self.drift = DriftEstimator(self._m, disturbance_gain)
        self.action_map = ActionMap.of(self.airframe)
        self._lo, self._hi = self.action_map.lower, self.action_map.upper
        # Controls per unit of action (the slope of the action map): the solver's scaled controls.
        self._scale = 0.5 * (self._hi - self._lo)
        self._plans: dict[int, tuple[float, np.ndarray]] = {}
        self._lift_ratio: dict[int, float] = {}
        self.step_times_s: list[float] = []
        self.last_extras: dict[str, np.ndarray] = {}
        self._seen: tuple[float, float, int] = (np.nan, np.nan, 0)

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
              mask: np.ndarray, drift: np.ndarray | None = None,
              lift_ratio: float = 1.0) -> np.ndarray:  # fmt: skip
        """The optimal control plan ``(N, 2)`` from state ``x0`` (see the module docstring).

        Args:
            x0: Observed state (6,).
            u_now: Control now applied (2,).
            target: Reference at the node times, ``(N, 3)`` (h, V, theta).
            plan: Linearisation point (warm start), ``(N, 2)``.
            mask: Which of ``(h, V, theta)`` the task defines (3,) 0/1.
            drift: Estimated disturbance on the state derivative (6,), held over the horizon;
                ``None`` for none.
            lift_ratio: Estimated lift ratio ``k_L`` for a ground margin that scales with it.
        """
        n = self.horizon_s.size
        states = np.empty((n + 1, 6))
        a = np.empty((n, 6, 6))
        b = np.empty((n, 6, 2))
        w_node = np.sqrt(self.horizon_s / self.horizon_s.sum())
        sel = np.array(_TRACKED)
        w = _NO_DRIFT if drift is None else np.ascontiguousarray(drift, dtype=np.float64)
        u = self.action_map.clip_control(plan)
        self._seen = (np.nan, np.nan, 0)
        for iteration in range(self.sqp_iterations):
            first = iteration == 0
            propagate_with_jacobians(
                self._m, x0, u, self.horizon_s, self.substeps, EPS_X, EPS_U, w, states, a, b
            )
            if not np.all(np.isfinite(states)):
                break
            if first:
                self._seen = (states[1:, IH].min(), states[1:, IALPHA].min() / _DEG, 0)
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
            lo_v = np.maximum(lo_v, -self.trust_radius)
            hi_v = np.minimum(hi_v, self.trust_radius)
            hi_v = np.maximum(hi_v, lo_v + 1e-12)
            step = None
            if self.limits is not None and self._bounds is not None:
                margin = self.limits.ground_margin(lift_ratio)
                rows = constraint_rows(self._m, states, u, g, self._scale, self._bounds, margin)
                if first:
                    self._seen = (*self._seen[:2], int(np.count_nonzero(rows[1] < 0.0)))
                step = solve_penalised_qp(jac, res, lo_v, hi_v, rows[0], rows[1], self.penalty,
                                          self.qp_solver)  # fmt: skip
            if step is None:
                step = lsq_linear(jac, -res, bounds=(lo_v, hi_v), method="bvls").x
            u = self.action_map.clip_control(u + step.reshape(n, 2) * self._scale)
        return u

    # ------------------------------------------------------------------ policy interface
    def _predict_batch(self, obs: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        """One solve per row; a row that starts an episode drops its previous plan."""
        rows = decode_observation(obs)
        n_rows = obs.shape[0]
        action = np.empty((n_rows, 2), dtype=np.float32)
        times = np.empty(n_rows)
        seen = np.empty((n_rows, 3))
        for i in range(n_rows):
            t0 = time.perf_counter()
            if episode_start[i]:
                self._plans.pop(i, None)
                self._lift_ratio.pop(i, None)
                self.drift.forget(i)
            row = _Row(rows, i)
            t_s = float(rows.time_s[i])
            prev_action = rows.previous_action[i]
            u_now = self.action_map.to_control(prev_action)
            x0 = rows.state[i].copy()
            target = self._preview(row, t_s)
            mask = rows.mask[i][list(_TRACKED)]
            drift = self.drift.update(i, t_s, x0, u_now)
            k_l = self._update_lift_ratio(i, x0, u_now, drift)
            plan = self.solve(
                x0, u_now, target, self._shifted_plan(i, t_s, u_now), mask, drift, k_l
            )
            self._plans[i] = (t_s, plan)
            action[i] = np.clip(self.action_map.to_action(plan[0]), -1.0, 1.0)
            times[i] = time.perf_counter() - t0
            seen[i] = self._seen
        self.step_times_s.extend(times.tolist())
        self.last_extras = {
            "nmpc_step_ms": times * 1e3,
            "predicted_min_altitude_ft": seen[:, 0],
            "predicted_min_alpha_deg": seen[:, 1],
            "softened_rows": seen[:, 2],
        }
        return action

    def _update_lift_ratio(self, row: int, x0: np.ndarray, u_now: np.ndarray,
                           drift: np.ndarray) -> float:  # fmt: skip
        """The row's lift-ratio estimate after this observation (held where it cannot be told)."""
        if self.limits is None or not self.limits.pull_up_scales_with_lift:
            return 1.0
        seen = lift_ratio(nominal_load_factor(self._m, x0, u_now), drift[IALPHA], x0[IV])
        if seen is not None:
            self._lift_ratio[row] = seen
        return self._lift_ratio.get(row, 1.0)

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
