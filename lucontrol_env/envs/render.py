"""Instrument-style RGB frames drawn with NumPy alone (no display, no plotting library).

Layout of a 480 x 320 frame: left, altitude against reference over the episode (reference grey,
aircraft blue); top right, an attitude indicator (horizon tilted by the pitch angle, a tick for the
angle of attack); bottom right, two bars for the stabilator and throttle positions within limits.
"""

from __future__ import annotations

import numpy as np

from lucontrol_env.model.state import IALPHA, IH, ITHETA
from lucontrol_env.sim.core import FlightCore
from lucontrol_env.sim.layout import FLIGHT

WIDTH, HEIGHT = 480, 320
_BG = np.array([18, 22, 30], dtype=np.uint8)
_GRID = np.array([55, 60, 70], dtype=np.uint8)
_REF = np.array([170, 170, 170], dtype=np.uint8)
_AC = np.array([60, 150, 255], dtype=np.uint8)
_SKY = np.array([40, 90, 170], dtype=np.uint8)
_GROUND = np.array([120, 80, 40], dtype=np.uint8)
_BAR = np.array([240, 190, 60], dtype=np.uint8)


def _polyline(img: np.ndarray, xs: np.ndarray, ys: np.ndarray, color: np.ndarray) -> None:
    """Draw a polyline by dense sampling between consecutive points."""
    for x0, y0, x1, y1 in zip(xs[:-1], ys[:-1], xs[1:], ys[1:], strict=True):
        n = int(max(abs(x1 - x0), abs(y1 - y0))) + 1
        px = np.linspace(x0, x1, n).round().astype(int)
        py = np.linspace(y0, y1, n).round().astype(int)
        ok = (px >= 0) & (px < img.shape[1]) & (py >= 0) & (py < img.shape[0])
        img[py[ok], px[ok]] = color
        img[np.clip(py[ok] + 1, 0, img.shape[0] - 1), px[ok]] = color


def draw_frame(
    history: np.ndarray,
    duration_s: float,
    actuator: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> np.ndarray:
    """Draw one frame.

    Args:
        history: Rows ``(t_s, h_ft, h_ref_ft, theta_rad, alpha_rad, stabilator_rad, throttle_deg)``.
        duration_s: Episode length (x-axis span).
        actuator: Current control positions.
        lower: Lower control limits.
        upper: Upper control limits.

    Returns:
        ``uint8`` array of shape (HEIGHT, WIDTH, 3).
    """
    img = np.empty((HEIGHT, WIDTH, 3), dtype=np.uint8)
    img[:] = _BG
    # altitude panel
    x0, x1, y0, y1 = 10, 300, 10, HEIGHT - 10
    img[y0:y1, x0] = _GRID
    img[y1 - 1, x0:x1] = _GRID
    if history.size:
        h = history[:, 1:3]
        lo, hi = float(h.min()), float(h.max())
        span = max(hi - lo, 100.0)
        lo, hi = lo - 0.05 * span, hi + 0.05 * span
        px = x0 + (x1 - x0) * history[:, 0] / max(duration_s, 1e-9)
        for col, color in ((2, _REF), (1, _AC)):
            py = y1 - (y1 - y0) * (history[:, col] - lo) / (hi - lo)
            _polyline(img, px, py, color)
        theta, alpha = float(history[-1, 3]), float(history[-1, 4])
    else:
        theta = alpha = 0.0
    # attitude indicator
    cx, cy, r = 390, 90, 75
    yy, xx = np.mgrid[cy - r : cy + r, cx - r : cx + r]
    inside = (xx - cx) ** 2 + (yy - cy) ** 2 < r * r
    pitch_px = np.degrees(theta) * 2.0
    sky = (yy - cy) < -pitch_px
    sub = img[cy - r : cy + r, cx - r : cx + r]
    sub[inside & sky] = _SKY
    sub[inside & ~sky] = _GROUND
    img[cy, cx - 30 : cx + 30] = _BAR
    tick = int(round(cy + np.degrees(alpha) * 2.0))
    if cy - r < tick < cy + r:
        img[tick, cx + 35 : cx + 50] = _AC
    # control bars
    for k, xb in enumerate((340, 430)):
        frac = float(np.clip((actuator[k] - lower[k]) / (upper[k] - lower[k]), 0.0, 1.0))
        top, bottom = 190, 300
        img[top:bottom, xb : xb + 20] = _GRID
        img[int(bottom - frac * (bottom - top)) : bottom, xb : xb + 20] = _BAR
    return img


def history_row(core: FlightCore, i: int, t_s: float) -> tuple[float, ...]:
    """Aircraft ``i``'s row of a render history at time ``t_s``: ``(t, h, h_ref, theta, alpha,
    stabilator, throttle)``."""
    x = core.flights[i, FLIGHT.x]
    u = core.flights[i, FLIGHT.actuator]
    h_ref = core.reference.at(t_s)[0][IH]
    return (t_s, x[IH], h_ref, x[ITHETA], x[IALPHA], u[0], u[1])
