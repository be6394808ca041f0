"""The benchmark metrics of a flight, from its record: E_max, E_bar (Eq. 23), Mach error, ending.

``E_max`` is the largest ``|h - h_ref|`` over the flight, ``E_bar = (1 / t_f) integral |h - h_ref| dt``
over the time flown (trapezoid rule in the compiled step), the Mach error the largest
``|M - M_ref|`` where the reference defines a velocity. A crash or departure is reported as such.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lucontrol_env.sim.kernel import STATUS_CRASH, STATUS_OK, STATUS_REASONS
from lucontrol_env.sim.layout import (
    METRIC_CLIPPED,
    METRIC_EINT,
    METRIC_EMAX,
    METRIC_MACH,
    METRIC_TIME,
)

#: The Challenge's limits (Sec. VI): altitude error (ft) and Mach error.
CHALLENGE_ALTITUDE_LIMIT_FT = 50.0
CHALLENGE_MACH_LIMIT = 0.01
#: ``reason`` of a flight truncated by ``max_episode_steps`` before the end of its reference.
TIME_LIMIT_REASON = "max_episode_steps reached"


def episode_summary_arrays(
    metrics: np.ndarray,
    status: np.ndarray,
    duration_s: float,
    has_mach_reference: bool,
    cut_short: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """The metrics reported at episode end of k flights, one array of k per key (Eq. 23 for
    E_bar, over the time flown).

    Args:
        metrics: The flights' metrics (k, ``N_METRICS``) (layout
            :data:`~lucontrol_env.sim.layout.METRICS`).
        status: Their termination statuses (k,) (``STATUS_*``).
        duration_s: The reference's duration (s).
        has_mach_reference: Whether the reference defines a velocity (the Mach error counts).
        cut_short: Flights truncated by ``max_episode_steps`` before the end of their reference
            (bool (k,)): their ``reason`` is :data:`TIME_LIMIT_REASON`, not finished, not within
            the limits.

    Returns:
        ``E_max_ft``, ``E_bar_ft``, ``max_mach_error``, ``within_challenge_limits``, ``crashed``,
        ``departed``, ``finished``, ``reason`` (str objects), ``time_flown_s``, ``duration_s``,
        ``clipped_actions`` (int64), in that order.
    """
    k = status.shape[0]
    flown = metrics[:, METRIC_TIME].copy()
    e_max = metrics[:, METRIC_EMAX].copy()
    mach_err = metrics[:, METRIC_MACH].copy() if has_mach_reference else np.zeros(k)
    finished = status == STATUS_OK
    crashed = status == STATUS_CRASH
    within = finished & (e_max <= CHALLENGE_ALTITUDE_LIMIT_FT) & (mach_err <= CHALLENGE_MACH_LIMIT)
    reason = np.array([_REASONS[int(st)] for st in status], dtype=object)
    if cut_short is not None and cut_short.any():
        reason[cut_short] = TIME_LIMIT_REASON
        finished = finished & ~cut_short
        within = within & ~cut_short
    return {
        "E_max_ft": e_max,
        "E_bar_ft": np.divide(metrics[:, METRIC_EINT], flown, out=np.zeros(k), where=flown > 0),
        "max_mach_error": mach_err,
        "within_challenge_limits": within,
        "crashed": crashed,
        "departed": ~(status == STATUS_OK) & ~crashed,
        "finished": finished,
        "reason": reason,
        "time_flown_s": flown,
        "duration_s": np.full(k, float(duration_s)),
        "clipped_actions": metrics[:, METRIC_CLIPPED].astype(np.int64),
    }


def summaries_as_dicts(arrays: dict[str, np.ndarray]) -> list[dict[str, Any]]:
    """One plain dict (Python floats, bools, ints, str) per flight of
    :func:`episode_summary_arrays`'s ``arrays``."""
    columns = {key: values.tolist() for key, values in arrays.items()}
    k = len(columns["E_max_ft"])
    return [{key: column[j] for key, column in columns.items()} for j in range(k)]


def episode_summary(
    metrics: np.ndarray, status: int, duration_s: float, has_mach_reference: bool
) -> dict[str, Any]:
    """:func:`episode_summary_arrays` of one flight, as a plain dict.

    Args:
        metrics: The flight's metrics (layout :data:`~lucontrol_env.sim.layout.METRICS`).
        status: Its termination status (``STATUS_*``).
        duration_s: The reference's duration (s).
        has_mach_reference: Whether the reference defines a velocity (the Mach error counts).
    """
    arrays = episode_summary_arrays(
        np.asarray(metrics, dtype=np.float64).reshape(1, -1),
        np.array([status], dtype=np.int64), duration_s, has_mach_reference,
    )  # fmt: skip
    return summaries_as_dicts(arrays)[0]


_REASONS = {status: reason or "end of reference" for status, reason in STATUS_REASONS.items()}
