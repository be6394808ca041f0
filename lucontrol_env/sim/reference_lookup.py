"""Compiled look-up of a sampled reference: linear interpolation in time.

A reference is sampled every ``dt_s`` (rows ``k = 0 .. n-1``); at time ``t`` with
``t / dt_s = k + w``, ``s(t) = (1 - w) s_k + w s_{k+1}`` and the same for ``s_dot``, ``s_ddot``;
before the start the first row holds, past the end the last.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _cell(dt_s: float, n: int, t_s: float) -> tuple[int, float]:
    pos = t_s / dt_s
    if not pos > 0.0:  # also NaN: never index outside the table
        return 0, 0.0
    if pos >= n - 1:
        return n - 2, 1.0
    k = int(pos)
    if k > n - 2:
        k = n - 2
    return k, pos - k


@njit(cache=True)
def reference_at(
    dt_s: float,
    state: np.ndarray,
    state_dot: np.ndarray,
    state_ddot: np.ndarray,
    t_s: float,
    s: np.ndarray,
    sd: np.ndarray,
    sdd: np.ndarray,
) -> None:
    """Write ``s(t), s_dot(t), s_ddot(t)`` into ``s, sd, sdd`` by linear interpolation in time."""
    k, w = _cell(dt_s, state.shape[0], t_s)
    a = 1.0 - w
    for i in range(state.shape[1]):
        s[i] = a * state[k, i] + w * state[k + 1, i]
        sd[i] = a * state_dot[k, i] + w * state_dot[k + 1, i]
        sdd[i] = a * state_ddot[k, i] + w * state_ddot[k + 1, i]
