"""Smooth surrogates of tabulated data for the optimiser, built with CasADi's ``bspline``.

The run-time model interpolates its tables linearly, whose derivatives jump at every grid line;
an interior-point solver wants continuous derivatives. Two surrogates over the table's own grid
are offered:

* ``"cubic"``: tensor-product cubic B-spline, not-a-knot, passing through every table point
  (C2; may overshoot between points where the data bend sharply);
* ``"smooth_linear"``: CasADi's smoothed multilinear interpolant, equal to the run-time
  (multilinear) model except within a fraction ``smooth_linear_frac`` (default 0.1) of each
  grid spacing around each grid line, where the corner is rounded by a quadratic (C1).

CasADi's B-spline is zero outside its grid, and clamping the argument at the grid edge puts a
kink exactly where solutions like to sit (an altitude or a control limit on the grid's edge).
Each axis is therefore padded first with one extra grid line at either end, one edge spacing out,
whose values either extrapolate the two edge lines linearly (``"linear"``) or repeat the edge
line (``"hold"``, the run-time model's behaviour beyond a table); the argument is clamped to the
padded range only.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Literal

import numpy as np

from lucontrol_env.trajopt._casadi import require_casadi

SurrogateKind = Literal["cubic", "smooth_linear"]
Padding = Literal["linear", "hold", "none"]


def pad_axis(
    grid: np.ndarray, values: np.ndarray, axis: int, padding: Padding = "linear"
) -> tuple[np.ndarray, np.ndarray]:
    """Extend one axis of a table by one grid line at each end.

    Args:
        grid: Strictly increasing grid of that axis, shape ``(n,)`` with ``n >= 2``.
        values: Table, ``values.shape[axis] == n``.
        axis: Axis of ``values`` that ``grid`` labels.
        padding: ``"linear"``: ``v_-1 = 2 v_0 - v_1`` (and likewise at the top);
            ``"hold"``: ``v_-1 = v_0``; ``"none"``: return the inputs unchanged.

    Returns:
        ``(grid, values)`` with ``n + 2`` entries along ``axis``, the new grid lines at
        ``x_-1 = 2 x_0 - x_1`` and ``x_n = 2 x_{n-1} - x_{n-2}``.
    """
    grid = np.asarray(grid, dtype=float)
    values = np.asarray(values, dtype=float)
    if padding == "none":
        return grid, values
    moved = np.moveaxis(values, axis, 0)
    new_grid = np.concatenate([[2 * grid[0] - grid[1]], grid, [2 * grid[-1] - grid[-2]]])
    if padding == "linear":
        low, high = 2 * moved[0] - moved[1], 2 * moved[-1] - moved[-2]
    elif padding == "hold":
        low, high = moved[0], moved[-1]
    else:
        raise ValueError(f"padding must be 'linear', 'hold' or 'none', got {padding!r}")
    new_values = np.concatenate([low[None], moved, high[None]], axis=0)
    return new_grid, np.moveaxis(new_values, 0, axis)


def smooth_table(
    name: str,
    grids: Sequence[np.ndarray],
    values: np.ndarray,
    kind: SurrogateKind = "cubic",
    padding: Padding = "linear",
    smooth_linear_frac: float = 0.1,
) -> Callable[..., Any]:
    """A smooth surrogate ``f(x_1, ..., x_n)`` of an n-dimensional table.

    Args:
        name: Name of the CasADi function.
        grids: One strictly increasing grid per axis.
        values: Table of shape ``tuple(len(g) for g in grids)``.
        kind: ``"cubic"`` or ``"smooth_linear"`` (see the module docstring).
        padding: How each axis is extended before fitting (see ``pad_axis``).
        smooth_linear_frac: Rounded fraction of each spacing (``"smooth_linear"`` only, < 0.5).

    Returns:
        A callable on CasADi scalars (SX/MX/DM or floats), one per axis, returning a scalar.
    """
    ca = require_casadi()
    grid_list = [np.asarray(g, dtype=float) for g in grids]
    table = np.asarray(values, dtype=float)
    if table.shape != tuple(g.size for g in grid_list):
        raise ValueError(f"{name}: table shape {table.shape} does not match the grids")
    for axis in range(len(grid_list)):
        grid_list[axis], table = pad_axis(grid_list[axis], table, axis, padding)
    if kind == "cubic":
        options: dict[str, Any] = {}
    elif kind == "smooth_linear":
        options = {"algorithm": "smooth_linear", "smooth_linear_frac": smooth_linear_frac}
    else:
        raise ValueError(f"kind must be 'cubic' or 'smooth_linear', got {kind!r}")
    spline = ca.interpolant(
        name, "bspline", [list(g) for g in grid_list], table.ravel(order="F"), options
    )
    lows = [float(g[0]) for g in grid_list]
    highs = [float(g[-1]) for g in grid_list]

    def evaluate(*arguments: Any) -> Any:
        if len(arguments) != len(grid_list):
            raise TypeError(f"{name} takes {len(grid_list)} arguments")
        clamped = [
            ca.fmin(ca.fmax(a, lo), hi) for a, lo, hi in zip(arguments, lows, highs, strict=True)
        ]
        return spline(ca.vertcat(*clamped))

    return evaluate
