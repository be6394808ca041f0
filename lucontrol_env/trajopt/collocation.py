"""Direct-collocation minimum-time optimal control over CasADi and IPOPT.

The problem solved is

    minimise    t_f / t_ref + w * sum_i ||v_{i+1} - v_i||^2 / (tau_{i+1} - tau_i)
    subject to  x'(t) = f(x(t), u(t)),                    0 <= t <= t_f,
                x_lo <= x(t) <= x_hi,  u_lo <= u(t) <= u_hi,
                c_lo <= c(x(t), u(t)) <= c_hi             (path constraints),
                x0_lo <= x(0) <= x0_hi,  xf_lo <= x(t_f) <= xf_hi,
                e_lo <= e(x(t_f)) <= e_hi                 (final-event constraints),
                t_lo <= t_f <= t_hi,

with free final time ``t_f``, ``t_ref`` the guessed final time (a scale), ``v = u / u_scale`` the
scaled controls and ``w`` an optional, dimensionless control-smoothing weight (zero by default).
Time is normalised, ``t = tau * t_f`` with ``tau in [0, 1]``, and the unit interval is cut into
``N`` mesh intervals. The smoothing sum approximates ``w * integral ||dv/dtau||^2 dtau``: it does
not depend on the mesh once the controls are resolved, and, being written in normalised time, it
gives no reward for stretching the manoeuvre (the same penalty in physical time would, which
pulls the solution towards slower flight). It regularises controls that enter the dynamics
linearly (singular arcs), where direct collocation otherwise "rings".

Two transcriptions are offered:

* ``"hermite-simpson"`` (separated form): states and controls at the mesh nodes and at the
  interval midpoints; on each interval of length ``h``,
  ``x_m = (x_k + x_{k+1}) / 2 + h (f_k - f_{k+1}) / 8`` and
  ``x_{k+1} = x_k + h (f_k + 4 f_m + f_{k+1}) / 6`` (fourth order). With
  ``midpoint_controls="linear"`` the midpoint control is not free but ``(u_k + u_{k+1}) / 2``
  (piecewise-linear controls), which stops the node/midpoint "ringing" that free midpoint
  controls show on singular arcs.
* ``"radau"`` (Legendre-Gauss-Radau, multiple intervals of degree ``p``): on each interval
  the state is the Lagrange polynomial through the interval start and the ``p`` Radau points
  (the last is the interval end); ``sum_r D_jr x_r = h f(x_j, u_j)`` at each Radau point
  (order ``2p - 1``). Controls live at the Radau points only; the reported control at
  ``t = 0`` repeats the first Radau point's.

States, controls and the final time are scaled by user scales so that IPOPT sees order-one
numbers. The dynamics and constraint callables receive CasADi ``SX`` column vectors in physical
units and must return CasADi column vectors (build them with ``casadi.vertcat``).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from lucontrol_env.trajopt._casadi import require_casadi
from lucontrol_env.trajopt.problem import (
    CollocationSettings,
    InitialGuess,
    Method,
    MinTimeProblem,
    TrajoptResult,
)

__all__ = [
    "CollocationSettings",
    "InitialGuess",
    "Method",
    "MinTimeProblem",
    "TrajoptResult",
    "solve_min_time",
]


def _mesh(settings: CollocationSettings) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Normalised state times, control times (indices into them) and Radau differentiation.

    Returns:
        ``(tau_states, control_columns, D)`` where ``D`` has shape ``(p, p + 1)`` for Radau
        and is empty for Hermite-Simpson.
    """
    ca = require_casadi()
    fractions = settings.fractions()
    starts = np.concatenate([[0.0], np.cumsum(fractions)[:-1]])
    if settings.method == "hermite-simpson":
        tau = np.empty(2 * settings.n_intervals + 1)
        tau[0:-1:2] = starts
        tau[1::2] = starts + 0.5 * fractions
        tau[-1] = 1.0
        return tau, np.arange(tau.size), np.zeros((0, 0))
    p = settings.degree
    nodes = np.concatenate([[0.0], np.asarray(ca.collocation_points(p, "radau"))])
    tau = np.concatenate([starts[i] + fractions[i] * nodes[1:] for i in range(starts.size)])
    tau = np.concatenate([[0.0], tau])
    tau[-1] = 1.0
    differentiation = np.zeros((p, p + 1))
    for r in range(p + 1):
        others = np.delete(nodes, r)
        basis = np.poly1d(np.poly(others) / np.prod(nodes[r] - others))
        differentiation[:, r] = np.polyder(basis)(nodes[1:])
    return tau, np.arange(1, tau.size), differentiation


def _default_guess(problem: MinTimeProblem) -> InitialGuess:
    def pick(lower: np.ndarray, upper: np.ndarray, fallback: np.ndarray) -> np.ndarray:
        mid = 0.5 * (lower + upper)
        return np.where(np.isfinite(mid), mid, np.where(np.isfinite(lower), lower, fallback))

    path_mid = pick(problem.state_lower, problem.state_upper, np.zeros(problem.n_states))
    x0 = pick(problem.initial_state_lower, problem.initial_state_upper, path_mid)
    xf = pick(problem.final_state_lower, problem.final_state_upper, path_mid)
    u = pick(problem.control_lower, problem.control_upper, np.zeros(problem.n_controls))
    t_f = float(np.mean(problem.final_time_bounds_s))
    return InitialGuess(np.array([0.0, t_f]), np.vstack([x0, xf]), np.vstack([u, u]))


def solve_min_time(
    problem: MinTimeProblem,
    settings: CollocationSettings | None = None,
    guess: InitialGuess | None = None,
    problem_settings: dict[str, Any] | None = None,
) -> TrajoptResult:
    """Transcribe ``problem`` by direct collocation and solve it with IPOPT.

    Args:
        problem: The minimum-time problem (physical units).
        settings: Transcription and solver settings; defaults to ``CollocationSettings()``.
        guess: Initial guess; a straight line between the boundary-condition midpoints and the
            mean of the final-time bounds when ``None``.
        problem_settings: Extra record stored verbatim in the result.

    Returns:
        The solution as a ``TrajoptResult`` (check ``success``; a failed solve still
        returns IPOPT's last iterate).
    """
    ca = require_casadi()
    start = time.perf_counter()
    settings = settings or CollocationSettings()
    guess = guess or _default_guess(problem)
    nx, nu = problem.n_states, problem.n_controls
    x_scale, u_scale = problem.state_scale, problem.control_scale
    t_scale = guess.final_time_s

    tau, control_columns, differentiation = _mesh(settings)
    n_points, n_controls = tau.size, control_columns.size
    # Decision controls and the constant map to the controls at ``control_columns``.
    if settings.method == "hermite-simpson" and settings.midpoint_controls == "linear":
        decision_columns = control_columns[0::2]
        nodes = np.arange(decision_columns.size)
        expand_controls = np.zeros((decision_columns.size, n_controls))
        expand_controls[nodes, 2 * nodes] = 1.0
        expand_controls[nodes[:-1], 2 * nodes[:-1] + 1] = 0.5
        expand_controls[nodes[1:], 2 * nodes[:-1] + 1] = 0.5
    else:
        decision_columns = control_columns
        expand_controls = np.eye(n_controls)
    n_decision_controls = decision_columns.size

    z_sym, v_sym = ca.SX.sym("z", nx), ca.SX.sym("v", nu)
    x_phys, u_phys = z_sym * ca.DM(x_scale), v_sym * ca.DM(u_scale)
    scaled_dynamics = ca.Function(
        "scaled_dynamics", [z_sym, v_sym], [problem.dynamics(x_phys, u_phys) / ca.DM(x_scale)]
    )

    z = ca.MX.sym("Z", nx, n_points)
    v_decision = ca.MX.sym("V", nu, n_decision_controls)
    v = ca.mtimes(v_decision, ca.DM(expand_controls))
    t_f_scaled = ca.MX.sym("T")
    t_f = t_f_scaled * t_scale
    decision = ca.vertcat(ca.vec(z), ca.vec(v_decision), t_f_scaled)
    fractions = settings.fractions()
    h_row = t_f * ca.DM(fractions).T  # interval lengths in seconds, 1 x N

    constraints: list[Any] = []
    g_lower: list[np.ndarray] = []
    g_upper: list[np.ndarray] = []

    groups: list[tuple[str, int]] = []

    def add(expression: Any, lower: np.ndarray, upper: np.ndarray, group: str) -> None:
        groups.append((group, int(np.size(lower))))
        constraints.append(ca.vec(expression))
        g_lower.append(np.ravel(lower, order="F"))
        g_upper.append(np.ravel(upper, order="F"))

    z_ctrl = z[:, control_columns]
    f_all = scaled_dynamics.map(n_controls)(z_ctrl, v)
    n_int = settings.n_intervals
    if settings.method == "hermite-simpson":
        zk, zm, zk1 = z[:, 0:-1:2], z[:, 1::2], z[:, 2::2]
        fk, fm, fk1 = f_all[:, 0:-1:2], f_all[:, 1::2], f_all[:, 2::2]
        h = ca.repmat(h_row, nx, 1)
        zero = np.zeros((nx, n_int))
        add(zm - 0.5 * (zk + zk1) - h * (fk - fk1) / 8.0, zero, zero, "defects")
        add(zk1 - zk - h * (fk + 4.0 * fm + fk1) / 6.0, zero, zero, "defects")
    else:
        p = settings.degree
        d_mx = ca.DM(differentiation.T)  # (p + 1) x p
        zero = np.zeros((nx, p))
        for i in range(n_int):
            z_interval = z[:, i * p : i * p + p + 1]
            defect = ca.mtimes(z_interval, d_mx) - h_row[i] * f_all[:, i * p : (i + 1) * p]
            add(defect, zero, zero, "defects")

    if problem.path_constraints is not None:
        c_scale = ca.DM(problem.path_scale)
        path_fn = ca.Function(
            "scaled_path", [z_sym, v_sym], [problem.path_constraints(x_phys, u_phys) / c_scale]
        )
        add(
            path_fn.map(n_controls)(z_ctrl, v),
            np.tile((problem.path_lower / problem.path_scale)[:, None], (1, n_controls)),
            np.tile((problem.path_upper / problem.path_scale)[:, None], (1, n_controls)),
            "path",
        )
    if problem.final_constraints is not None:
        event_fn = ca.Function(
            "scaled_event",
            [z_sym],
            [problem.final_constraints(x_phys) / ca.DM(problem.final_scale)],
        )
        add(
            event_fn(z[:, -1]),
            problem.final_lower / problem.final_scale,
            problem.final_upper / problem.final_scale,
            "final",
        )

    objective = t_f_scaled
    if settings.control_smoothing_weight > 0.0 and n_decision_controls > 1:
        d_tau = np.diff(tau[decision_columns])
        dv = v_decision[:, 1:] - v_decision[:, :-1]
        roughness = ca.sum2(ca.sum1(dv**2) / ca.DM(d_tau).T)
        objective = objective + settings.control_smoothing_weight * roughness

    # Simple bounds on the scaled decision vector.
    z_lower = np.tile((problem.state_lower / x_scale)[:, None], (1, n_points))
    z_upper = np.tile((problem.state_upper / x_scale)[:, None], (1, n_points))
    z_lower[:, 0] = np.maximum(z_lower[:, 0], problem.initial_state_lower / x_scale)
    z_upper[:, 0] = np.minimum(z_upper[:, 0], problem.initial_state_upper / x_scale)
    z_lower[:, -1] = np.maximum(z_lower[:, -1], problem.final_state_lower / x_scale)
    z_upper[:, -1] = np.minimum(z_upper[:, -1], problem.final_state_upper / x_scale)
    v_lower = np.tile((problem.control_lower / u_scale)[:, None], (1, n_decision_controls))
    v_upper = np.tile((problem.control_upper / u_scale)[:, None], (1, n_decision_controls))
    t_lo, t_hi = problem.final_time_bounds_s
    lbx = np.concatenate([z_lower.ravel("F"), v_lower.ravel("F"), [t_lo / t_scale]])
    ubx = np.concatenate([z_upper.ravel("F"), v_upper.ravel("F"), [t_hi / t_scale]])

    tau_guess = guess.time_s / guess.final_time_s
    x_guess = np.column_stack([np.interp(tau, tau_guess, c) for c in guess.states.T])
    u_guess = np.column_stack(
        [np.interp(tau[decision_columns], tau_guess, c) for c in guess.controls.T]
    )
    x0 = np.concatenate([(x_guess / x_scale).ravel(), (u_guess / u_scale).ravel(), [1.0]])
    x0 = np.clip(x0, lbx, ubx)

    options = {
        "expand": settings.expand,
        "print_time": settings.progress,
        "ipopt.print_level": 5 if settings.progress else 0,
        "ipopt.sb": "yes",
        "ipopt.max_iter": settings.max_iterations,
        "ipopt.tol": settings.tolerance,
        "ipopt.acceptable_tol": settings.acceptable_tolerance,
        "ipopt.linear_solver": settings.linear_solver,
    }
    if settings.warm_start:
        options["ipopt.mu_init"] = 1e-4
        for name in ("bound_push", "bound_frac", "slack_bound_push", "slack_bound_frac"):
            options[f"ipopt.{name}"] = 1e-6
    nlp = {"x": decision, "f": objective, "g": ca.vertcat(*constraints)}
    solver = ca.nlpsol("min_time_collocation", "ipopt", nlp, options)
    lbg, ubg = np.concatenate(g_lower), np.concatenate(g_upper)
    solution = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    stats = solver.stats()
    wall_time_s = time.perf_counter() - start

    w = np.asarray(solution["x"]).ravel()
    g = np.asarray(solution["g"]).ravel()
    excess = np.maximum(lbg - g, g - ubg)
    violation = float(np.max(excess, initial=0.0))
    violations: dict[str, float] = {}
    offset = 0
    for group, size in groups:
        worst = float(np.max(excess[offset : offset + size], initial=0.0))
        violations[group] = max(violations.get(group, 0.0), worst)
        offset += size
    states = w[: nx * n_points].reshape(n_points, nx) * x_scale
    decision_controls = w[nx * n_points : -1].reshape(n_decision_controls, nu)
    controls_at_columns = (expand_controls.T @ decision_controls) * u_scale
    controls = np.empty((n_points, nu))
    controls[control_columns] = controls_at_columns
    if control_columns[0] != 0:
        controls[0] = controls_at_columns[0]
    final_time_s = float(w[-1] * t_scale)
    return TrajoptResult(
        time_s=tau * final_time_s,
        states=states,
        controls=controls,
        final_time_s=final_time_s,
        state_names=problem.state_names,
        control_names=problem.control_names,
        success=bool(stats.get("success", False)),
        solver_status=str(stats.get("return_status", "unknown")),
        iterations=int(stats.get("iter_count", -1)),
        wall_time_s=wall_time_s,
        objective=float(solution["f"]),
        max_constraint_violation=violation,
        constraint_violations=violations,
        settings=settings,
        problem_settings=dict(problem_settings or {}),
    )
