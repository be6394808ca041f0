"""Horizontal wind profiles W_x(h) and their altitude gradients, for the truth model only.

Kinds (``kind`` argument of ``wind_at``):

* ``WIND_NONE`` (0): no wind.
* ``WIND_PAPER`` (1): Eq. 32, ``W_x = 80 cos(pi h / 10,000)`` ft/s for ``0 <= h <= 25,000`` ft,
  zero otherwise; positive is a tail wind (along the direction of flight).
* ``WIND_TABLE`` (2): a user profile of altitudes (ft, ascending) and wind speeds (ft/s), linearly
  interpolated, edge values held.

The controllers never see the wind; only the truth model's dynamics (Eqs. 33-36) do.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit

from lucontrol_env.model.interp import locate

WIND_NONE, WIND_PAPER, WIND_TABLE = 0, 1, 2
PAPER_WIND_PEAK_FPS = 80.0
PAPER_WIND_TOP_FT = 25000.0
PAPER_WIND_WAVELENGTH_FT = 10000.0


@njit(cache=True)
def wind_at(
    kind: int, table_altitude_ft: np.ndarray, table_wind_fps: np.ndarray, altitude_ft: float
) -> tuple[float, float]:
    """Wind speed W_x (ft/s) and gradient dW_x/dh (1/s per ft of altitude, i.e. ft/s per ft).

    Args:
        kind: One of ``WIND_NONE``, ``WIND_PAPER``, ``WIND_TABLE``.
        table_altitude_ft: Profile altitudes for ``WIND_TABLE`` (ignored otherwise).
        table_wind_fps: Profile wind speeds for ``WIND_TABLE`` (ignored otherwise).
        altitude_ft: Altitude h.
    """
    if kind == WIND_PAPER:
        if altitude_ft < 0.0 or altitude_ft > PAPER_WIND_TOP_FT:
            return 0.0, 0.0
        k = np.pi / PAPER_WIND_WAVELENGTH_FT
        return PAPER_WIND_PEAK_FPS * np.cos(k * altitude_ft), -PAPER_WIND_PEAK_FPS * k * np.sin(
            k * altitude_ft
        )
    if kind == WIND_TABLE:
        i, t = locate(table_altitude_ft, altitude_ft)
        w0, w1 = table_wind_fps[i], table_wind_fps[i + 1]
        inside = table_altitude_ft[0] < altitude_ft < table_altitude_ft[-1]
        slope = (w1 - w0) / (table_altitude_ft[i + 1] - table_altitude_ft[i]) if inside else 0.0
        return (1.0 - t) * w0 + t * w1, slope  # the end values exactly at and beyond the ends
    return 0.0, 0.0


@dataclass(frozen=True)
class WindProfile:
    """A wind option in array form for the compiled model.

    Attributes:
        kind: ``WIND_NONE``, ``WIND_PAPER`` or ``WIND_TABLE``.
        altitude_ft: Profile altitudes (two zeros when unused).
        wind_fps: Profile winds (two zeros when unused).
    """

    kind: int
    altitude_ft: np.ndarray
    wind_fps: np.ndarray

    def at(self, altitude_ft: float) -> tuple[float, float]:
        """``(W_x ft/s, dW_x/dh 1/s)`` at an altitude."""
        return wind_at(self.kind, self.altitude_ft, self.wind_fps, float(altitude_ft))


_UNUSED = np.array([0.0, 1.0])


def make_wind(spec: None | str | WindProfile | dict | Sequence) -> WindProfile:
    """Build a ``WindProfile`` from a user option.

    Args:
        spec: ``None`` (no wind), ``"paper"`` (Eq. 32), a ``WindProfile``, a dict
            ``{"altitude_ft": [...], "wind_fps": [...]}``, or a sequence of ``(altitude_ft, wind_fps)``
            pairs. Profiles need at least two ascending, finite altitudes.

    Raises:
        ValueError: On any other value, naming what is allowed.
    """
    if spec is None or (isinstance(spec, str) and spec.lower() in ("none", "off")):
        return WindProfile(WIND_NONE, _UNUSED, np.zeros(2))
    if isinstance(spec, WindProfile):
        return _checked_profile(spec)
    if isinstance(spec, str):
        if spec.lower() == "paper":
            return WindProfile(WIND_PAPER, _UNUSED, np.zeros(2))
        raise ValueError(
            f"unknown wind {spec!r}: allowed are None, 'paper' (Eq. 32), a dict "
            "{'altitude_ft': [...], 'wind_fps': [...]} or a list of (altitude_ft, wind_fps) pairs"
        )
    if isinstance(spec, dict):
        unknown = set(spec) - {"altitude_ft", "wind_fps"}
        if unknown or not {"altitude_ft", "wind_fps"} <= set(spec):
            raise ValueError(
                f"a wind profile dict needs exactly the keys 'altitude_ft' and 'wind_fps'; got {sorted(spec)}"
            )
        alt, wind = spec["altitude_ft"], spec["wind_fps"]
    else:
        try:
            pairs = np.asarray(spec, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"wind profile must be (altitude_ft, wind_fps) pairs: {exc}") from exc
        if pairs.ndim != 2 or pairs.shape[1] != 2:
            raise ValueError(
                f"wind profile must be a list of (altitude_ft, wind_fps) pairs; got shape {pairs.shape}"
            )
        alt, wind = pairs[:, 0], pairs[:, 1]
    return _table_profile(alt, wind)


def _checked_profile(profile: WindProfile) -> WindProfile:
    """A ``WindProfile`` built by hand, checked as ``make_wind`` checks its options: a
    known kind, and for ``WIND_TABLE`` a table that passes the same checks (the same numbers)."""
    kind = profile.kind
    if isinstance(kind, (bool, np.bool_)) or not isinstance(kind, (int, np.integer)) or kind not in (
        WIND_NONE, WIND_PAPER, WIND_TABLE,
    ):  # fmt: skip
        raise ValueError(
            f"WindProfile kind must be {WIND_NONE} (none), {WIND_PAPER} (paper, Eq. 32) or "
            f"{WIND_TABLE} (table); got {kind!r}"
        )
    if kind == WIND_NONE:
        return make_wind(None)
    if kind == WIND_PAPER:
        return make_wind("paper")
    return _table_profile(profile.altitude_ft, profile.wind_fps)


def _table_profile(alt: object, wind: object) -> WindProfile:
    """A ``WIND_TABLE`` profile of checked altitudes and winds (see ``make_wind``)."""
    try:
        alt = np.asarray(alt, dtype=float)
        wind = np.asarray(wind, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"wind profile altitudes and speeds must be numbers: {exc}") from exc
    if alt.shape != wind.shape or alt.ndim != 1 or alt.size < 2:
        raise ValueError(
            "wind profile needs at least two altitudes and as many wind speeds; got "
            f"{alt.size} altitudes {alt.tolist()!r:.60} and {wind.size} speeds {wind.tolist()!r:.60}"
        )
    if not (np.all(np.isfinite(alt)) and np.all(np.isfinite(wind))):
        raise ValueError(
            f"wind profile values must be finite; got {alt.tolist()!r:.60}, {wind.tolist()!r:.60}"
        )
    if np.any(np.diff(alt) <= 0):
        raise ValueError(
            f"wind profile altitudes must be strictly ascending; got {alt.tolist()!r:.80}"
        )
    if np.any(np.abs(wind) > 500.0):
        raise ValueError(
            f"wind profile speeds must be within +-500 ft/s; got {wind.tolist()!r:.80}"
        )
    return WindProfile(WIND_TABLE, np.ascontiguousarray(alt), np.ascontiguousarray(wind))
