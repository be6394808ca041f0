"""The flight core: N >= 1 aircraft flying one configuration, started and stepped in compiled code.

``FlightCore`` owns everything the compiled step reads: the airframe's tables, the reference,
the actuator limits (``ActionMap``), the shared parameters
(``FlightSetup``), the wind profiles in use (``WindTable``), and one flight record per
aircraft (layout ``FLIGHT``) with its observation. The single
environment is a core with one aircraft (stepped by the compiled
``step_one`` on the core's arrays: one small call), the vector
environment the same core with N (``FlightCore.step``); neither reads the other.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Protocol

import numba
import numpy as np

from lucontrol_env.model.airframe import Airframe
from lucontrol_env.model.array_table import ArrayTable
from lucontrol_env.model.integrate import substeps_for
from lucontrol_env.model.wind import WIND_NONE, WIND_PAPER, WIND_TABLE, WindProfile, make_wind
from lucontrol_env.sim.action import ActionMap
from lucontrol_env.sim.batch_kernel import (
    start_flights,
    step_flights,
    step_flights_parallel,
)
from lucontrol_env.sim.kernel import (
    INITIAL_ACTUATOR,
    INITIAL_LEN,
    INITIAL_PREVIOUS,
    INITIAL_X,
    N_MODEL_SLOTS,
    N_SLOTS,
    SLOT,
    SLOT_ACTION,
    SLOT_INITIAL,
    SLOT_LOWER,
    SLOT_MASK,
    SLOT_MODEL_SCALARS,
    SLOT_PARAMS,
    SLOT_REF_DDOT,
    SLOT_REF_DOT,
    SLOT_REF_STATE,
    SLOT_UPPER,
    SLOT_WIND_ALTITUDE,
    SLOT_WIND_FPS,
    SLOT_WIND_KIND,
    SLOT_WIND_LENGTH,
    SLOT_WORK,
)
from lucontrol_env.sim.layout import (
    FLIGHT_LEN,
    N_STEP_FLAGS,
    N_STEP_VALUES,
    PARAM_DT,
    PARAM_DURATION,
    PARAM_GROUND,
    PARAM_LAG,
    PARAM_LEN,
    PARAM_MAX_STEPS,
    PARAM_RATE,
    PARAM_REF_DT,
    PARAM_SUBSTEPS,
)
from lucontrol_env.sim.observation import OBS_DIM

__all__ = ["SLOT", "FlightCore", "FlightSetup", "WindTable"]

#: Below this many aircraft a step runs on one thread (thread start-up costs more than it saves).
PARALLEL_MIN_FLIGHTS = 128
#: Chunks per thread of a parallel step (load balance: ended flights cost nothing).
CHUNKS_PER_THREAD = 4
#: Every this many steps the slower of serial and parallel stepping is timed again.
PROBE_EVERY = 100
MAX_THREADS: int = getattr(numba.config, "NUMBA_NUM_THREADS", 1)
WIND_NAMES = {WIND_NONE: "none", WIND_PAPER: "paper", WIND_TABLE: "profile"}


class Reference(Protocol):
    """What the core reads of a reference (``lucontrol_env.tasks.references.Reference``):
    ``s``, ``s_dot``, ``s_ddot`` (K, 6) sampled every ``dt_s``, the mask of defined entries, the
    duration, the nominal initial state and controls, and ``at(t) -> (s, s_dot, s_ddot)``."""

    @property
    def state(self) -> np.ndarray: ...

    @property
    def state_dot(self) -> np.ndarray: ...

    @property
    def state_ddot(self) -> np.ndarray: ...

    @property
    def mask(self) -> np.ndarray: ...

    @property
    def dt_s(self) -> float: ...

    @property
    def initial_state(self) -> np.ndarray: ...

    @property
    def initial_control(self) -> np.ndarray: ...

    @property
    def duration_s(self) -> float: ...

    def at(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...


@dataclass(frozen=True)
class FlightSetup:
    """The parameters every aircraft of a core shares (already checked by the env config).

    Attributes:
        control_dt_s: Control interval (s).
        max_steps: Steps after which a flight is truncated.
        rate_limit_rad_s: Stabilator rate limit (rad/s); 0 for none.
        engine_lag_s: First-order engine time constant (s); 0 for none.
        ground_ft: The ground (ft); ``-inf`` for none.
    """

    control_dt_s: float
    max_steps: int
    rate_limit_rad_s: float = 0.0
    engine_lag_s: float = 0.0
    ground_ft: float = -np.inf

    @property
    def n_substeps(self) -> int:
        """Integration sub-steps per control interval (``substeps_for``)."""
        return substeps_for(self.control_dt_s)


class WindTable:
    """The wind profiles in use, as padded float64 rows (kind, altitudes, winds, length).

    Row 0 is no wind, row 1 the paper's wind (Eq. 32); user profiles are added as they appear.
    """

    def __init__(self) -> None:
        self.profiles: list[WindProfile] = [make_wind(None), make_wind("paper")]
        self._build()

    def index(self, wind: WindProfile) -> int:
        """The row of ``wind`` (added if new)."""
        if wind.kind in (WIND_NONE, WIND_PAPER):
            return int(wind.kind)
        for k, known in enumerate(self.profiles):
            if known is wind or (
                known.kind == WIND_TABLE
                and np.array_equal(known.altitude_ft, wind.altitude_ft)
                and np.array_equal(known.wind_fps, wind.wind_fps)
            ):
                return k
        self.profiles.append(wind)
        self._build()
        return len(self.profiles) - 1

    def name(self, k: int) -> str:
        """``"none"``, ``"paper"`` or ``"profile"`` (as the envs' reset infos say)."""
        return WIND_NAMES[self.profiles[k].kind]

    def _build(self) -> None:
        width = max(w.altitude_ft.size for w in self.profiles)
        count = len(self.profiles)
        self.kind = np.array([float(w.kind) for w in self.profiles])
        self.length = np.array([float(w.altitude_ft.size) for w in self.profiles])
        self.altitude_ft = np.zeros((count, width))
        self.wind_fps = np.zeros((count, width))
        for k, w in enumerate(self.profiles):
            self.altitude_ft[k, : w.altitude_ft.size] = w.altitude_ft
            self.wind_fps[k, : w.wind_fps.size] = w.wind_fps


class FlightCore:
    """N aircraft flying one reference on one airframe with one ``FlightSetup``.

    Args:
        airframe: The model tables and actuator limits.
        reference: The reference trajectory (and nominal initial state and controls).
        setup: The shared parameters.
        num_flights: Number of aircraft N (>= 1).

    Attributes:
        flights: One flight record per aircraft, (N, ``FLIGHT_LEN``) float64, fields named by
            ``FLIGHT`` (``core.flights[:, FLIGHT.x]`` are the states).
        obs: The observations, (N, ``OBS_DIM``) float32.
        table: The ``ArrayTable`` the compiled calls read.
        action_map: The actuator limits and the action map.
    """

    def __init__(
        self, airframe: Airframe, reference: Reference, setup: FlightSetup, num_flights: int
    ) -> None:
        self.airframe = airframe
        self.reference = reference
        self.setup = setup
        self.num_flights = int(num_flights)
        self.action_map = ActionMap.of(airframe)
        self.params = np.zeros(PARAM_LEN)
        p = self.params
        p[PARAM_DT], p[PARAM_SUBSTEPS] = setup.control_dt_s, setup.n_substeps
        p[PARAM_RATE], p[PARAM_LAG] = setup.rate_limit_rad_s, setup.engine_lag_s
        p[PARAM_REF_DT], p[PARAM_DURATION] = reference.dt_s, reference.duration_s
        p[PARAM_MAX_STEPS] = setup.max_steps
        p[PARAM_GROUND] = setup.ground_ft
        self.initial = np.zeros(INITIAL_LEN)
        u0 = self.action_map.clip_control(reference.initial_control)
        self.initial[INITIAL_X : INITIAL_X + 6] = reference.initial_state
        self.initial[INITIAL_ACTUATOR : INITIAL_ACTUATOR + 2] = u0
        self.initial[INITIAL_PREVIOUS : INITIAL_PREVIOUS + 2] = self.action_map.to_action(u0)
        self.winds = WindTable()
        self.table = ArrayTable(N_SLOTS)
        m = airframe.arrays
        for slot, table in enumerate(m[:N_MODEL_SLOTS]):
            self.table.set(slot, np.asarray(table))
        scalars = np.array([m.mass_slug, m.wing_area_ft2, m.mac_ft, m.inertia_yy_slug_ft2])
        self.table.set(SLOT_MODEL_SCALARS, scalars)
        for slot, arr in (
            (SLOT_REF_STATE, reference.state),
            (SLOT_REF_DOT, reference.state_dot),
            (SLOT_REF_DDOT, reference.state_ddot),
            (SLOT_MASK, reference.mask),
            (SLOT_LOWER, self.action_map.lower),
            (SLOT_UPPER, self.action_map.upper),
            (SLOT_PARAMS, self.params),
            (SLOT_INITIAL, self.initial),
            (SLOT_WORK, np.zeros((5, 6))),
            (SLOT_ACTION, np.zeros(2)),
        ):
            self.table.set(slot, np.ascontiguousarray(arr, dtype=np.float64))
        self._bind_winds()
        self.flights = np.zeros((self.num_flights, FLIGHT_LEN))
        self.obs = np.zeros((self.num_flights, OBS_DIM), dtype=np.float32)
        #: Every aircraft's outputs of the last ``step``, one row per output (layout
        #: ``STEP_OUT``): the numbers (``N_STEP_VALUES``, N) and the flags (``N_STEP_FLAGS``, N).
        self.values = np.zeros((N_STEP_VALUES, self.num_flights))
        self.flags = np.zeros((N_STEP_FLAGS, self.num_flights), dtype=np.bool_)
        self._serial = self.num_flights < PARALLEL_MIN_FLIGHTS
        self._cost = np.zeros(2)  # moving average of a step's wall time: serial, parallel
        self._samples = np.zeros(2, dtype=np.int64)

    def _bind_winds(self) -> None:
        w = self.winds
        self.table.set(SLOT_WIND_KIND, w.kind)
        self.table.set(SLOT_WIND_LENGTH, w.length)
        self.table.set(SLOT_WIND_ALTITUDE, w.altitude_ft)
        self.table.set(SLOT_WIND_FPS, w.wind_fps)

    # ------------------------------------------------------------------ starting flights
    def wind_row(self, wind: WindProfile) -> int:
        """The wind-table row of ``wind`` (added if new)."""
        known = len(self.winds.profiles)
        k = self.winds.index(wind)
        if len(self.winds.profiles) != known:
            self._bind_winds()
        return k

    def start(
        self, index: Any, offsets: np.ndarray, wind_rows: Any, scales: np.ndarray
    ) -> np.ndarray:
        """Start new flights for the aircraft ``index``.

        Args:
            index: Aircraft indices (k,).
            offsets: Initial-state offsets (k, 6), internal units.
            wind_rows: Their wind-table rows (k,) (``wind_row``).
            scales: Their aero scales (k, 3).

        Returns:
            The ``flight_status`` of each initial state (k,); an
            aircraft whose status is not OK is left as it was.
        """
        status = np.zeros(len(index), dtype=np.int8)
        start_flights(
            self.table.table, self.flights, self.obs, np.asarray(index, dtype=np.int64),
            np.ascontiguousarray(offsets, dtype=np.float64),
            np.asarray(wind_rows, dtype=np.int64), np.ascontiguousarray(scales, dtype=np.float64),
            status,
        )  # fmt: skip
        return status

    def compile_start(self) -> None:
        """Compile ``start``'s kernel for this core's arrays now, without starting a flight
        (loaded from the compile cache when it is there)."""
        args = (
            self.table.table, self.flights, self.obs, np.zeros(1, dtype=np.int64),
            np.zeros((1, 6)), np.zeros(1, dtype=np.int64), np.ones((1, 3)),
            np.zeros(1, dtype=np.int8),
        )  # fmt: skip
        start_flights.compile(tuple(numba.typeof(a) for a in args))

    # ------------------------------------------------------------------ stepping
    def step(self, actions: np.ndarray, n_threads: int = 1) -> int:
        """Step every aircraft not flagged ``ended`` with its row of ``actions`` (float64 (N, 2));
        flagged ones get reward 0 and their flags cleared.

        Serial and ``n_threads``-parallel stepping give the same numbers (each aircraft runs the
        same code); which is faster depends on N and on how busy the machine is, so the cost of
        each is tracked (a moving average of the call's wall time) and the cheaper one used, the
        other tried again every ``PROBE_EVERY`` calls.

        Each aircraft's step outputs are in its column of ``values`` and ``flags``
        afterwards.

        Returns:
            The number of aircraft that ended, or ``STATUS_BAD_ACTION`` (nothing changed).
        """
        if self._serial or n_threads == 1:
            return int(
                step_flights(
                    self.table.table, self.flights, self.obs, actions, self.values, self.flags
                )
            )
        args = (self.table.table, self.flights, self.obs, actions, self.values, self.flags)
        cost, samples = self._cost, self._samples
        if samples.min() < 2:  # the first two calls of each are warm-up and first estimate
            parallel = bool(samples[1] <= samples[0])
        else:
            parallel = bool(cost[1] <= cost[0])
            if samples.sum() % PROBE_EVERY == 0:
                parallel = not parallel
        start = time.perf_counter()
        n_done = self._parallel_step(args, n_threads) if parallel else int(step_flights(*args))
        elapsed = time.perf_counter() - start
        k = int(parallel)
        cost[k] = elapsed if samples[k] < 2 else 0.8 * cost[k] + 0.2 * elapsed
        samples[k] += 1
        return n_done

    def _parallel_step(self, args: tuple[Any, ...], n_threads: int) -> int:
        previous = numba.get_num_threads()
        if previous != n_threads:
            numba.set_num_threads(n_threads)
        try:
            # chunks are handed out one at a time, so a thread slowed by other work takes fewer
            with numba.parallel_chunksize(1):
                kernel: Any = step_flights_parallel
                return int(kernel(*args, n_threads * CHUNKS_PER_THREAD))
        finally:
            if previous != n_threads:
                numba.set_num_threads(previous)

    @property
    def parallel_fraction(self) -> float:
        """Fraction of the steps so far that ran on several threads."""
        total = self._samples.sum()
        return float(self._samples[1] / total) if total else 0.0
