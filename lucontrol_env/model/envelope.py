"""The level-flight envelope: maximum and minimum level Mach per altitude, the ceiling.

At each altitude the Mach number is scanned from 0.1 to the top of the aero tables; a Mach number is
in the envelope when level trim (``lucontrol_env.model.trim.solve_trim``) is feasible there with the
throttle at most ``throttle_max_deg`` (full afterburner by default, military power for the dry
envelope). The boundaries are refined by bisection on trim feasibility; the absolute ceiling is the
highest altitude with any feasible level trim, refined by bisection (100 ft).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lucontrol_env.model.airframe import Airframe
from lucontrol_env.model.trim import solve_trim


@dataclass(frozen=True)
class EnvelopeResult:
    """Level-flight envelope at one power setting.

    Attributes:
        altitudes_ft: Altitudes scanned.
        max_mach: Maximum level Mach per altitude (NaN: no level flight).
        min_mach: Minimum level Mach per altitude (NaN: no level flight).
        absolute_ceiling_ft: Highest altitude with a feasible level trim.
        max_level_mach: Largest of ``max_mach``.
        max_level_mach_altitude_ft: Altitude where it is reached.
        mach_table_limit: Highest Mach of the aero tables; a ``max_mach`` equal to it is limited by
            the table's edge, not by thrust.
        throttle_max_deg: Highest power-lever angle allowed.
        sea_level_max_mach: ``max_mach`` at the lowest scanned altitude.
    """

    altitudes_ft: np.ndarray
    max_mach: np.ndarray
    min_mach: np.ndarray
    absolute_ceiling_ft: float
    max_level_mach: float
    max_level_mach_altitude_ft: float
    mach_table_limit: float
    throttle_max_deg: float
    sea_level_max_mach: float


def solve_envelope(
    airframe: Airframe,
    altitudes_ft: np.ndarray | None = None,
    mach_step: float = 0.02,
    refine_ceiling: bool = True,
    throttle_max_deg: float | None = None,
) -> EnvelopeResult:
    """Level-flight envelope: maximum and minimum level Mach per altitude, and the ceiling.

    Args:
        airframe: The airframe.
        altitudes_ft: Altitudes to scan, ft (default 0 to 80,000 ft every 2,500 ft).
        mach_step: Mach scan step.
        refine_ceiling: Bisect the ceiling between scanned altitudes.
        throttle_max_deg: Highest power-lever angle (default full afterburner;
            ``airframe.throttle_military_deg`` gives the military-power envelope).

    Returns:
        The envelope.
    """
    if altitudes_ft is None:
        altitudes_ft = np.arange(0.0, 80_001.0, 2_500.0)
    altitudes_ft = np.asarray(altitudes_ft, dtype=float)
    throttle = airframe.throttle_max_deg if throttle_max_deg is None else float(throttle_max_deg)
    mach_top = float(airframe.arrays.mach[-1])
    machs = np.arange(0.1, mach_top + 1e-9, mach_step)
    max_mach = np.full(altitudes_ft.shape, np.nan)
    min_mach = np.full(altitudes_ft.shape, np.nan)
    for i, h in enumerate(altitudes_ft):
        lo, hi = mach_band(airframe, float(h), machs, throttle)
        if lo is not None:
            min_mach[i], max_mach[i] = lo, hi
    feasible = np.isfinite(max_mach)
    ceiling = float(altitudes_ft[feasible].max()) if feasible.any() else float("nan")
    if refine_ceiling and feasible.any():
        above = altitudes_ft[altitudes_ft > ceiling]
        if above.size:
            a, b = ceiling, float(above.min())
            while b - a > 100.0:
                mid = 0.5 * (a + b)
                if mach_band(airframe, mid, machs, throttle)[0] is not None:
                    a = mid
                else:
                    b = mid
            ceiling = a
    if feasible.any():
        k = int(np.nanargmax(max_mach))
        vmax, h_vmax = float(max_mach[k]), float(altitudes_ft[k])
    else:
        vmax, h_vmax = float("nan"), float("nan")
    return EnvelopeResult(
        altitudes_ft=altitudes_ft,
        max_mach=max_mach,
        min_mach=min_mach,
        absolute_ceiling_ft=ceiling,
        max_level_mach=vmax,
        max_level_mach_altitude_ft=h_vmax,
        mach_table_limit=mach_top,
        throttle_max_deg=throttle,
        sea_level_max_mach=float(max_mach[0]),
    )


def mach_band(
    airframe: Airframe, altitude_ft: float, machs: np.ndarray, throttle_max_deg: float
) -> tuple[float | None, float | None]:
    """Lowest and highest feasible level Mach at one altitude (bisection-refined, 1e-3).

    Returns ``(None, None)`` when no Mach of ``machs`` trims.
    """

    def ok(m: float) -> bool:
        return solve_trim(airframe, altitude_ft, m, throttle_max_deg).feasible

    good = np.array([ok(float(m)) for m in machs])
    if not good.any():
        return None, None
    idx = np.flatnonzero(good)

    def edge(inside: float, outside: float) -> float:
        while abs(outside - inside) > 1e-3:
            mid = 0.5 * (inside + outside)
            if ok(mid):
                inside = mid
            else:
                outside = mid
        return inside

    lo = float(machs[idx[0]]) if idx[0] == 0 else edge(machs[idx[0]], machs[idx[0] - 1])
    last = idx[-1]
    hi = float(machs[last]) if last == machs.size - 1 else edge(machs[last], machs[last + 1])
    return lo, hi
