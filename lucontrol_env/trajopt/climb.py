"""Minimum time to climb of the LuControl airframe: the paper's reference trajectory.

The full longitudinal model of ``lucontrol_env.model.dynamics`` (Eqs. 15-20), state
``x = (V_fps, alpha_rad, theta_rad, q_rad_s, h_ft, d_ft)``, controls
``u = (stabilator_rad, throttle_deg)``:

    V'     = [T cos(alpha) - D - m g sin(gamma)] / m
    alpha' = [-T sin(alpha) - L + m g cos(gamma)] / (m V) + q
    theta' = q,   q' = qbar S c [Cm(alpha, M, dH) + Cmq(M) q c / (2V)] / I_y
    h'     = V sin(gamma),   d' = V cos(gamma),          gamma = theta - alpha,

with ``L = qbar S CL(alpha, M, dH)``, ``D = qbar S CD(alpha, M, dH)``, ``T = T(dT, h, M)``,
``qbar = rho(h) V^2 / 2`` and ``M = V / a(h)``.

Problem (all choices are arguments of ``solve_min_time_climb``):

* initial state: the paper's Eq. 21, ``V = 400 ft/s, alpha = theta = 5 deg, q = h = d = 0``;
* final conditions: ``h(t_f) = target``, level flight ``gamma(t_f) = 0`` and ``q(t_f) = 0``;
  speed free (the paper's reference ends at 50,000 ft without a prescribed speed);
* controls: stabilator within the airframe's limits (-25..+15 deg); throttle from idle (20 deg)
  up to ``throttle_max_deg``, by default **127 deg**, not the 135 deg of full afterburner. The
  paper's reference "is operating at a throttle setting close to the maximum value (127 deg)",
  and that margin is what lets a feedback controller make up a thrust deficit (its remaining
  errors are "mostly due to throttle-setting saturation"); a reference at 135 deg would leave
  none;
* path: above the ground and a safe-altitude floor, ``h >= h_g + F tanh((d / L)^2)`` with the
  environments' ground ``h_g = -35 ft`` (``lucontrol_env.sim.kernel.GROUND_ALTITUDE_FT``; the
  Eq. 21 state is the 35 ft takeoff screen height) and, by default, ``F = 2,000 ft``,
  ``L = 15,000 ft``; angle of attack inside the attached-flow range, where the tables'
  lift-curve slope is still at least 75 % of its linear value at every Mach
  (``attached_flow_alpha_range_rad``); load factor ``n = L / W`` within
  ``(-3.0, 7.33)``, the F-15-class structural limits; Mach inside the tables.

Why the ground is not ``h = 0``. The Eq. 21 state is not in equilibrium on this airframe: at
400 ft/s and 5 deg the lift (with the thrust's vertical share) is about 0.65 of the weight, and
pitching up needs a trailing-edge-up stabilator whose tail download first *lowers* the lift (the
short-period response is non-minimum-phase in altitude). So every control history sinks for the
first two seconds, by about 6 ft on the optimum. With a ground at ``h = 0`` the continuous
problem is (all but) infeasible, and its discretisations give mesh-dependent non-answers: on the
shipped tables and the default settings otherwise, 66 s with 60 Hermite-Simpson intervals, 88 s
with 80, 110 s with 100, and "infeasible" with 150, the stabilator chattering between its limits
in the first second. With the environments' own ground the optimum converges with the mesh
(59.40 s to 0.002 s from 60 to 150 Hermite-Simpson intervals; 59.39 and 59.40 s from 30 and 50
Radau intervals of degree 3) and the stabilator is smooth.

Surrogate of the run-time tables. The run-time model interpolates its tables linearly (the
discontinuous Jacobians are part of the paper's challenge), which an interior-point method cannot
use. Two smooth surrogates over the *same grids* are available (``.surrogates``):
``"smooth_linear"`` (the default) is CasADi's smoothed multilinear B-spline, identical to the
run-time interpolation except within 10 % of a spacing around each grid line where the corner is
rounded (C1), so the optimum is very nearly a trajectory of the run-time model and the tracking
correction of ``lucontrol_env.tasks.references`` stays small; ``"cubic"`` is the not-a-knot cubic
B-spline through all table points (C2, often fewer IPOPT iterations, but it departs from the
linear model between points, most near the stall break). The axes are padded with the edge
value held, the run-time model's own behaviour beyond a table. The atmosphere is the smooth 1976
standard of ``.smooth_atmosphere`` (within 0.1 % of ``lucontrol_env.model.atmosphere``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from lucontrol_env.model.airframe import G_FPS2, Airframe, load_airframe
from lucontrol_env.model.state import STATE_NAMES
from lucontrol_env.sim.kernel import GROUND_ALTITUDE_FT
from lucontrol_env.trajopt._casadi import require_casadi
from lucontrol_env.trajopt.collocation import (
    CollocationSettings,
    InitialGuess,
    Method,
    MinTimeProblem,
    TrajoptResult,
    solve_min_time,
)
from lucontrol_env.trajopt.smooth_atmosphere import smooth_atmosphere
from lucontrol_env.trajopt.surrogates import SurrogateKind, smooth_table

_DEG = np.pi / 180.0
CONTROL_NAMES = ("stabilator_rad", "throttle_deg")
INITIAL_STATE = np.array([400.0, 5.0 * _DEG, 5.0 * _DEG, 0.0, 0.0, 0.0])
"""The paper's Eq. 21 initial state (V ft/s, alpha rad, theta rad, q rad/s, h ft, d ft)."""


@dataclass(frozen=True)
class ClimbOptions:
    """Problem choices of the minimum-time climb (units in the names).

    Attributes:
        target_altitude_ft: Final altitude h(t_f).
        throttle_max_deg: Upper throttle bound of the reference (power-lever angle).
        alpha_min_rad: Lower angle-of-attack bound.
        alpha_max_rad: Upper angle-of-attack bound (attached flow).
        load_factor_min: Lower bound of n = L / W.
        load_factor_max: Upper bound of n = L / W.
        final_level_flight: Impose gamma(t_f) = 0 and q(t_f) = 0.
        surrogate: ``"smooth_linear"`` or ``"cubic"`` (see the module docstring).
        safe_altitude_ft: Height F of the safe-altitude floor above the ground (0 for none).
        safe_altitude_distance_ft: Down-range scale L of the floor.
        ground_altitude_ft: The ground h_g in the altitude datum of Eq. 21.
        throttle_fixed: Hold the throttle at ``throttle_max_deg`` (the stabilator is then the
            only control of the optimiser).
    """

    target_altitude_ft: float
    throttle_max_deg: float
    alpha_min_rad: float
    alpha_max_rad: float
    load_factor_min: float
    load_factor_max: float
    final_level_flight: bool
    surrogate: SurrogateKind
    safe_altitude_ft: float = 0.0
    safe_altitude_distance_ft: float = 15_000.0
    throttle_fixed: bool = False
    ground_altitude_ft: float = -35.0

    def as_record(self) -> dict[str, Any]:
        """The options in display units, for the result's record."""
        return {
            "target_altitude_ft": self.target_altitude_ft,
            "throttle_max_deg": self.throttle_max_deg,
            "alpha_min_deg": self.alpha_min_rad / _DEG,
            "alpha_max_deg": self.alpha_max_rad / _DEG,
            "load_factor_min": self.load_factor_min,
            "load_factor_max": self.load_factor_max,
            "final_level_flight": self.final_level_flight,
            "surrogate": self.surrogate,
            "safe_altitude_ft": self.safe_altitude_ft,
            "safe_altitude_distance_ft": self.safe_altitude_distance_ft,
            "throttle_fixed": self.throttle_fixed,
            "ground_altitude_ft": self.ground_altitude_ft,
        }


def attached_flow_alpha_range_rad(
    airframe: Airframe, slope_fraction: float = 0.75
) -> tuple[float, float]:
    """Attached-flow angle-of-attack range of the tables.

    At zero stabilator and for every Mach of the grid, the lift-curve slope ``dCL/dalpha`` of each
    alpha cell is compared with its linear value, that of the cell starting at ``alpha = 0``.
    Walking up (down) from zero, the range ends at the near edge of the first cell whose slope has
    fallen below ``slope_fraction`` of the linear value (separation has set in); the narrowest
    range over Mach is returned.

    Args:
        airframe: The airframe (its tables).
        slope_fraction: Fraction of the linear lift-curve slope that still counts as attached.

    Returns:
        ``(alpha_min_rad, alpha_max_rad)``.
    """
    arrays = airframe.arrays
    alpha = arrays.alpha_rad
    k = int(np.argmin(np.abs(arrays.stabilator_rad)))
    slope = np.diff(arrays.cl[:, :, k], axis=0) / np.diff(alpha)[:, None]  # (cells, Mach)
    i0 = int(np.searchsorted(alpha, 0.0, side="right") - 1)
    upper, lower = [], []
    for j in range(slope.shape[1]):
        separated = slope[:, j] < slope_fraction * slope[i0, j]
        above = np.nonzero(separated[i0:])[0]
        below = np.nonzero(separated[:i0][::-1])[0]
        upper.append(alpha[i0 + above[0]] if above.size else alpha[-1])
        lower.append(alpha[i0 - below[0]] if below.size else alpha[0])
    return float(max(lower)), float(min(upper))


@dataclass(frozen=True)
class ClimbSurrogates:
    """Smooth stand-ins for the run-time look-ups (callables on CasADi scalars)."""

    cl: Any
    cd: Any
    cm: Any
    cmq_per_rad: Any
    thrust_lbf: Any


def build_climb_surrogates(airframe: Airframe, kind: SurrogateKind) -> ClimbSurrogates:
    """Surrogates of CL, CD, Cm (alpha, M, dH), Cmq (M) and T (dT, h, M) on the run-time grids."""
    a = airframe.arrays
    aero_grid = [a.alpha_rad, a.mach, a.stabilator_rad]
    return ClimbSurrogates(
        cl=smooth_table("cl", aero_grid, a.cl, kind, padding="hold"),
        cd=smooth_table("cd", aero_grid, a.cd, kind, padding="hold"),
        cm=smooth_table("cm", aero_grid, a.cm, kind, padding="hold"),
        cmq_per_rad=smooth_table("cmq", [a.cmq_mach], a.cmq_per_rad, kind, padding="hold"),
        thrust_lbf=smooth_table(
            "thrust_lbf",
            [a.throttle_deg, a.thrust_altitude_ft, a.thrust_mach],
            a.thrust_lbf,
            kind,
            padding="hold",
        ),
    )


def climb_problem(airframe: Airframe, options: ClimbOptions) -> MinTimeProblem:
    """The minimum-time climb as a ``MinTimeProblem`` (see the module docstring)."""
    ca = require_casadi()
    tables = build_climb_surrogates(airframe, options.surrogate)
    arrays = airframe.arrays
    mass, s, c = airframe.mass_slug, airframe.wing_area_ft2, airframe.mac_ft
    inertia = airframe.inertia_yy_slug_ft2
    weight = mass * G_FPS2

    def forces(x: Any, u: Any) -> dict[str, Any]:
        v, alpha, _, q, h, _ = ca.vertsplit(x)
        stab, throttle = u[0], u[1]
        _, _, rho, a_sound = smooth_atmosphere(h)
        mach = v / a_sound
        qbar_s = 0.5 * rho * v**2 * s
        moment = (
            qbar_s
            * c
            * (tables.cm(alpha, mach, stab) + tables.cmq_per_rad(mach) * q * c / (2.0 * v))
        )
        return {
            "lift": qbar_s * tables.cl(alpha, mach, stab),
            "drag": qbar_s * tables.cd(alpha, mach, stab),
            "moment": moment,
            "thrust": tables.thrust_lbf(throttle, h, mach),
            "mach": mach,
        }

    def dynamics(x: Any, u: Any) -> Any:
        v, alpha, theta, q, _, _ = ca.vertsplit(x)
        f = forces(x, u)
        gamma = theta - alpha
        return ca.vertcat(
            (f["thrust"] * ca.cos(alpha) - f["drag"] - weight * ca.sin(gamma)) / mass,
            (-f["thrust"] * ca.sin(alpha) - f["lift"] + weight * ca.cos(gamma)) / (mass * v) + q,
            q,
            f["moment"] / inertia,
            v * ca.sin(gamma),
            v * ca.cos(gamma),
        )

    floor_ft, floor_distance_ft = options.safe_altitude_ft, options.safe_altitude_distance_ft
    ground_ft = options.ground_altitude_ft

    def path(x: Any, u: Any) -> Any:
        f = forces(x, u)
        clearance_ft = x[4] - ground_ft - floor_ft * ca.tanh((x[5] / floor_distance_ft) ** 2)
        return ca.vertcat(f["lift"] / weight, f["mach"], clearance_ft / 1000.0)

    def level_flight(x: Any) -> Any:
        return ca.vertcat(x[2] - x[1], x[3])

    inf = np.inf
    target = options.target_altitude_ft
    final_lower = np.array([-inf, -inf, -inf, -inf, target, -inf])
    final_upper = np.array([inf, inf, inf, inf, target, inf])
    return MinTimeProblem(
        dynamics=dynamics,
        state_names=STATE_NAMES,
        control_names=CONTROL_NAMES,
        # The altitude bound is loose: the clearance path constraint is the ground.
        state_lower=[100.0, options.alpha_min_rad, -np.pi / 2, -1.0, ground_ft - 1000.0, -1e3],
        state_upper=[3000.0, options.alpha_max_rad, np.pi / 2, 1.0, target + 10_000.0, 1e7],
        control_lower=[
            airframe.stabilator_min_deg * _DEG,
            options.throttle_max_deg if options.throttle_fixed else airframe.throttle_min_deg,
        ],
        control_upper=[airframe.stabilator_max_deg * _DEG, options.throttle_max_deg],
        initial_state_lower=INITIAL_STATE,
        initial_state_upper=INITIAL_STATE,
        final_state_lower=final_lower,
        final_state_upper=final_upper,
        final_time_bounds_s=(20.0, 900.0),
        state_scale=[1000.0, 0.1, 0.3, 0.1, target, 1e5],
        control_scale=[0.2, 100.0],
        path_constraints=path,
        path_lower=[options.load_factor_min, float(arrays.mach[0]), 0.0],
        path_upper=[options.load_factor_max, float(arrays.mach[-1]), inf],
        path_scale=[5.0, 1.0, 1.0],
        final_constraints=level_flight if options.final_level_flight else None,
        final_lower=[0.0, 0.0] if options.final_level_flight else [],
        final_upper=[0.0, 0.0] if options.final_level_flight else [],
        final_scale=[0.1, 0.1] if options.final_level_flight else None,
    )


def climb_guess(options: ClimbOptions, final_time_s: float = 150.0) -> InitialGuess:
    """A rough climb: level acceleration, then a steady climb at 20 deg, throttle at its bound.

    The first fifth of the time accelerates at sea level from 400 to 900 ft/s; the rest climbs
    steadily to the target with the speed easing to 800 ft/s, ``alpha = 4 deg``, ``q = 0``.
    """
    t = final_time_s * np.array([0.0, 0.2, 0.3, 0.9, 1.0])
    v = np.array([400.0, 900.0, 900.0, 800.0, 800.0])
    gamma = np.array([0.0, 0.0, 20.0, 20.0, 0.0]) * _DEG
    alpha = np.array([5.0, 3.0, 4.0, 4.0, 4.0]) * _DEG
    h_dot = v * np.sin(gamma)
    h = np.concatenate([[0.0], np.cumsum(0.5 * (h_dot[1:] + h_dot[:-1]) * np.diff(t))])
    h *= options.target_altitude_ft / h[-1]
    d = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    states = np.column_stack([v, alpha, gamma + alpha, np.zeros_like(t), h, d])
    states[0] = INITIAL_STATE
    controls = np.column_stack(
        [np.full_like(t, -2.0 * _DEG), np.full_like(t, options.throttle_max_deg)]
    )
    return InitialGuess(t, states, controls)


def solve_min_time_climb(
    target_altitude_ft: float = 50_000.0,
    n_intervals: int = 80,
    progress: bool = True,
    method: Method = "hermite-simpson",
    degree: int = 3,
    throttle_max_deg: float = 127.0,
    surrogate: SurrogateKind = "smooth_linear",
    load_factor_bounds: tuple[float, float] = (-3.0, 7.33),
    alpha_range_deg: tuple[float, float] | None = None,
    final_level_flight: bool = True,
    coarse_intervals: int | None = 30,
    control_smoothing_weight: float = 3e-4,
    safe_altitude_ft: float = 2_000.0,
    safe_altitude_distance_ft: float = 15_000.0,
    throttle_fixed: bool = True,
    ground_altitude_ft: float | None = None,
    max_iterations: int = 1000,
    airframe: Airframe | None = None,
) -> TrajoptResult:
    """Minimum time to climb of the airframe from the paper's Eq. 21 state.

    Solved first on a coarse mesh of ``coarse_intervals`` from ``climb_guess``, then on
    ``n_intervals`` from the coarse optimum.

    Args:
        target_altitude_ft: Final altitude, ft.
        n_intervals: Mesh intervals of the final solve.
        progress: Print IPOPT's iteration log.
        method: ``"hermite-simpson"`` or ``"radau"``.
        degree: Radau points per interval.
        throttle_max_deg: Upper throttle bound, deg of power-lever angle (127 leaves
            authority for feedback; see the module docstring).
        surrogate: ``"smooth_linear"`` or ``"cubic"`` table surrogate.
        load_factor_bounds: Bounds on ``n = L / W``.
        alpha_range_deg: Angle-of-attack bounds, deg; the attached-flow range of the tables
            (``attached_flow_alpha_range_rad``) when ``None``.
        final_level_flight: Impose ``gamma(t_f) = 0`` and ``q(t_f) = 0``.
        coarse_intervals: Intervals of the first solve (``None`` to skip it).
        control_smoothing_weight: Weight ``w`` of the control-roughness penalty
            (``.collocation``). The stabilator enters the dynamics nearly linearly and the
            cost not at all (a singular control); without the penalty IPOPT does not converge
            in 1,000 iterations. It costs little time: 59.35, 59.40 and 59.52 s for
            ``w = 1e-4, 3e-4, 1e-3`` on the shipped tables.
        safe_altitude_ft: Height F of the safe-altitude floor
            ``h >= h_g + F tanh((d / L)^2)``: without it the optimum skims the ground for the
            first ~18 s, where any perturbation of the start is an immediate crash; the floor
            (default F = 2,000 ft, a climb-out like a departure's minimum climb gradient) keeps
            the reference clear of the ground so perturbed starts have room to recover, for
            about 0.2 s of climb time. 0 removes it.
        safe_altitude_distance_ft: Down-range scale L of the floor (the floor reaches 76 % of
            F at d = L; its slope is zero at the start, where the aircraft is level).
        throttle_fixed: Hold the throttle at ``throttle_max_deg`` throughout (default; the
            stabilator is then the only control of the optimiser). With the throttle free the
            optimum keeps it on that bound anyway (59.398 s either way), so holding it only
            makes the problem smaller. The paper's reference flies near 127 deg throughout
            and its controllers' remaining errors come from that throttle saturation.
        ground_altitude_ft: The ground, ft in the Eq. 21 datum;
            ``lucontrol_env.sim.kernel.GROUND_ALTITUDE_FT`` (-35 ft) when ``None``. A ground at
            0 makes the problem ill-posed (see the module docstring).
        max_iterations: IPOPT iteration limit of each solve.
        airframe: The airframe; ``lucontrol_env.model.airframe.load_airframe`` when ``None``.

    Returns:
        The optimum with states in the layout of ``lucontrol_env.model.state`` and controls
        ``(stabilator_rad, throttle_deg)``; ``wall_time_s`` covers both solves;
        ``problem_settings`` records the options, the coarse solve and the wall times.
    """
    if airframe is None:
        airframe = load_airframe()
    if ground_altitude_ft is None:
        ground_altitude_ft = GROUND_ALTITUDE_FT
    if alpha_range_deg is None:
        alpha_min_rad, alpha_max_rad = attached_flow_alpha_range_rad(airframe)
    else:
        alpha_min_rad, alpha_max_rad = (a * _DEG for a in alpha_range_deg)
    options = ClimbOptions(
        target_altitude_ft=target_altitude_ft,
        throttle_max_deg=throttle_max_deg,
        alpha_min_rad=alpha_min_rad,
        alpha_max_rad=alpha_max_rad,
        load_factor_min=load_factor_bounds[0],
        load_factor_max=load_factor_bounds[1],
        final_level_flight=final_level_flight,
        surrogate=surrogate,
        safe_altitude_ft=safe_altitude_ft,
        safe_altitude_distance_ft=safe_altitude_distance_ft,
        throttle_fixed=throttle_fixed,
        ground_altitude_ft=ground_altitude_ft,
    )
    problem = climb_problem(airframe, options)
    record: dict[str, Any] = {"problem": "min_time_climb", **options.as_record()}
    record["tables_sha256"] = airframe.tables_sha256
    guess = climb_guess(options)

    def settings(n: int, warm_start: bool = False) -> CollocationSettings:
        return CollocationSettings(
            method=method,
            n_intervals=n,
            degree=degree,
            control_smoothing_weight=control_smoothing_weight,
            max_iterations=max_iterations,
            warm_start=warm_start,
            progress=progress,
        )

    wall_time_s = 0.0
    if coarse_intervals is not None and coarse_intervals < n_intervals:
        coarse = solve_min_time(problem, settings(coarse_intervals), guess)
        wall_time_s += coarse.wall_time_s
        record["coarse_solve"] = {
            "n_intervals": coarse_intervals,
            "final_time_s": coarse.final_time_s,
            "solver_status": coarse.solver_status,
            "iterations": coarse.iterations,
            "wall_time_s": coarse.wall_time_s,
        }
        guess = InitialGuess.from_result(coarse)
    result = solve_min_time(problem, settings(n_intervals, "coarse_solve" in record), guess, record)
    record["final_solve_wall_time_s"] = result.wall_time_s
    record["total_wall_time_s"] = wall_time_s + result.wall_time_s
    return replace(result, wall_time_s=record["total_wall_time_s"], problem_settings=record)
