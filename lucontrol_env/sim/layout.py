"""The named layouts of the flight core's float64 records.

Compiled code reads records by offset; the offsets are derived here, once, from the field lists,
and every reader uses the names. A ``Layout`` gives each field its slice
(``FLIGHT.x`` is ``slice(0, 6)``); the module constants (``FLIGHT_X`` ...) are the same offsets as
plain integers, which Numba freezes into the compiled step.

* ``FLIGHT``: one aircraft's row of ``flights``: its
  state, actuator positions, previous (clipped) action, episode metrics (``METRICS``), aero
  scale, step count, wind-profile row, termination status, the step's outputs
  (``STEP_OUT``: reward terms, running metrics, end flags) and the ended flag.
* ``STEP_OUT``: what one step reports, inside a flight row.
* ``METRICS``: the episode metrics inside a flight row.
* ``PARAMS``: the parameters every aircraft of one core shares.
"""

from __future__ import annotations

from collections.abc import Sequence


class Layout:
    """Consecutive named fields of a float64 record.

    Args:
        fields: ``(name, length)`` pairs, in record order.
    """

    def __init__(self, fields: Sequence[tuple[str, int]]) -> None:
        self._slices: dict[str, slice] = {}
        start = 0
        for name, length in fields:
            self._slices[name] = slice(start, start + length)
            start += length
        self.size = start

    def __getattr__(self, name: str) -> slice:
        try:
            return self.__dict__["_slices"][name]
        except KeyError:
            raise AttributeError(f"no field {name!r}; fields: {list(self._slices)}") from None

    def offset(self, name: str) -> int:
        """The first offset of field ``name``."""
        return int(self._slices[name].start)

    @property
    def names(self) -> tuple[str, ...]:
        """The field names, in record order."""
        return tuple(self._slices)


#: Episode metrics: E_max (ft), integral of |e_h| dt (ft s), the largest Mach error, time flown
#: (s), previous |e_h| (ft, for the trapezoid rule), clipped-action count.
METRICS = Layout(
    [("e_max_ft", 1), ("e_integral_ft_s", 1), ("mach_error", 1), ("time_s", 1),
     ("previous_error_ft", 1), ("clipped", 1)]
)  # fmt: skip
METRIC_EMAX = METRICS.offset("e_max_ft")
METRIC_EINT = METRICS.offset("e_integral_ft_s")
METRIC_MACH = METRICS.offset("mach_error")
METRIC_TIME = METRICS.offset("time_s")
METRIC_PREV = METRICS.offset("previous_error_ft")
METRIC_CLIPPED = METRICS.offset("clipped")
N_METRICS = METRICS.size

#: Reward terms: reward, r_h, r_theta, r_V, r_smooth, r_terminal.
N_TERMS = 6

#: What one step reports, written by the compiled step at its end, one field per info value: the
#: reward and its terms, the episode time (s), E_max and E_bar of the flight so far (ft), the
#: clipped-action count, then the flags (1.0 or 0.0) terminated, truncated, stepped (0: reset
#: instead, by a next-step autoreset), crashed and departed. The vector env turns the N records'
#: block into its step's arrays with one transposed copy.
STEP_OUT = Layout(
    [("reward", 1), ("reward_terms", N_TERMS - 1), ("time_s", 1), ("e_max_ft", 1),
     ("e_bar_ft", 1), ("clipped", 1), ("terminated", 1), ("truncated", 1), ("stepped", 1),
     ("crashed", 1), ("departed", 1)]
)  # fmt: skip
#: The leading fields of ``STEP_OUT`` that are numbers; the rest are flags.
N_STEP_VALUES = STEP_OUT.offset("terminated")
N_STEP_FLAGS = STEP_OUT.size - N_STEP_VALUES

#: One aircraft's flight record.
FLIGHT = Layout(
    [("x", 6), ("actuator", 2), ("previous_action", 2), ("metrics", N_METRICS), ("aero_scale", 3),
     ("steps", 1), ("wind", 1), ("status", 1), ("out", STEP_OUT.size), ("ended", 1)]
)  # fmt: skip
FLIGHT_X = FLIGHT.offset("x")
FLIGHT_ACTUATOR = FLIGHT.offset("actuator")
FLIGHT_PREVIOUS = FLIGHT.offset("previous_action")
FLIGHT_METRICS = FLIGHT.offset("metrics")
FLIGHT_SCALE = FLIGHT.offset("aero_scale")
FLIGHT_STEPS = FLIGHT.offset("steps")
FLIGHT_WIND = FLIGHT.offset("wind")
FLIGHT_STATUS = FLIGHT.offset("status")
FLIGHT_OUT = FLIGHT.offset("out")
#: The reward terms (reward first): the head of the step's outputs.
FLIGHT_TERMS = FLIGHT_OUT + STEP_OUT.offset("reward")
FLIGHT_REWARD = FLIGHT_TERMS
FLIGHT_OUT_TIME = FLIGHT_OUT + STEP_OUT.offset("time_s")
FLIGHT_OUT_EMAX = FLIGHT_OUT + STEP_OUT.offset("e_max_ft")
FLIGHT_OUT_EBAR = FLIGHT_OUT + STEP_OUT.offset("e_bar_ft")
FLIGHT_OUT_CLIPPED = FLIGHT_OUT + STEP_OUT.offset("clipped")
FLIGHT_TERMINATED = FLIGHT_OUT + STEP_OUT.offset("terminated")
FLIGHT_TRUNCATED = FLIGHT_OUT + STEP_OUT.offset("truncated")
FLIGHT_STEPPED = FLIGHT_OUT + STEP_OUT.offset("stepped")
FLIGHT_CRASHED = FLIGHT_OUT + STEP_OUT.offset("crashed")
FLIGHT_DEPARTED = FLIGHT_OUT + STEP_OUT.offset("departed")
FLIGHT_ENDED = FLIGHT.offset("ended")
FLIGHT_LEN = FLIGHT.size

#: Parameters shared by every aircraft of a core: control interval (s), integration sub-steps,
#: stabilator rate limit (rad/s, 0: none), engine lag (s, 0: none), reference sample interval (s),
#: reference duration (s), truncation step count, ground (ft, -inf: none).
PARAMS = Layout(
    [("dt_s", 1), ("substeps", 1), ("rate_limit_rad_s", 1), ("engine_lag_s", 1), ("ref_dt_s", 1),
     ("duration_s", 1), ("max_steps", 1), ("ground_ft", 1)]
)  # fmt: skip
PARAM_DT = PARAMS.offset("dt_s")
PARAM_SUBSTEPS = PARAMS.offset("substeps")
PARAM_RATE = PARAMS.offset("rate_limit_rad_s")
PARAM_LAG = PARAMS.offset("engine_lag_s")
PARAM_REF_DT = PARAMS.offset("ref_dt_s")
PARAM_DURATION = PARAMS.offset("duration_s")
PARAM_MAX_STEPS = PARAMS.offset("max_steps")
PARAM_GROUND = PARAMS.offset("ground_ft")
PARAM_LEN = PARAMS.size
