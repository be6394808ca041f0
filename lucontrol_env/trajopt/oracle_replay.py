"""Replay of the oracle's optimal flight through the real environment, and its summary.

The optimiser flies the tables' smooth surrogates on a collocation mesh; the environment flies the
tables themselves with RK4 at its control interval. The controls are replayed as a zero-order hold
of ``u*(t_j + dt / 2)`` over each control interval ``[t_j, t_j + dt]``, with a light tracking
correction that keeps the aircraft on the optimal path against the surrogate's drift: a
time-varying discrete LQR on the deviation from ``x*(t)``,

    u_j = clip(u*_j - K_j (x_j - x*_j)),
    K_j = (R + B_j' P_{j+1} B_j)^-1 B_j' P_{j+1} A_j,
    P_j = Q + A_j' P_{j+1} (A_j - B_j K_j),   P_M = Q,

with ``A_j, B_j`` the Jacobians of one environment step (RK4 on the run-time tables, central
differences) at ``(x*_j, u*_j)``, over ``(V, alpha, theta, q, h)`` (down-range does not feed
back). ``Q = diag(1 / sigma^2)`` with sigma 2 ft/s, 1 deg, 1 deg, 2 deg/s, 2 ft and
``R = diag(1 / (2 deg)^2, 1 / (10 deg)^2)``. The environment's own end-of-episode metrics of
this flight are the oracle's numbers; the open-loop replay (``K = 0``) is reported beside them.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

import lucontrol_env  # noqa: F401 - registers the ids
from lucontrol_env.model.state import IH
from lucontrol_env.sim.action import ActionMap
from lucontrol_env.sim.kernel import GROUND_ALTITUDE_FT
from lucontrol_env.sim.linearise import EPS_U, EPS_X, jacobians_along
from lucontrol_env.sim.metrics import CHALLENGE_ALTITUDE_LIMIT_FT, CHALLENGE_MACH_LIMIT
from lucontrol_env.trajopt.oracle import (
    OracleProblem,
    OracleSettings,
    OracleSolution,
    solve_oracle_refined,
)

_DEG = np.pi / 180.0
_N_FEEDBACK = 5  # V, alpha, theta, q, h
Q_SIGMA = np.array([2.0, 1.0 * _DEG, 1.0 * _DEG, 2.0 * _DEG, 2.0])
R_SIGMA = np.array([2.0 * _DEG, 10.0])


def nominal_path(
    solution: OracleSolution, dt_s: float, n_steps: int
) -> tuple[np.ndarray, np.ndarray]:
    """``x*(t_j)`` (linear interpolation of the collocation points) and the held commands
    ``u*(t_j + dt / 2)``, ``j = 0 .. n_steps - 1``."""
    t = np.arange(n_steps) * dt_s
    x = np.column_stack([np.interp(t, solution.time_s, c) for c in solution.states.T])
    tm = t + 0.5 * dt_s
    u = np.column_stack([np.interp(tm, solution.time_s, c) for c in solution.controls.T])
    return x, u


def tracking_gains(
    m: Any, x_nom: np.ndarray, u_nom: np.ndarray, dt_s: float, n_substeps: int
) -> np.ndarray:
    """The time-varying LQR gains ``K_j`` (shape ``(M, 2, 5)``) of the module docstring."""
    n_steps = x_nom.shape[0]
    a6, b6 = np.empty((n_steps, 6, 6)), np.empty((n_steps, 6, 2))
    jacobians_along(m, np.ascontiguousarray(x_nom), np.ascontiguousarray(u_nom), dt_s,
                    n_substeps, EPS_X, EPS_U, a6, b6)  # fmt: skip
    a_all = a6[:, :_N_FEEDBACK, :_N_FEEDBACK]
    b_all = b6[:, :_N_FEEDBACK, :]
    q = np.diag(1.0 / Q_SIGMA**2)
    r = np.diag(1.0 / R_SIGMA**2)
    p = q.copy()
    gains = np.empty((n_steps, 2, _N_FEEDBACK))
    for j in range(n_steps - 1, -1, -1):
        a, b = a_all[j], b_all[j]
        k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
        gains[j] = k
        p = q + a.T @ p @ (a - b @ k)
        p = 0.5 * (p + p.T)
    return gains


def replay(env: Any, solution: OracleSolution, feedback: bool = True) -> dict[str, Any]:
    """Fly the optimal controls through ``env`` (a ``LuFlightEnv``).

    Args:
        env: The task's env (built with the same arguments as the oracle's problem).
        solution: The oracle's optimum.
        feedback: Apply the tracking correction (else pure open loop).

    Returns:
        ``metrics`` (the env's end-of-episode metrics), ``time_s``, ``altitude_ft`` and
        ``altitude_error_ft`` of the flight, the largest correction applied (deg) and the largest
        altitude difference from the optimiser's path (ft).
    """
    base = env.unwrapped
    base.reset(seed=0)
    dt, n_steps = base.control_dt_s, base.max_episode_steps
    x_nom, u_nom = nominal_path(solution, dt, n_steps)
    action_map = ActionMap.of(base.airframe)
    lo, hi = action_map.lower, action_map.upper
    gains = (
        tracking_gains(base.airframe.arrays, x_nom, u_nom, dt, base.n_substeps)
        if feedback
        else None
    )
    times, alt, err = [0.0], [base.state[IH]], [base.state[IH] - base.reference.at(0.0)[0][IH]]
    largest = np.zeros(2)
    info: dict[str, Any] = {}
    for j in range(n_steps):
        u = u_nom[j].copy()
        if gains is not None:
            dx = base.state[:_N_FEEDBACK] - x_nom[j, :_N_FEEDBACK]
            u = u - gains[j] @ dx
        u = np.clip(u, lo, hi)
        largest = np.maximum(largest, np.abs(u - np.clip(u_nom[j], lo, hi)))
        action = action_map.to_action(u)
        _, _, terminated, truncated, info = base.step(action)
        t = base.time_s
        times.append(t)
        alt.append(base.state[IH])
        err.append(base.state[IH] - base.reference.at(t)[0][IH])
        if terminated or truncated:
            break
    time_s = np.asarray(times)
    h_opt = np.interp(time_s, solution.time_s, solution.states[:, IH])
    return {
        "metrics": dict(info["episode_metrics"]),
        "time_s": time_s,
        "altitude_ft": np.asarray(alt),
        "altitude_error_ft": np.asarray(err),
        "largest_correction_deg": {
            "stabilator": float(largest[0] / _DEG),
            "throttle": float(largest[1]),
        },
        "largest_altitude_difference_from_optimiser_ft": float(
            np.max(np.abs(np.asarray(alt) - h_opt))
        ),
    }


def bound_phase(time_s: np.ndarray, abs_error_ft: np.ndarray, level: float = 0.9) -> dict[str, Any]:
    """When the largest error occurs, and the spans where ``|e| >= level * max |e|``."""
    e_max = float(abs_error_ft.max())
    k = int(np.argmax(abs_error_ft))
    high = abs_error_ft >= level * e_max
    spans: list[list[float]] = []
    start = None
    for i, flag in enumerate(high):
        if flag and start is None:
            start = i
        if (not flag or i == high.size - 1) and start is not None:
            end = i if flag else i - 1
            spans.append([round(float(time_s[start]), 3), round(float(time_s[end]), 3)])
            start = None
    return {
        "time_of_largest_error_s": float(time_s[k]),
        f"spans_above_{int(level * 100)}pct_s": spans,
    }


def run_oracle(
    env_id: str,
    env_kwargs: dict[str, Any] | None = None,
    settings: Any = None,
    coarse_intervals: int | None = 60,
    progress: bool = False,
) -> dict[str, Any]:
    """The oracle of one task: optimise, replay with and without correction, summarise.

    Args:
        env_id: A LuControl env id.
        env_kwargs: ``gym.make`` keyword arguments (task arguments, ``perturbation``).
        settings: ``OracleSettings`` (defaults when ``None``).
        coarse_intervals: Intervals of the first, coarse solve (``None``: none).
        progress: Print IPOPT's log.

    Returns:
        A JSON-ready dict: the env's metrics of the corrected replay at the top level
        (``E_max_ft``, ``E_bar_ft``, ``max_mach_error``), whether the Challenge limits are
        attainable, when the bound is set, the optimiser's own numbers and timings, the open-loop
        replay's metrics and the agreement between replay and optimiser.
    """
    settings = settings or OracleSettings()
    env: Any = gym.make(env_id, **dict(env_kwargs or {})).unwrapped
    env.reset(seed=0)
    ground = getattr(env, "ground_altitude_ft", GROUND_ALTITUDE_FT)
    problem = OracleProblem(
        reference=env.reference,
        initial_state=env.state,
        control_lower=ActionMap.of(env.airframe).lower,
        control_upper=ActionMap.of(env.airframe).upper,
        ground_altitude_ft=-1e4 if ground is None else float(ground),
    )
    solution = solve_oracle_refined(
        problem, env.airframe, settings, coarse_intervals, progress=progress
    )
    corrected = replay(env, solution, feedback=True)
    open_loop = replay(env, solution, feedback=False)
    m = corrected["metrics"]
    opt_mach = float(np.max(np.abs(solution.mach_error)))
    attainable_opt = bool(
        solution.e_max_ft <= CHALLENGE_ALTITUDE_LIMIT_FT
        and (not problem.has_speed_reference or opt_mach <= CHALLENGE_MACH_LIMIT + 1e-4)
    )
    keep = ("E_max_ft", "E_bar_ft", "max_mach_error", "finished", "reason", "time_flown_s")
    return {
        "env_id": env_id,
        "env_args": {k: v for k, v in (env_kwargs or {}).items() if k != "perturbation"},
        "perturbation": dict((env_kwargs or {}).get("perturbation", {}) or {}),
        "tables_sha256": env.airframe.tables_sha256,
        "duration_s": env.reference.duration_s,
        "E_max_ft": m["E_max_ft"],
        "E_bar_ft": m["E_bar_ft"],
        "max_mach_error": m["max_mach_error"],
        "finished": m["finished"],
        "within_challenge_limits": m["within_challenge_limits"],
        "challenge_limits_attainable": attainable_opt,
        "challenge_limits": {
            "altitude_ft": CHALLENGE_ALTITUDE_LIMIT_FT,
            "mach": CHALLENGE_MACH_LIMIT,
        },
        "bound_set": {
            "optimiser": bound_phase(solution.time_s, np.abs(solution.altitude_error_ft)),
            "replay": bound_phase(corrected["time_s"], np.abs(corrected["altitude_error_ft"])),
        },
        "optimiser": {
            "E_max_ft": solution.e_max_ft,
            "E_bar_ft": solution.e_bar_ft,
            "max_mach_error": opt_mach,
            "mach_limit": settings.mach_limit if problem.has_speed_reference else None,
            "mach_limit_relaxed_by": solution.mach_excess,
            "max_alpha_deg": float(np.degrees(solution.states[:, 1].max())),
            "min_stabilator_deg": float(np.degrees(solution.controls[:, 0].min())),
            "max_stabilator_deg": float(np.degrees(solution.controls[:, 0].max())),
            "success": solution.success,
            "stages": solution.stages,
            "wall_time_s": solution.wall_time_s,
            "n_intervals": settings.n_intervals,
            "coarse_intervals": coarse_intervals,
            "grading": settings.grading,
            "surrogate": settings.surrogate,
        },
        "replay": {
            "correction": "time-varying LQR on the deviation from the optimal path",
            **{k: m[k] for k in keep},
            "largest_correction_deg": corrected["largest_correction_deg"],
            "largest_altitude_difference_from_optimiser_ft": corrected[
                "largest_altitude_difference_from_optimiser_ft"
            ],
            "E_max_minus_optimiser_ft": m["E_max_ft"] - solution.e_max_ft,
        },
        "open_loop_replay": {
            **{k: open_loop["metrics"][k] for k in keep},
            "largest_altitude_difference_from_optimiser_ft": open_loop[
                "largest_altitude_difference_from_optimiser_ft"
            ],
        },
        "_flight": {"solution": solution, "replay": corrected},
    }
