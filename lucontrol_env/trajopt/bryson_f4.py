"""Bryson's F-4 supersonic minimum time to climb: the standard check of the optimiser.

Point mass over a spherical, non-rotating earth (inverse-square gravity, as in the usual
example suites), states ``x = (h_ft, V_fps, gamma_rad, m_slug)``, control ``u = (alpha_rad,)``:

    h'     = V sin(gamma)
    V'     = (T cos(alpha) - D) / m - mu sin(gamma) / r^2
    gamma' = (T sin(alpha) + L) / (m V) + cos(gamma) (V / r - mu / (V r^2))
    m'     = -T / (g0 Isp)

with ``r = Re + h``, ``L = qbar S CLa(M) alpha``, ``D = qbar S (CD0(M) + eta(M) CLa(M) alpha^2)``,
``qbar = rho(h) V^2 / 2``, ``M = V / a(h)`` and ``T = T(M, h)``. With ``round_earth=False`` the
flat-earth form (``g = g0``, no ``V / r`` term) is used instead.

The problem data (wing area, weight, Isp, boundary conditions, bounds, the aerodynamic and thrust
tables) are read from ``data/bryson_f4.json``. The tables are replaced by smooth surrogates for
the optimiser: CasADi ``bspline`` interpolants (cubic, not-a-knot, through every table point)
over the tables' own grids, each axis padded by one linearly extrapolated line (see
``lucontrol_env.trajopt.surrogates``); a path constraint keeps the Mach number inside the
tables' 0-1.8 range. The atmosphere is the smooth 1976 standard of
``lucontrol_env.trajopt.smooth_atmosphere``. Published optimum: 320.25 s.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from lucontrol_env.trajopt._casadi import require_casadi
from lucontrol_env.trajopt.collocation import (
    CollocationSettings,
    InitialGuess,
    Method,
    MinTimeProblem,
    TrajoptResult,
    solve_min_time,
)
from lucontrol_env.trajopt.smooth_atmosphere import evaluate_smooth_atmosphere, smooth_atmosphere
from lucontrol_env.trajopt.surrogates import smooth_table

STATE_NAMES = ("altitude_ft", "velocity_fps", "flight_path_angle_rad", "mass_slug")
CONTROL_NAMES = ("alpha_rad",)
_DEG = np.pi / 180.0


@dataclass(frozen=True, eq=False)
class BrysonF4Data:
    """Data of Bryson's F-4 problem (see ``data/bryson_f4.json`` for provenance).

    Attributes:
        wing_area_ft2: Reference wing area S, ft^2.
        initial_weight_lbf: Initial weight, lbf.
        specific_impulse_s: Isp, s.
        standard_gravity_fps2: g0, ft/s^2.
        earth_gravitational_parameter_ft3_s2: mu, ft^3/s^2.
        earth_radius_ft: Re, ft.
        initial_state: ``(h_ft, V_fps, gamma_rad)`` at t = 0.
        final_state: ``(h_ft, V_fps, gamma_rad)`` at t = t_f.
        alpha_bounds_rad: Angle-of-attack bounds, rad.
        gamma_bounds_rad: Flight-path-angle bounds, rad.
        altitude_bounds_ft: Altitude bounds, ft.
        velocity_bounds_fps: Speed bounds, ft/s.
        final_time_bounds_s: Final-time bounds, s.
        aero_mach: Mach grid of the aerodynamic tables.
        lift_curve_slope_per_rad: CLa on ``aero_mach``, 1/rad.
        zero_lift_drag: CD0 on ``aero_mach``.
        induced_drag_factor: eta on ``aero_mach``.
        thrust_mach: Mach grid of the thrust table.
        thrust_altitude_ft: Altitude grid of the thrust table, ft.
        thrust_lbf: Thrust, shape ``(len(thrust_mach), len(thrust_altitude_ft))``, lbf.
        published_optimal_time_s: The published optimum, s.
    """

    wing_area_ft2: float
    initial_weight_lbf: float
    specific_impulse_s: float
    standard_gravity_fps2: float
    earth_gravitational_parameter_ft3_s2: float
    earth_radius_ft: float
    initial_state: tuple[float, float, float]
    final_state: tuple[float, float, float]
    alpha_bounds_rad: tuple[float, float]
    gamma_bounds_rad: tuple[float, float]
    altitude_bounds_ft: tuple[float, float]
    velocity_bounds_fps: tuple[float, float]
    final_time_bounds_s: tuple[float, float]
    aero_mach: np.ndarray
    lift_curve_slope_per_rad: np.ndarray
    zero_lift_drag: np.ndarray
    induced_drag_factor: np.ndarray
    thrust_mach: np.ndarray
    thrust_altitude_ft: np.ndarray
    thrust_lbf: np.ndarray
    published_optimal_time_s: float

    @property
    def initial_mass_slug(self) -> float:
        """Initial mass m0 = W0 / g0, slug."""
        return self.initial_weight_lbf / self.standard_gravity_fps2


def load_bryson_f4_data(path: str | Path | None = None) -> BrysonF4Data:
    """Read the problem data from JSON.

    Args:
        path: JSON file; the packaged ``data/bryson_f4.json`` when ``None``.

    Returns:
        The problem data in the units named by its fields.
    """
    if path is None:
        text = resources.files("lucontrol_env.trajopt").joinpath("data/bryson_f4.json").read_text()
    else:
        text = Path(path).read_text()
    raw = json.loads(text)

    def state(entry: dict[str, float]) -> tuple[float, float, float]:
        return (
            entry["altitude_ft"],
            entry["velocity_fps"],
            entry["flight_path_angle_deg"] * _DEG,
        )

    bounds = raw["path_bounds"]
    aero, thrust = raw["aerodynamics"], raw["thrust"]
    return BrysonF4Data(
        wing_area_ft2=raw["wing_area_ft2"],
        initial_weight_lbf=raw["initial_weight_lbf"],
        specific_impulse_s=raw["specific_impulse_s"],
        standard_gravity_fps2=raw["standard_gravity_fps2"],
        earth_gravitational_parameter_ft3_s2=raw["earth_gravitational_parameter_ft3_s2"],
        earth_radius_ft=raw["earth_radius_ft"],
        initial_state=state(raw["initial_state"]),
        final_state=state(raw["final_state"]),
        alpha_bounds_rad=tuple(b * _DEG for b in bounds["alpha_deg"]),
        gamma_bounds_rad=tuple(b * _DEG for b in bounds["flight_path_angle_deg"]),
        altitude_bounds_ft=tuple(bounds["altitude_ft"]),
        velocity_bounds_fps=tuple(bounds["velocity_fps"]),
        final_time_bounds_s=tuple(bounds["final_time_s"]),
        aero_mach=np.asarray(aero["mach"], dtype=float),
        lift_curve_slope_per_rad=np.asarray(aero["lift_curve_slope_per_rad"], dtype=float),
        zero_lift_drag=np.asarray(aero["zero_lift_drag_coefficient"], dtype=float),
        induced_drag_factor=np.asarray(aero["induced_drag_factor"], dtype=float),
        thrust_mach=np.asarray(thrust["mach"], dtype=float),
        thrust_altitude_ft=np.asarray(thrust["altitude_ft"], dtype=float),
        thrust_lbf=1000.0 * np.asarray(thrust["thrust_klbf"], dtype=float),
        published_optimal_time_s=raw["published_optimal_time_s"],
    )


@dataclass(frozen=True)
class BrysonF4Surrogates:
    """Smooth CasADi interpolants of the F-4 tables (callables on SX/MX/DM).

    Attributes:
        lift_curve_slope: ``M -> CLa``, 1/rad.
        zero_lift_drag: ``M -> CD0``.
        induced_drag_factor: ``M -> eta``.
        thrust_lbf: ``(M, h_ft) -> T``, lbf.
        mach_range: Mach range of the aero grid (the path constraint keeps M inside it).
    """

    lift_curve_slope: Any
    zero_lift_drag: Any
    induced_drag_factor: Any
    thrust_lbf: Any
    mach_range: tuple[float, float]


def build_surrogates(data: BrysonF4Data) -> BrysonF4Surrogates:
    """Padded cubic B-spline interpolants through the tables (see ``.surrogates``)."""
    mach_grid = [data.aero_mach]
    return BrysonF4Surrogates(
        lift_curve_slope=smooth_table("cla", mach_grid, data.lift_curve_slope_per_rad),
        zero_lift_drag=smooth_table("cd0", mach_grid, data.zero_lift_drag),
        induced_drag_factor=smooth_table("eta", mach_grid, data.induced_drag_factor),
        thrust_lbf=smooth_table(
            "thrust_lbf", [data.thrust_mach, data.thrust_altitude_ft], data.thrust_lbf
        ),
        mach_range=(float(data.aero_mach[0]), float(data.aero_mach[-1])),
    )


def bryson_f4_problem(data: BrysonF4Data, round_earth: bool = True) -> MinTimeProblem:
    """The F-4 minimum-time-to-climb problem for ``solve_min_time``.

    Args:
        data: Problem data.
        round_earth: Inverse-square gravity and the ``V / r`` term when True; flat earth else.

    Returns:
        The problem; a path constraint keeps the Mach number inside the tables' range.
    """
    ca = require_casadi()
    tables = build_surrogates(data)
    s, g0, isp = data.wing_area_ft2, data.standard_gravity_fps2, data.specific_impulse_s
    mu, r_e = data.earth_gravitational_parameter_ft3_s2, data.earth_radius_ft

    def aero_and_thrust(x: Any, u: Any) -> tuple[Any, Any, Any, Any]:
        h, v, _, _ = ca.vertsplit(x)
        alpha = u[0]
        _, _, rho, a = smooth_atmosphere(h)
        mach = v / a
        qbar_s = 0.5 * rho * v**2 * s
        cla = tables.lift_curve_slope(mach)
        lift = qbar_s * cla * alpha
        drag = qbar_s * (
            tables.zero_lift_drag(mach) + tables.induced_drag_factor(mach) * cla * alpha**2
        )
        return lift, drag, tables.thrust_lbf(mach, h), mach

    def dynamics(x: Any, u: Any) -> Any:
        h, v, gamma, m = ca.vertsplit(x)
        alpha = u[0]
        lift, drag, thrust, _ = aero_and_thrust(x, u)
        if round_earth:
            r = r_e + h
            gravity, centripetal = mu / r**2, v / r
        else:
            gravity, centripetal = g0, 0.0
        return ca.vertcat(
            v * ca.sin(gamma),
            (thrust * ca.cos(alpha) - drag) / m - gravity * ca.sin(gamma),
            (thrust * ca.sin(alpha) + lift) / (m * v) + ca.cos(gamma) * (centripetal - gravity / v),
            -thrust / (g0 * isp),
        )

    def mach_constraint(x: Any, u: Any) -> Any:
        return aero_and_thrust(x, u)[3]

    m0 = data.initial_mass_slug
    h0, v0, gamma0 = data.initial_state
    hf, vf, gammaf = data.final_state
    inf = np.inf
    return MinTimeProblem(
        dynamics=dynamics,
        state_names=STATE_NAMES,
        control_names=CONTROL_NAMES,
        state_lower=[
            data.altitude_bounds_ft[0],
            data.velocity_bounds_fps[0],
            data.gamma_bounds_rad[0],
            0.01 * m0,
        ],
        state_upper=[
            data.altitude_bounds_ft[1],
            data.velocity_bounds_fps[1],
            data.gamma_bounds_rad[1],
            m0,
        ],
        control_lower=[data.alpha_bounds_rad[0]],
        control_upper=[data.alpha_bounds_rad[1]],
        initial_state_lower=[h0, v0, gamma0, m0],
        initial_state_upper=[h0, v0, gamma0, m0],
        final_state_lower=[hf, vf, gammaf, -inf],
        final_state_upper=[hf, vf, gammaf, inf],
        final_time_bounds_s=data.final_time_bounds_s,
        state_scale=[hf, vf, 1.0, m0],
        control_scale=[1.0],
        path_constraints=mach_constraint,
        path_lower=[tables.mach_range[0]],
        path_upper=[tables.mach_range[1]],
    )


def bryson_f4_guess(data: BrysonF4Data, final_time_s: float = 350.0) -> InitialGuess:
    """Straight-line guess: h and V linear between the boundary values, gamma = alpha = 0."""
    h0, v0, _ = data.initial_state
    hf, vf, _ = data.final_state
    m0 = data.initial_mass_slug
    states = np.array([[h0, v0, 0.0, m0], [hf, vf, 0.0, 0.9 * m0]])
    return InitialGuess(np.array([0.0, final_time_s]), states, np.zeros((2, 1)))


def solve_bryson_f4(
    n_intervals: int = 60,
    method: Method = "hermite-simpson",
    degree: int = 3,
    round_earth: bool = True,
    progress: bool = False,
    data: BrysonF4Data | None = None,
) -> TrajoptResult:
    """Solve Bryson's F-4 minimum time to climb (published optimum 320.25 s).

    Args:
        n_intervals: Mesh intervals.
        method: ``"hermite-simpson"`` or ``"radau"``.
        degree: Radau points per interval (``"radau"`` only).
        round_earth: Spherical earth with inverse-square gravity (the suites' form).
        progress: Print IPOPT's iteration log.
        data: Problem data; the packaged JSON when ``None``.

    Returns:
        The optimum; states ``(altitude_ft, velocity_fps, flight_path_angle_rad, mass_slug)``,
        control ``alpha_rad``.
    """
    data = data or load_bryson_f4_data()
    settings = CollocationSettings(
        method=method, n_intervals=n_intervals, degree=degree, progress=progress
    )
    return solve_min_time(
        bryson_f4_problem(data, round_earth=round_earth),
        settings,
        bryson_f4_guess(data),
        problem_settings={
            "problem": "bryson_f4",
            "round_earth": round_earth,
            "tables": "casadi bspline (cubic, not-a-knot) through the JSON tables, padded",
            "atmosphere": "smooth US1976 (tanh-blended layers, 250 ft)",
        },
    )


def mach_history(result: TrajoptResult) -> np.ndarray:
    """Mach number ``V / a(h)`` along an F-4 solution (smooth atmosphere)."""
    atmosphere = evaluate_smooth_atmosphere(result.state("altitude_ft"))
    return result.state("velocity_fps") / atmosphere["speed_of_sound_fps"]
