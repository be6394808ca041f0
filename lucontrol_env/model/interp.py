"""Compiled linear interpolation on rectilinear grids, as the paper's tabular model uses.

For a grid ``g_0 < g_1 < ... < g_{n-1}`` and a query ``x`` the cell index ``i`` and weight ``t`` are

    i = max{j : g_j <= x} (clamped to 0..n-2),    t = (x - g_i) / (g_{i+1} - g_i),

and ``t`` is clamped to [0, 1]: beyond a table's edge the edge value is held (constant
extrapolation). Values are then blended multilinearly. The result is continuous and piecewise
multilinear; its derivatives jump at grid lines, which is part of the control challenge the paper
describes. The slope functions return the derivative inside the cell that contains ``x`` (the cell
to the right at a grid line, zero beyond the edge where the value is held).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def locate(grid: np.ndarray, x: float) -> tuple[int, float]:
    """Cell index and clamped fractional weight of ``x`` in ascending ``grid``.

    Args:
        grid: Ascending 1-D grid, at least two points.
        x: Query value (same unit as ``grid``).

    Returns:
        ``(i, t)`` with ``0 <= i <= n-2`` and ``0 <= t <= 1``.
    """
    n = grid.shape[0]
    if x <= grid[0]:
        return 0, 0.0
    if x >= grid[n - 1]:
        return n - 2, 1.0
    i = int(np.searchsorted(grid, x, side="right")) - 1
    if i > n - 2:
        i = n - 2
    return i, (x - grid[i]) / (grid[i + 1] - grid[i])


@njit(cache=True)
def interp1(grid: np.ndarray, values: np.ndarray, x: float) -> float:
    """Linear interpolation of ``values[grid]`` at ``x`` with the edge value held beyond the grid.

    Written ``(1 - t) v_i + t v_{i+1}`` so that at and beyond an edge (``t`` = 0 or 1) the result is
    the edge value exactly, not to rounding.
    """
    i, t = locate(grid, x)
    return (1.0 - t) * values[i] + t * values[i + 1]


@njit(cache=True)
def interp3_weights(
    t0: float, t1: float, t2: float
) -> tuple[float, float, float, float, float, float, float, float]:
    """The eight trilinear weights for fractional positions ``t0, t1, t2`` (corner order 000..111)."""
    a0, a1, a2 = 1.0 - t0, 1.0 - t1, 1.0 - t2
    return (
        a0 * a1 * a2,
        a0 * a1 * t2,
        a0 * t1 * a2,
        a0 * t1 * t2,
        t0 * a1 * a2,
        t0 * a1 * t2,
        t0 * t1 * a2,
        t0 * t1 * t2,
    )


@njit(cache=True)
def blend3(table: np.ndarray, i: int, j: int, k: int, w: tuple) -> float:
    """Trilinear blend of ``table`` over the cell with lower corner ``(i, j, k)`` and weights ``w``."""
    return (
        w[0] * table[i, j, k]
        + w[1] * table[i, j, k + 1]
        + w[2] * table[i, j + 1, k]
        + w[3] * table[i, j + 1, k + 1]
        + w[4] * table[i + 1, j, k]
        + w[5] * table[i + 1, j, k + 1]
        + w[6] * table[i + 1, j + 1, k]
        + w[7] * table[i + 1, j + 1, k + 1]
    )


@njit(cache=True)
def slope3_last(table: np.ndarray, i: int, j: int, k: int, t0: float, t1: float) -> float:
    """Derivative of the trilinear blend along the last axis, per unit of ``t2`` (cell-local)."""
    a0, a1 = 1.0 - t0, 1.0 - t1
    return (
        a0 * a1 * (table[i, j, k + 1] - table[i, j, k])
        + a0 * t1 * (table[i, j + 1, k + 1] - table[i, j + 1, k])
        + t0 * a1 * (table[i + 1, j, k + 1] - table[i + 1, j, k])
        + t0 * t1 * (table[i + 1, j + 1, k + 1] - table[i + 1, j + 1, k])
    )


@njit(cache=True)
def slope3_first(table: np.ndarray, i: int, j: int, k: int, t1: float, t2: float) -> float:
    """Derivative of the trilinear blend along the first axis, per unit of ``t0`` (cell-local)."""
    a1, a2 = 1.0 - t1, 1.0 - t2
    return (
        a1 * a2 * (table[i + 1, j, k] - table[i, j, k])
        + a1 * t2 * (table[i + 1, j, k + 1] - table[i, j, k + 1])
        + t1 * a2 * (table[i + 1, j + 1, k] - table[i, j + 1, k])
        + t1 * t2 * (table[i + 1, j + 1, k + 1] - table[i, j + 1, k + 1])
    )
