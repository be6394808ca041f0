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


def episode_summary(
    metrics: np.ndarray, status: int, duration_s: float, has_mach_reference: bool
) -> dict[str, Any]:
    """The metrics reported at episode end (Eq. 23 for E_bar, over the time flown).

    Args:
        metrics: The flight's metrics (layout ``METRICS``).
        status: Its termination status (``STATUS_*``).
        duration_s: The reference's duration (s).
        has_mach_reference: Whether the reference defines a velocity (the Mach error counts).
    """
    flown = float(metrics[METRIC_TIME])
    e_max = float(metrics[METRIC_EMAX])
    mach_err = float(metrics[METRIC_MACH]) if has_mach_reference else 0.0
    finished = status == STATUS_OK
    return {
        "E_max_ft": e_max,
        "E_bar_ft": float(metrics[METRIC_EINT]) / flown if flown > 0 else 0.0,
        "max_mach_error": mach_err,
        "within_challenge_limits": bool(
            finished and e_max <= CHALLENGE_ALTITUDE_LIMIT_FT and mach_err <= CHALLENGE_MACH_LIMIT
        ),
        "crashed": status == STATUS_CRASH,
        "departed": status not in (STATUS_OK, STATUS_CRASH),
        "finished": finished,
        "reason": STATUS_REASONS[status] or "end of reference",
        "time_flown_s": flown,
        "duration_s": duration_s,
        "clipped_actions": int(metrics[METRIC_CLIPPED]),
    }
