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
precision. :func:`decode_observation` inverts the scaling (works on any leading batch shape).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from lucontrol_env.model.state import N_STATE, STATE_OBS_SCALE

OBS_DIM = 40
OBS_SLICES = {
    "state": slice(0, 6),
    "reference": slice(6, 12),
    "reference_dot": slice(12, 18),
    "reference_ddot": slice(18, 24),
    "error": slice(24, 30),
    "mask": slice(30, 36),
    "previous_action": slice(36, 38),
    "time": slice(38, 39),
    "progress": slice(39, 40),
}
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
        out[i] = x[i] / sc
        out[6 + i] = s[i] / sc
        out[12 + i] = sd[i] * DOT_TIME_S / sc
        out[18 + i] = sdd[i] * DDOT_TIME_S2 / sc
        out[24 + i] = (x[i] - s[i]) * mask[i] / ERROR_SCALE[i]
        out[30 + i] = mask[i]
    out[36] = previous_action[0]
    out[37] = previous_action[1]
    out[38] = t_s / TIME_SCALE_S
    out[39] = t_s / duration_s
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
    """Undo the scaling of :func:`encode_into`.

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
        state=o[..., 0:6] * sc,
        reference=o[..., 6:12] * sc,
        reference_dot=o[..., 12:18] * sc / DOT_TIME_S,
        reference_ddot=o[..., 18:24] * sc / DDOT_TIME_S2,
        error=o[..., 24:30] * ERROR_SCALE,
        mask=o[..., 30:36],
        previous_action=o[..., 36:38],
        time_s=o[..., 38] * TIME_SCALE_S,
        progress=o[..., 39],
    )
