"""The oracle: the best achievable flight of a reference-tracking task, by optimal control.

For a task with reference ``s(t)`` on ``[0, t_f]`` (the env's own reference, its full duration) and
the aircraft's initial state ``x(0)``, two nonlinear programmes are solved in turn on the nominal
model (``.smooth_model``, the tables' smooth surrogates):

1. **Largest altitude error** (the task's E_max), in epigraph form:

       minimise    z + W_M w + w_u R(u)
       subject to  -z <= h(t_i) - h*(t_i) <= z,
                   |M(x(t_i)) - M*(t_i)| <= M_lim + w,  w >= 0      (when the task has a speed
                                                                     reference; M_lim = 0.01)
                   x' = f(x, u),  x(0) = x0,  u_lo <= u <= u_hi,  envelope bounds on x,

   at every collocation point ``t_i``. ``w`` relaxes the Mach limit only where no control history
   can hold it (``W_M`` = 1e5 ft per unit Mach makes the Mach limit come first); ``R`` is a small
   roughness penalty on the control rates (see ``control_smoothing_weight``).
2. **Integral error** (the task's E_bar): with the stage-1 bounds kept (``z <= z1 + tol``,
   ``w <= w1``), minimise ``(1 / t_f) integral |h - h*| dt`` written with slacks
   ``s_i >= |h(t_i) - h*(t_i)|`` and Simpson's rule, from the stage-1 optimum.

Transcription: Hermite-Simpson collocation (separated form) on ``N`` intervals graded from fine at
the start (where the exponential references ask the most) to coarse at the end,
``t_k = t_f (exp(c k / N) - 1) / (exp(c) - 1)``; the controls are piecewise linear (values at the
nodes, their mean at the midpoints). ``M*(t) = V*(t) / a(h*(t))`` with the run-time atmosphere, as
the environments score it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lucontrol_env.model.airframe import Airframe
from lucontrol_env.model.atmosphere import speed_of_sound_fps
from lucontrol_env.model.state import IALPHA, IH, ITHETA, IV, STATE_LOWER, STATE_UPPER
from lucontrol_env.tasks.references import Reference
from lucontrol_env.trajopt._casadi import require_casadi
from lucontrol_env.trajopt.smooth_model import SmoothModel, build_smooth_model

#: The Challenge's Mach error limit (Sec. VI), the default Mach constraint of the oracle.
MACH_LIMIT = 0.01
#: Weight of the Mach-limit relaxation, ft of altitude error per unit of Mach beyond the limit.
MACH_RELAXATION_WEIGHT_FT = 1e5


@dataclass(frozen=True)
class OracleSettings:
    """Transcription and solver settings.

    Attributes:
        n_intervals: Collocation intervals ``N`` over the whole task.
        grading: ``c`` of the mesh grading (0: uniform); the first interval is
            ``c / (exp(c) - 1)`` and the last ``c exp(c) / (exp(c) - 1)`` times the uniform one.
        mach_limit: Mach error limit (``None``: no Mach constraint).
        control_smoothing_weight: ``w_u``: ft of objective per unit of
            ``integral (d delta_H / dt / 1 rad/s)^2 + (d delta_T / dt / 100 deg/s)^2 dt``.
        second_stage: Also minimise E_bar with E_max held (stage 2).
        emax_tolerance_ft: How far stage 2 may let the largest error rise above stage 1's.
        max_iterations: IPOPT iteration limit per stage.
        tolerance: IPOPT tolerance.
        surrogate: Table surrogate (``"smooth_linear"`` or ``"cubic"``).
    """

    n_intervals: int = 400
    grading: float = 2.5
    mach_limit: float | None = MACH_LIMIT
    control_smoothing_weight: float = 1e-3
    second_stage: bool = True
    emax_tolerance_ft: float = 0.05
    max_iterations: int = 1500
    tolerance: float = 1e-7
    surrogate: str = "smooth_linear"

    def __post_init__(self) -> None:
        if not (isinstance(self.n_intervals, int) and 4 <= self.n_intervals <= 5000):
            raise ValueError(
                f"n_intervals must be an integer in [4, 5000]; got {self.n_intervals!r}"
            )
        if not (np.isfinite(self.grading) and 0.0 <= self.grading <= 10.0):
            raise ValueError(f"grading must be within [0, 10]; got {self.grading!r}")
        if self.mach_limit is not None and not (
            np.isfinite(self.mach_limit) and self.mach_limit > 0.0
        ):
            raise ValueError(f"mach_limit must be positive or None; got {self.mach_limit!r}")

    def mesh(self, duration_s: float) -> np.ndarray:
        """Node times ``t_0 = 0 < ... < t_N = t_f`` (see ``grading``)."""
        s = np.linspace(0.0, 1.0, self.n_intervals + 1)
        c = self.grading
        warped = s if c == 0.0 else np.expm1(c * s) / np.expm1(c)
        return duration_s * warped


@dataclass(frozen=True)
class OracleProblem:
    """One task: the reference, the start and the control box (internal units).

    Attributes:
        reference: The env's reference.
        initial_state: ``x(0)`` (6,), the env's start after any perturbation.
        control_lower: ``(stabilator_rad, throttle_deg)`` lower limits.
        control_upper: Upper limits.
        ground_altitude_ft: The env's ground (the flight may not go below it).
    """

    reference: Reference
    initial_state: np.ndarray
    control_lower: np.ndarray
    control_upper: np.ndarray
    ground_altitude_ft: float

    @property
    def has_speed_reference(self) -> bool:
        """Whether the task scores the Mach error (its velocity reference is defined)."""
        return bool(self.reference.mask[IV] > 0.0)


@dataclass
class OracleSolution:
    """The optimiser's flight.

    Attributes:
        time_s: Collocation points (nodes and midpoints), shape ``(2N + 1,)``.
        states: States there, ``(2N + 1, 6)``.
        controls: Controls there (piecewise linear between nodes), ``(2N + 1, 2)``.
        altitude_error_ft: ``h - h*`` there.
        mach_error: ``M - M*`` there (zeros without a speed reference).
        e_max_ft: Stage-1 optimum ``z`` (largest altitude error at the points).
        e_bar_ft: ``(1 / t_f) integral |h - h*| dt`` of the final stage (Simpson).
        mach_excess: Stage-1 ``w`` (0 when the Mach limit holds).
        stages: Per stage: IPOPT status, iterations, wall time, objective.
        wall_time_s: Building and solving, all stages.
        settings: The settings used.
    """

    time_s: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    altitude_error_ft: np.ndarray
    mach_error: np.ndarray
    e_max_ft: float
    e_bar_ft: float
    mach_excess: float
    stages: list[dict[str, Any]]
    wall_time_s: float
    settings: OracleSettings
    record: dict[str, Any] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """Every stage converged."""
        return all(s["success"] for s in self.stages)


def reference_samples(reference: Reference, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(s(t), M*(t))`` at ``time_s``: the reference states (linear interpolation, as the envs
    read them) and the reference Mach ``V*(t) / a(h*(t))`` (run-time atmosphere)."""
    grid = reference.time_s
    s = np.column_stack([np.interp(time_s, grid, c) for c in reference.state.T])
    a = np.array([float(speed_of_sound_fps(h)) for h in s[:, IH]])
    return s, s[:, IV] / a


def _initial_guess(problem: OracleProblem, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """States: the reference's altitude, speed and pitch with the start's angle of attack;
    controls: the start's."""
    s, _ = reference_samples(problem.reference, time_s)
    x0 = problem.initial_state
    x = np.tile(x0, (time_s.size, 1))
    mask = problem.reference.mask
    for i in (IV, ITHETA, IH):
        if mask[i] > 0.0:
            x[:, i] = s[:, i]
    x[0] = x0
    x[:, 5] = x0[5] + np.concatenate([[0.0], np.cumsum(np.diff(time_s) * x[1:, IV])])
    u = np.tile(np.clip(problem.reference.initial_control, problem.control_lower,
                        problem.control_upper), (time_s.size, 1))  # fmt: skip
    return x, u


def solve_oracle(
    problem: OracleProblem,
    airframe: Airframe,
    settings: OracleSettings | None = None,
    model: SmoothModel | None = None,
    progress: bool = False,
    guess: OracleSolution | None = None,
) -> OracleSolution:
    """Solve both stages (see the module docstring).

    Args:
        problem: The task.
        airframe: Nominal tables (the surrogates are built on them).
        settings: Transcription and solver settings.
        model: A prebuilt ``SmoothModel`` of ``airframe`` (built when ``None``).
        progress: Print IPOPT's log.
        guess: A previous solution (e.g. on a coarser mesh), interpolated onto this mesh as
            the starting point (IPOPT then starts warm); the reference and the start when ``None``.

    Returns:
        The optimiser's flight; ``success`` says whether IPOPT converged in every stage.
    """
    ca = require_casadi()
    settings = settings or OracleSettings()
    start = time.perf_counter()
    model = model or build_smooth_model(airframe, settings.surrogate)  # type: ignore[arg-type]
    t_f = problem.reference.duration_s
    nodes = settings.mesh(t_f)
    n = settings.n_intervals
    h_int = np.diff(nodes)
    t_pts = np.empty(2 * n + 1)
    t_pts[0::2] = nodes
    t_pts[1::2] = nodes[:-1] + 0.5 * h_int
    s_ref, mach_ref = reference_samples(problem.reference, t_pts)
    h_ref = s_ref[:, IH]
    x0 = np.asarray(problem.initial_state, dtype=float)

    # Scaling: x = offset + scale * z.
    x_off = np.array([x0[IV], 0.0, 0.0, 0.0, x0[IH], x0[5]])
    x_sc = np.array([100.0, 0.1, 0.1, 0.1, 100.0, max(1.0, x0[IV] * t_f)])
    u_lo, u_hi = np.asarray(problem.control_lower), np.asarray(problem.control_upper)
    u_off, u_sc = 0.5 * (u_lo + u_hi), 0.5 * (u_hi - u_lo)
    n_pts = 2 * n + 1

    zs, vs = ca.SX.sym("z", 6), ca.SX.sym("v", 2)
    xs = ca.DM(x_off) + ca.DM(x_sc) * zs
    us = ca.DM(u_off) + ca.DM(u_sc) * vs
    f_scaled = ca.Function("fs", [zs, vs], [model.dynamics(xs, us) / ca.DM(x_sc)])
    mach_scaled = ca.Function("ms", [zs], [model.mach(xs)])

    Z = ca.MX.sym("Z", 6, n_pts)
    V = ca.MX.sym("V", 2, n + 1)
    zeta = ca.MX.sym("zeta")  # largest altitude error / 10 ft
    omega = ca.MX.sym("omega")  # Mach excess / MACH_LIMIT
    slack = ca.MX.sym("S", 1, n_pts)  # |e_h| / 10 ft
    v_pts = ca.MX.zeros(2, n_pts)
    v_pts[:, 0::2] = V
    v_pts[:, 1::2] = 0.5 * (V[:, :-1] + V[:, 1:])
    F = f_scaled.map(n_pts)(Z, v_pts)
    zk, zm, zk1 = Z[:, 0:-1:2], Z[:, 1::2], Z[:, 2::2]
    fk, fm, fk1 = F[:, 0:-1:2], F[:, 1::2], F[:, 2::2]
    hh = ca.repmat(ca.DM(h_int).T, 6, 1)
    defects = [
        ca.vec(zm - 0.5 * (zk + zk1) - hh * (fk - fk1) / 8.0),
        ca.vec(zk1 - zk - hh * (fk + 4.0 * fm + fk1) / 6.0),
    ]
    e_h = (x_off[IH] + x_sc[IH] * Z[IH, :] - ca.DM(h_ref).T) / 10.0  # units of 10 ft
    g = [
        *defects,
        ca.vec(e_h - zeta),
        ca.vec(-e_h - zeta),
        ca.vec(slack - e_h),
        ca.vec(slack + e_h),
    ]
    n_def = 12 * n
    ubg = [np.zeros(n_def), np.zeros(2 * n_pts), np.full(2 * n_pts, np.inf)]
    lbg = [np.zeros(n_def), np.full(2 * n_pts, -np.inf), np.zeros(2 * n_pts)]
    mach_lim = settings.mach_limit if problem.has_speed_reference else None
    if mach_lim is not None:
        e_m = mach_scaled.map(n_pts)(Z) - ca.DM(mach_ref).T
        g += [ca.vec(e_m - mach_lim * (1.0 + omega)), ca.vec(-e_m - mach_lim * (1.0 + omega))]
        lbg.append(np.full(2 * n_pts, -np.inf))
        ubg.append(np.zeros(2 * n_pts))
    # Path: Mach inside the tables.
    mach_max = float(airframe.arrays.mach[-1])
    g.append(ca.vec(mach_scaled.map(n_pts)(Z)))
    lbg.append(np.full(n_pts, float(airframe.arrays.mach[0])))
    ubg.append(np.full(n_pts, mach_max))

    dv = V[:, 1:] - V[:, :-1]
    rate_sc = np.array([u_sc[0] / 1.0, u_sc[1] / 100.0])  # scaled rate -> (1 rad/s, 100 deg/s)
    roughness = ca.sum2(ca.sum1((ca.DM(rate_sc) * dv) ** 2) / ca.DM(h_int).T)
    smooth_w = settings.control_smoothing_weight / 10.0
    simpson = np.zeros(n_pts)
    simpson[0:-1:2] += h_int / 6.0
    simpson[2::2] += h_int / 6.0
    simpson[1::2] += 4.0 * h_int / 6.0
    e_bar = ca.mtimes(slack, ca.DM(simpson)) / t_f  # units of 10 ft

    w = ca.vertcat(ca.vec(Z), ca.vec(V), zeta, omega, ca.vec(slack))
    # Bounds.
    alpha_lo = max(STATE_LOWER[IALPHA], float(airframe.arrays.alpha_rad[0]))
    alpha_hi = min(STATE_UPPER[IALPHA], float(airframe.arrays.alpha_rad[-1]))
    x_lo = np.array([max(STATE_LOWER[IV], 100.0), alpha_lo, -np.pi, -3.0,
                     problem.ground_altitude_ft + 1.0, -np.inf])  # fmt: skip
    x_hi = np.array([STATE_UPPER[IV], alpha_hi, np.pi, 3.0, STATE_UPPER[IH], np.inf])
    z_lo = np.tile(((x_lo - x_off) / x_sc)[:, None], (1, n_pts))
    z_hi = np.tile(((x_hi - x_off) / x_sc)[:, None], (1, n_pts))
    z_lo[:, 0] = z_hi[:, 0] = (x0 - x_off) / x_sc
    lbw = np.concatenate([z_lo.ravel("F"), -np.ones(2 * (n + 1)), [0.0, 0.0], np.zeros(n_pts)])
    ubw = np.concatenate([z_hi.ravel("F"), np.ones(2 * (n + 1)), [np.inf, np.inf],
                          np.full(n_pts, np.inf)])  # fmt: skip
    if mach_lim is None:
        ubw[-n_pts - 1] = 0.0  # omega unused
    if guess is None:
        x_guess, u_guess = _initial_guess(problem, t_pts)
    else:
        x_guess = np.column_stack([np.interp(t_pts, guess.time_s, c) for c in guess.states.T])
        u_guess = np.column_stack([np.interp(t_pts, guess.time_s, c) for c in guess.controls.T])
    e_guess = np.abs(x_guess[:, IH] - h_ref) / 10.0
    w0 = np.concatenate([((x_guess - x_off) / x_sc).ravel(), ((u_guess[0::2] - u_off) / u_sc).ravel(),
                         [e_guess.max() + 1.0, 0.0], e_guess + 0.1])  # fmt: skip
    w0 = np.clip(w0, lbw, ubw)
    g_all = ca.vertcat(*g)
    lbg_all, ubg_all = np.concatenate(lbg), np.concatenate(ubg)

    options = {
        "expand": False,
        "print_time": False,
        "ipopt.print_level": 5 if progress else 0,
        "ipopt.sb": "yes",
        "ipopt.max_iter": settings.max_iterations,
        "ipopt.tol": settings.tolerance,
        "ipopt.acceptable_tol": 1e-5,
        "ipopt.linear_solver": "mumps",
    }
    stage1 = zeta + MACH_RELAXATION_WEIGHT_FT * (mach_lim or 0.0) / 10.0 * omega
    stage1 = stage1 + smooth_w * roughness + 1e-4 * e_bar  # slacks tied down gently
    stages: list[dict[str, Any]] = []

    def run(objective: Any, lbw_: np.ndarray, ubw_: np.ndarray, w_init: np.ndarray,
            warm: bool, name: str) -> np.ndarray:  # fmt: skip
        opts = dict(options)
        if warm:
            opts["ipopt.mu_init"] = 1e-5
            opts["ipopt.warm_start_init_point"] = "yes"
            for key in ("bound_push", "bound_frac", "slack_bound_push", "slack_bound_frac"):
                opts[f"ipopt.{key}"] = 1e-8
        t0 = time.perf_counter()
        solver = ca.nlpsol(name, "ipopt", {"x": w, "f": objective, "g": g_all}, opts)
        t_build = time.perf_counter() - t0
        sol = solver(x0=w_init, lbx=lbw_, ubx=ubw_, lbg=lbg_all, ubg=ubg_all)
        stats = solver.stats()
        stages.append({
            "stage": name,
            "success": bool(stats.get("success", False)),
            "status": str(stats.get("return_status", "unknown")),
            "iterations": int(stats.get("iter_count", -1)),
            "wall_time_s": time.perf_counter() - t0,
            "objective": float(sol["f"]),
            "build_time_s": t_build,
            "timings_s": {k: round(float(v), 3) for k, v in stats.items() if k.startswith("t_wall_")},
        })  # fmt: skip
        return np.asarray(sol["x"]).ravel()

    w1 = run(stage1, lbw, ubw, w0, guess is not None, "emax")
    i_zeta = 6 * n_pts + 2 * (n + 1)
    zeta1, omega1 = float(w1[i_zeta]), float(w1[i_zeta + 1])
    w_final = w1
    if settings.second_stage:
        lbw2, ubw2 = lbw.copy(), ubw.copy()
        ubw2[i_zeta] = zeta1 + settings.emax_tolerance_ft / 10.0
        ubw2[i_zeta + 1] = omega1 + 1e-6
        w2 = run(e_bar + smooth_w * roughness, lbw2, ubw2, w1, True, "ebar")
        if stages[-1]["success"]:
            w_final = w2
    zf = w_final[: 6 * n_pts].reshape(n_pts, 6)
    states = x_off + x_sc * zf
    vf = w_final[6 * n_pts : i_zeta].reshape(n + 1, 2)
    u_nodes = u_off + u_sc * vf
    controls = np.empty((n_pts, 2))
    controls[0::2] = u_nodes
    controls[1::2] = 0.5 * (u_nodes[:-1] + u_nodes[1:])
    err = states[:, IH] - h_ref
    mach = np.asarray(model.mach.map(n_pts)(states.T)).ravel()
    mach_err = mach - mach_ref if problem.has_speed_reference else np.zeros(n_pts)
    return OracleSolution(
        time_s=t_pts,
        states=states,
        controls=controls,
        altitude_error_ft=err,
        mach_error=mach_err,
        e_max_ft=zeta1 * 10.0,
        e_bar_ft=float(simpson @ np.abs(err)) / t_f,
        mach_excess=omega1 * (mach_lim or 0.0),
        stages=stages,
        wall_time_s=time.perf_counter() - start,
        settings=settings,
        record={"tables_sha256": airframe.tables_sha256, "surrogate": settings.surrogate},
    )


def solve_oracle_refined(
    problem: OracleProblem,
    airframe: Airframe,
    settings: OracleSettings | None = None,
    coarse_intervals: int | None = 60,
    model: SmoothModel | None = None,
    progress: bool = False,
) -> OracleSolution:
    """``solve_oracle`` on ``coarse_intervals`` (stage 1 only), then on the settings' mesh
    from the coarse optimum (warm start). ``stages`` lists the coarse stage first."""
    from dataclasses import replace

    settings = settings or OracleSettings()
    model = model or build_smooth_model(airframe, settings.surrogate)  # type: ignore[arg-type]
    if coarse_intervals is None or coarse_intervals >= settings.n_intervals:
        return solve_oracle(problem, airframe, settings, model, progress)
    coarse_settings = replace(settings, n_intervals=coarse_intervals, second_stage=False)
    coarse = solve_oracle(problem, airframe, coarse_settings, model, progress)
    fine = solve_oracle(problem, airframe, settings, model, progress, guess=coarse)
    for stage in coarse.stages:
        stage["stage"] = f"coarse-{stage['stage']}"
    fine.stages = coarse.stages + fine.stages
    fine.wall_time_s += coarse.wall_time_s
    fine.record["coarse_intervals"] = coarse_intervals
    return fine
