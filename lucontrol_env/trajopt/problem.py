"""The minimum-time problem, its initial guess, the collocation settings and the result.

The data types of ``lucontrol_env.trajopt.collocation.solve_min_time`` (see that module for the
transcription): a problem names its dynamics, bounds, boundary conditions and path constraints;
the result holds the optimum on the mesh with the solver's record.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

Method = Literal["hermite-simpson", "radau"]
SymbolicDynamics = Callable[[Any, Any], Any]
SymbolicEvent = Callable[[Any], Any]

_EMPTY = np.zeros(0)


def _as_vector(value: Any, size: int, name: str) -> np.ndarray:
    array = np.broadcast_to(np.asarray(value, dtype=float), (size,)).copy()
    if array.shape != (size,):
        raise ValueError(f"{name} must have {size} entries, got shape {array.shape}")
    return array


@dataclass(frozen=True, eq=False)
class MinTimeProblem:
    """A free-final-time, minimum-time optimal-control problem in physical units.

    Attributes:
        dynamics: ``f(x, u) -> x_dot`` on CasADi ``SX`` column vectors (physical units).
        state_names: Names (with units) of the ``n_x`` states.
        control_names: Names (with units) of the ``n_u`` controls.
        state_lower: Lower bound on every state along the path (``-inf`` for none).
        state_upper: Upper bound on every state along the path (``+inf`` for none).
        control_lower: Lower control bound.
        control_upper: Upper control bound.
        initial_state_lower: Lower bound on ``x(0)`` (equal to the upper bound to fix it).
        initial_state_upper: Upper bound on ``x(0)``.
        final_state_lower: Lower bound on ``x(t_f)``.
        final_state_upper: Upper bound on ``x(t_f)``.
        final_time_bounds_s: ``(t_lo, t_hi)`` in seconds.
        state_scale: Positive typical magnitude of each state (same units as the state).
        control_scale: Positive typical magnitude of each control.
        path_constraints: Optional ``c(x, u)`` on ``SX`` column vectors.
        path_lower: Lower bounds of ``c`` (physical units).
        path_upper: Upper bounds of ``c``.
        path_scale: Positive typical magnitude of each entry of ``c``.
        final_constraints: Optional ``e(x(t_f))`` on an ``SX`` column vector.
        final_lower: Lower bounds of ``e``.
        final_upper: Upper bounds of ``e``.
        final_scale: Positive typical magnitude of each entry of ``e``.
    """

    dynamics: SymbolicDynamics
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    state_lower: np.ndarray
    state_upper: np.ndarray
    control_lower: np.ndarray
    control_upper: np.ndarray
    initial_state_lower: np.ndarray
    initial_state_upper: np.ndarray
    final_state_lower: np.ndarray
    final_state_upper: np.ndarray
    final_time_bounds_s: tuple[float, float]
    state_scale: np.ndarray
    control_scale: np.ndarray
    path_constraints: SymbolicDynamics | None = None
    path_lower: np.ndarray = field(default_factory=lambda: _EMPTY)
    path_upper: np.ndarray = field(default_factory=lambda: _EMPTY)
    path_scale: np.ndarray | None = None
    final_constraints: SymbolicEvent | None = None
    final_lower: np.ndarray = field(default_factory=lambda: _EMPTY)
    final_upper: np.ndarray = field(default_factory=lambda: _EMPTY)
    final_scale: np.ndarray | None = None

    def __post_init__(self) -> None:
        nx, nu = len(self.state_names), len(self.control_names)
        for name in (
            "state_lower",
            "state_upper",
            "initial_state_lower",
            "initial_state_upper",
            "final_state_lower",
            "final_state_upper",
            "state_scale",
        ):
            object.__setattr__(self, name, _as_vector(getattr(self, name), nx, name))
        for name in ("control_lower", "control_upper", "control_scale"):
            object.__setattr__(self, name, _as_vector(getattr(self, name), nu, name))
        for prefix in ("path", "final"):
            lower = np.atleast_1d(np.asarray(getattr(self, f"{prefix}_lower"), dtype=float))
            upper = np.atleast_1d(np.asarray(getattr(self, f"{prefix}_upper"), dtype=float))
            if lower.shape != upper.shape:
                raise ValueError(f"{prefix}_lower and {prefix}_upper differ in shape")
            scale = getattr(self, f"{prefix}_scale")
            scale = np.ones_like(lower) if scale is None else _as_vector(scale, lower.size, "scale")
            object.__setattr__(self, f"{prefix}_lower", lower)
            object.__setattr__(self, f"{prefix}_upper", upper)
            object.__setattr__(self, f"{prefix}_scale", scale)
        if (self.path_constraints is None) != (self.path_lower.size == 0):
            raise ValueError("give path_constraints together with their bounds")
        if (self.final_constraints is None) != (self.final_lower.size == 0):
            raise ValueError("give final_constraints together with their bounds")
        scales = (self.state_scale, self.control_scale, self.path_scale, self.final_scale)
        if any(np.any(s <= 0.0) for s in scales):
            raise ValueError("all scales must be positive")
        t_lo, t_hi = self.final_time_bounds_s
        if not 0.0 < t_lo <= t_hi:
            raise ValueError(f"final_time_bounds_s must satisfy 0 < lo <= hi, got {t_lo, t_hi}")

    @property
    def n_states(self) -> int:
        """Number of states ``n_x``."""
        return len(self.state_names)

    @property
    def n_controls(self) -> int:
        """Number of controls ``n_u``."""
        return len(self.control_names)


@dataclass(frozen=True, eq=False)
class InitialGuess:
    """A guessed trajectory, linearly interpolated onto the mesh in normalised time.

    Attributes:
        time_s: Increasing sample times starting at 0, shape ``(n,)``; the last is the guessed
            final time.
        states: States at those times, shape ``(n, n_x)``, physical units.
        controls: Controls at those times, shape ``(n, n_u)``, physical units.
    """

    time_s: np.ndarray
    states: np.ndarray
    controls: np.ndarray

    def __post_init__(self) -> None:
        time_s = np.asarray(self.time_s, dtype=float)
        states = np.atleast_2d(np.asarray(self.states, dtype=float))
        controls = np.asarray(self.controls, dtype=float).reshape(time_s.size, -1)
        if states.shape[0] != time_s.size:
            raise ValueError("states must have one row per time sample")
        if time_s.size < 2 or time_s[0] != 0.0 or np.any(np.diff(time_s) <= 0.0):
            raise ValueError("time_s must start at 0 and increase strictly")
        object.__setattr__(self, "time_s", time_s)
        object.__setattr__(self, "states", states)
        object.__setattr__(self, "controls", controls)

    @property
    def final_time_s(self) -> float:
        """Guessed final time in seconds."""
        return float(self.time_s[-1])

    @classmethod
    def from_result(cls, result: TrajoptResult) -> InitialGuess:
        """Use a previous solution (e.g. on a coarser mesh) as the guess."""
        return cls(result.time_s, result.states, result.controls)


@dataclass(frozen=True)
class CollocationSettings:
    """Transcription and IPOPT settings.

    Attributes:
        method: ``"hermite-simpson"`` or ``"radau"``.
        n_intervals: Number of mesh intervals ``N``.
        degree: Radau points per interval ``p`` (``"radau"`` only).
        midpoint_controls: ``"free"`` or ``"linear"`` (``"hermite-simpson"`` only).
        interval_fractions: Optional relative interval lengths (``N`` positive numbers,
            normalised to sum to one); uniform when ``None``.
        control_smoothing_weight: ``w`` in the objective (dimensionless), on the scaled controls'
            rates of change in normalised time.
        max_iterations: IPOPT iteration limit.
        tolerance: IPOPT convergence tolerance (scaled NLP).
        acceptable_tolerance: IPOPT "acceptable" tolerance.
        linear_solver: IPOPT linear solver (``"mumps"`` ships with CasADi).
        warm_start: The guess is already close to an optimum (e.g. a coarse-mesh solution):
            start IPOPT with a small barrier parameter (``mu_init = 1e-4``) and push the
            guess only ``1e-6`` off its bounds (``bound_push``, ``bound_frac``, and the same for
            slacks) instead of IPOPT's ``1e-2``, which would lift a path riding a bound (e.g. the
            ground) well clear of it and lose the guess.
        expand: Expand the CasADi graph to scalar form (faster evaluation).
        progress: Print IPOPT's iteration log.
    """

    method: Method = "hermite-simpson"
    n_intervals: int = 50
    degree: int = 3
    midpoint_controls: Literal["free", "linear"] = "free"
    interval_fractions: tuple[float, ...] | None = None
    control_smoothing_weight: float = 0.0
    max_iterations: int = 3000
    tolerance: float = 1e-8
    acceptable_tolerance: float = 1e-6
    linear_solver: str = "mumps"
    warm_start: bool = False
    expand: bool = True
    progress: bool = False

    def __post_init__(self) -> None:
        if self.method not in ("hermite-simpson", "radau"):
            raise ValueError(f"method must be 'hermite-simpson' or 'radau', got {self.method!r}")
        if self.midpoint_controls not in ("free", "linear"):
            raise ValueError("midpoint_controls must be 'free' or 'linear'")
        if self.n_intervals < 1 or self.degree < 1:
            raise ValueError("n_intervals and degree must be at least 1")
        if self.interval_fractions is not None and (
            len(self.interval_fractions) != self.n_intervals or min(self.interval_fractions) <= 0.0
        ):
            raise ValueError("interval_fractions needs n_intervals positive entries")

    def fractions(self) -> np.ndarray:
        """Normalised interval lengths, shape ``(N,)``, summing to one."""
        if self.interval_fractions is None:
            return np.full(self.n_intervals, 1.0 / self.n_intervals)
        raw = np.asarray(self.interval_fractions, dtype=float)
        return raw / raw.sum()


@dataclass(frozen=True, eq=False)
class TrajoptResult:
    """Solution of a minimum-time problem.

    Attributes:
        time_s: Sample times, shape ``(n,)``, from 0 to ``final_time_s`` (mesh nodes and
            midpoints for Hermite-Simpson; interval starts and Radau points for Radau).
        states: States at ``time_s``, shape ``(n, n_x)``, physical units.
        controls: Controls at ``time_s``, shape ``(n, n_u)``, physical units.
        final_time_s: Optimal final time in seconds.
        state_names: Names of the state columns.
        control_names: Names of the control columns.
        success: Whether IPOPT reported success.
        solver_status: IPOPT's return status, e.g. ``"Solve_Succeeded"``.
        iterations: IPOPT iterations.
        wall_time_s: Wall-clock time of building and solving the NLP, seconds.
        objective: NLP objective at the solution, ``t_f / t_ref`` plus the smoothing term
            (dimensionless; ``t_ref`` is the guessed final time).
        max_constraint_violation: Largest violation of the NLP constraints (scaled units).
        constraint_violations: The same, by group (``"defects"``, ``"path"``, ``"final"``).
        settings: The transcription and solver settings used.
        problem_settings: Problem-specific options (e.g. surrogate choices), for the record.
    """

    time_s: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    final_time_s: float
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    success: bool
    solver_status: str
    iterations: int
    wall_time_s: float
    objective: float
    max_constraint_violation: float
    constraint_violations: dict[str, float]
    settings: CollocationSettings
    problem_settings: dict[str, Any] = field(default_factory=dict)

    def state(self, name: str) -> np.ndarray:
        """Column of the state called ``name``, shape ``(n,)``."""
        return self.states[:, self.state_names.index(name)]

    def control(self, name: str) -> np.ndarray:
        """Column of the control called ``name``, shape ``(n,)``."""
        return self.controls[:, self.control_names.index(name)]

    def sample(self, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States and controls linearly interpolated at ``time_s`` (seconds).

        Returns:
            ``(states, controls)`` with shapes ``(m, n_x)`` and ``(m, n_u)``.
        """
        t = np.atleast_1d(np.asarray(time_s, dtype=float))
        states = np.column_stack([np.interp(t, self.time_s, c) for c in self.states.T])
        controls = np.column_stack([np.interp(t, self.time_s, c) for c in self.controls.T])
        return states, controls
