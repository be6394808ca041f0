"""The observation: one float32 vector carrying everything a scripted controller needs.

Layout (``OBS_SLICES``), every block scaled to order one:

| slice | content | scaling |
|---|---|---|
| 0:6 | state x | x / STATE_OBS_SCALE |
| 6:12 | reference s(t) | s / STATE_OBS_SCALE |
| 12:18 | s_dot(t) | s_dot * DOT_TIME_S / STATE_OBS_SCALE |
| 18:24 | s_ddot(t) | s_ddot * DDOT_TIME_S2 / STATE_OBS_SCALE |
| 24:30 | tracking error (x - s) * mask | e / ERROR_SCALE |
| 30:36 | reference mask (1 = defined) | - |
| 36:38 | previous action in [-1, 1] | - |
| 38 | time t | t / TIME_SCALE_S |
| 39 | progress t / duration | - |

The tracking error is formed in float64 before rounding to float32, so small errors keep their
precision. ``decode_observation`` inverts the scaling (works on any leading batch shape).
``observation_entries`` lists every entry with its unit, scale and bounds (the docs' table).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from lucontrol_env.model.state import N_STATE, STATE_OBS_SCALE, STATE_VARIABLES
from lucontrol_env.sim.layout import Layout

#: The observation's blocks, in order: the one declaration every reader derives its offsets from.
OBSERVATION = Layout(
    [("state", N_STATE), ("reference", N_STATE), ("reference_dot", N_STATE),
     ("reference_ddot", N_STATE), ("error", N_STATE), ("mask", N_STATE), ("previous_action", 2),
     ("time", 1), ("progress", 1)]
)  # fmt: skip
OBS_DIM = OBSERVATION.size
OBS_SLICES: dict[str, slice] = {name: getattr(OBSERVATION, name) for name in OBSERVATION.names}
#: First entry of each block of ``OBS_SLICES``, for compiled code that reads entries one by one.
OBS_STATE = OBS_SLICES["state"].start
OBS_REFERENCE = OBS_SLICES["reference"].start
OBS_REFERENCE_DOT = OBS_SLICES["reference_dot"].start
OBS_REFERENCE_DDOT = OBS_SLICES["reference_ddot"].start
OBS_ERROR = OBS_SLICES["error"].start
OBS_MASK = OBS_SLICES["mask"].start
OBS_PREVIOUS_ACTION = OBS_SLICES["previous_action"].start
OBS_TIME = OBS_SLICES["time"].start
OBS_PROGRESS = OBS_SLICES["progress"].start
DOT_TIME_S = 10.0
DDOT_TIME_S2 = 100.0
TIME_SCALE_S = 100.0
#: Error scales: V ft/s, alpha rad, theta rad, q rad/s, h ft, d ft.
ERROR_SCALE = np.array([100.0, 0.1, 0.1, 0.2, 500.0, 5000.0])
OBS_BOUND = 1.0e3

_STATE_SCALE = np.ascontiguousarray(STATE_OBS_SCALE, dtype=np.float64)


@njit(cache=True)
def encode_into(
    x: np.ndarray,
    s: np.ndarray,
    sd: np.ndarray,
    sdd: np.ndarray,
    mask: np.ndarray,
    previous_action: np.ndarray,
    t_s: float,
    duration_s: float,
    out: np.ndarray,
) -> None:
    """Write the scaled observation into ``out`` (float32, length ``OBS_DIM``), clipped to
    ``+-OBS_BOUND``."""
    for i in range(N_STATE):
        sc = _STATE_SCALE[i]
        out[OBS_STATE + i] = x[i] / sc
        out[OBS_REFERENCE + i] = s[i] / sc
        out[OBS_REFERENCE_DOT + i] = sd[i] * DOT_TIME_S / sc
        out[OBS_REFERENCE_DDOT + i] = sdd[i] * DDOT_TIME_S2 / sc
        out[OBS_ERROR + i] = (x[i] - s[i]) * mask[i] / ERROR_SCALE[i]
        out[OBS_MASK + i] = mask[i]
    out[OBS_PREVIOUS_ACTION] = previous_action[0]
    out[OBS_PREVIOUS_ACTION + 1] = previous_action[1]
    out[OBS_TIME] = t_s / TIME_SCALE_S
    out[OBS_PROGRESS] = t_s / duration_s
    for i in range(OBS_DIM):
        v = out[i]
        if v > OBS_BOUND:
            out[i] = OBS_BOUND
        elif v < -OBS_BOUND:
            out[i] = -OBS_BOUND


class DecodedObservation(NamedTuple):
    """An observation in physical (internal) units; arrays keep the observation's batch shape."""

    state: np.ndarray
    reference: np.ndarray
    reference_dot: np.ndarray
    reference_ddot: np.ndarray
    error: np.ndarray
    mask: np.ndarray
    previous_action: np.ndarray
    time_s: np.ndarray
    progress: np.ndarray


def as_observation_batch(
    observation: np.ndarray, dtype: type = np.float64
) -> tuple[np.ndarray, bool]:
    """Validate one observation (OBS_DIM,) or a batch (N, OBS_DIM) for a policy.

    Returns:
        ``(batch, single)``: the observations as an (N, OBS_DIM) array of ``dtype``, and whether the
        input was a single observation (so the policy returns one action, not a batch).

    Raises:
        ValueError: On any other shape.
    """
    obs: np.ndarray = np.asarray(observation, dtype=dtype)
    if obs.ndim not in (1, 2) or obs.shape[-1] != OBS_DIM:
        raise ValueError(
            f"observation must have shape ({OBS_DIM},) or (N, {OBS_DIM}); got {obs.shape}"
        )
    return obs.reshape(-1, OBS_DIM), obs.ndim == 1


def decode_observation(obs: np.ndarray) -> DecodedObservation:
    """Undo the scaling of ``encode_into``.

    Args:
        obs: Observation(s), shape (..., OBS_DIM).

    Returns:
        Physical quantities in float64 (state and references in internal units, time in s).

    Raises:
        ValueError: If the last axis is not ``OBS_DIM`` long.
    """
    o = np.asarray(obs, dtype=np.float64)
    if o.shape[-1] != OBS_DIM:
        raise ValueError(
            f"an observation has {OBS_DIM} entries on its last axis; got shape {o.shape}"
        )
    sc = _STATE_SCALE
    return DecodedObservation(
        state=o[..., OBS_SLICES["state"]] * sc,
        reference=o[..., OBS_SLICES["reference"]] * sc,
        reference_dot=o[..., OBS_SLICES["reference_dot"]] * sc / DOT_TIME_S,
        reference_ddot=o[..., OBS_SLICES["reference_ddot"]] * sc / DDOT_TIME_S2,
        error=o[..., OBS_SLICES["error"]] * ERROR_SCALE,
        mask=o[..., OBS_SLICES["mask"]],
        previous_action=o[..., OBS_SLICES["previous_action"]],
        time_s=o[..., OBS_TIME] * TIME_SCALE_S,
        progress=o[..., OBS_PROGRESS],
    )


#: What each block of ``OBSERVATION`` holds, in the order of the layout.
BLOCK_CONTENTS: dict[str, str] = {
    "state": "state x",
    "reference": "reference s(t)",
    "reference_dot": "reference rate ds/dt",
    "reference_ddot": "reference acceleration d2s/dt2",
    "error": "tracking error (x - s), masked",
    "mask": "reference mask (1 where the task defines a reference)",
    "previous_action": "previous action",
    "time": "time t",
    "progress": "progress t / duration",
}


@dataclass(frozen=True)
class ObservationEntry:
    """One entry of the observation: its physical value is ``entry * scale`` (in ``unit``).

    Attributes:
        index: Position in the observation vector.
        block: Block of ``OBSERVATION`` it belongs to.
        name: ``block[variable]``, e.g. ``"reference_dot[h]"``.
        content: What it is, in words.
        unit: Unit of the decoded value (``decode_observation``); ``"-"`` if dimensionless.
        scale: Decoded value per unit of the entry.
        low: Lower bound of the entry in the observation space.
        high: Upper bound of the entry in the observation space.
    """

    index: int
    block: str
    name: str
    content: str
    unit: str
    scale: float
    low: float
    high: float


def _rate_unit(unit: str, order: int) -> str:
    """``unit`` per second to the power ``order`` (``"ft/s"``, 1 -> ``"ft/s^2"``)."""
    per = 1 if unit.endswith("/s") else 0
    base = unit[:-2] if per else unit
    total = per + order
    return base if total == 0 else f"{base}/s" + ("" if total == 1 else f"^{total}")


def observation_entries() -> tuple[ObservationEntry, ...]:
    """Every entry of the observation, in order: the source of the docs' observation table."""
    per_state = {
        "state": (0, STATE_OBS_SCALE),
        "reference": (0, STATE_OBS_SCALE),
        "reference_dot": (1, STATE_OBS_SCALE / DOT_TIME_S),
        "reference_ddot": (2, STATE_OBS_SCALE / DDOT_TIME_S2),
        "error": (0, ERROR_SCALE),
    }
    single = {"time": ("s", TIME_SCALE_S), "progress": ("-", 1.0)}
    rows: list[ObservationEntry] = []
    for block in OBSERVATION.names:
        start, content = OBS_SLICES[block].start, BLOCK_CONTENTS[block]
        if block in per_state:
            order, scales = per_state[block]
            for i, v in enumerate(STATE_VARIABLES):
                unit = _rate_unit(v.unit, order)
                rows.append(ObservationEntry(start + i, block, f"{block}[{v.symbol}]",
                                             f"{content}: {v.name}", unit, float(scales[i]),
                                             -OBS_BOUND, OBS_BOUND))  # fmt: skip
        elif block in single:
            unit, scale = single[block]
            rows.append(ObservationEntry(start, block, block, content, unit, scale,
                                         -OBS_BOUND, OBS_BOUND))  # fmt: skip
        else:
            labels = (
                [v.symbol for v in STATE_VARIABLES]
                if block == "mask"
                else ["stabilator", "throttle"]
            )
            for i, label in enumerate(labels):
                rows.append(ObservationEntry(start + i, block, f"{block}[{label}]",
                                             f"{content}: {label}", "-", 1.0,
                                             -OBS_BOUND, OBS_BOUND))  # fmt: skip
    return tuple(rows)
