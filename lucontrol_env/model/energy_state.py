"""Energy-state (Rutowski) estimate of the minimum time to climb, from the runtime tables.

The energy height ``E = h + V^2 / (2 g)`` of a point mass changes at the specific excess power

    dE/dt = P_s(h, M) = V (T(throttle, h, M) cos(alpha) - D) / W

in 1-g flight (``L = W``, ``alpha`` and the stabilator trimmed so that ``Cm = 0``). The
energy-state approximation (Bryson, Desai & Hoffman 1969; Rutowski 1954) trades altitude for speed
at constant ``E`` instantly, so the fastest climb from ``E0`` to ``Ef`` flies, at each energy, the
point of the ``E`` contour with the largest ``P_s``:

    t_min = integral from E0 to Ef of dE / max_{h, M : E(h, M) = E} P_s(h, M)

Neglecting the time of those exchanges (and of the final altitude-for-speed trade) makes it an
estimate from below in practice: a full trajectory optimum on the same model takes at least about
as long. Here ``P_s`` is evaluated on a Mach grid by columns: for each Mach the trimmed polar
``CL(alpha), CD(alpha)`` is built from the tables (the stabilator linearly interpolated to
``Cm = 0`` at each table alpha), and along each column ``E(h)`` is monotone, so ``P_s`` on the
contour is interpolated in ``E`` exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lucontrol_env.model.airframe import G_FPS2, Airframe, thrust_lbf
from lucontrol_env.model.atmosphere import density_slug_ft3, speed_of_sound_fps


@dataclass(frozen=True)
class EnergyClimbEstimate:
    """Energy-state minimum time to climb.

    Attributes:
        time_s: Estimated minimum time from ``initial_energy_ft`` to ``final_energy_ft``.
        initial_energy_ft: ``E0``, ft.
        final_energy_ft: ``Ef``, ft.
        energy_ft: Energy levels of the path, ft.
        altitude_ft: Altitude of the maximum-``P_s`` point at each level, ft.
        mach: Mach number there.
        specific_excess_power_fps: ``P_s`` there, ft/s.
        throttle_deg: Power-lever angle used.
    """

    time_s: float
    initial_energy_ft: float
    final_energy_ft: float
    energy_ft: np.ndarray
    altitude_ft: np.ndarray
    mach: np.ndarray
    specific_excess_power_fps: np.ndarray
    throttle_deg: float


def energy_height_ft(altitude_ft: float | np.ndarray, velocity_fps: float | np.ndarray):
    """``E = h + V^2 / (2 g)``, ft."""
    return altitude_ft + np.square(velocity_fps) / (2.0 * G_FPS2)


def trimmed_polar(airframe: Airframe, mach: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Moment-trimmed ``alpha_rad, CL, CD`` at ``mach`` on the tables' alpha grid (attached branch).

    At each table alpha the stabilator with ``Cm = 0`` is found by linear interpolation along the
    stabilator axis (the tables are linear there within a cell); alphas with no trim inside the
    stabilator limits are dropped, and the polar is cut at its lift peak.
    """
    m = airframe.arrays
    j = int(np.clip(np.searchsorted(m.mach, mach) - 1, 0, m.mach.size - 2))
    w = float(np.clip((mach - m.mach[j]) / (m.mach[j + 1] - m.mach[j]), 0.0, 1.0))
    cl, cd, cm = ((1 - w) * t[:, j, :] + w * t[:, j + 1, :] for t in (m.cl, m.cd, m.cm))
    alphas, cls, cds = [], [], []
    for i, alpha in enumerate(m.alpha_rad):
        row = cm[i]
        crossing = np.flatnonzero(np.sign(row[:-1]) != np.sign(row[1:]))
        if crossing.size == 0:
            continue
        k = int(crossing[0])
        f = row[k] / (row[k] - row[k + 1])
        alphas.append(alpha)
        cls.append((1 - f) * cl[i, k] + f * cl[i, k + 1])
        cds.append((1 - f) * cd[i, k] + f * cd[i, k + 1])
    a, c_l, c_d = np.array(alphas), np.array(cls), np.array(cds)
    start = int(np.argmin(c_l))
    peak = start + int(np.argmax(c_l[start:]))
    return a[start : peak + 1], c_l[start : peak + 1], c_d[start : peak + 1]


def specific_excess_power_fps(
    airframe: Airframe, altitude_ft: np.ndarray, mach: float, throttle_deg: float
) -> np.ndarray:
    """``P_s`` at 1 g along one Mach column (NaN where 1-g trim needs more than the lift peak)."""
    alpha_t, cl_t, cd_t = trimmed_polar(airframe, mach)
    h = np.asarray(altitude_ft, dtype=float)
    v = mach * np.array([speed_of_sound_fps(x) for x in h])
    qbar_s = 0.5 * np.array([density_slug_ft3(x) for x in h]) * v**2 * airframe.wing_area_ft2
    cl_req = airframe.weight_lbf / qbar_s
    alpha = np.interp(cl_req, cl_t, alpha_t)
    drag = qbar_s * np.interp(cl_req, cl_t, cd_t)
    thrust = np.array([thrust_lbf(airframe.arrays, throttle_deg, x, mach) for x in h])
    ps = v * (thrust * np.cos(alpha) - drag) / airframe.weight_lbf
    return np.where(cl_req <= cl_t[-1], ps, np.nan)


def energy_climb_estimate(
    airframe: Airframe,
    initial_energy_ft: float,
    final_energy_ft: float,
    throttle_deg: float,
    mach_grid: np.ndarray | None = None,
    altitude_grid_ft: np.ndarray | None = None,
    energy_step_ft: float = 100.0,
) -> EnergyClimbEstimate:
    """Rutowski minimum time to climb from ``initial_energy_ft`` to ``final_energy_ft``.

    Args:
        airframe: The airframe (runtime tables).
        initial_energy_ft: Start energy height, ft.
        final_energy_ft: End energy height, ft.
        throttle_deg: Power-lever angle flown, deg.
        mach_grid: Mach numbers of the columns (default 0.15-2.5 every 0.01).
        altitude_grid_ft: Altitudes along each column (default 0-75,000 ft every 250 ft).
        energy_step_ft: Energy step of the quadrature, ft.

    Raises:
        ValueError: If some energy level between the two has no point with positive ``P_s``.
    """
    machs = np.arange(0.15, 2.495, 0.01) if mach_grid is None else np.asarray(mach_grid)
    alts = np.arange(0.0, 75_001.0, 250.0) if altitude_grid_ft is None else altitude_grid_ft
    levels = np.arange(initial_energy_ft, final_energy_ft + energy_step_ft / 2, energy_step_ft)
    best_ps = np.full(levels.shape, -np.inf)
    best_h = np.full(levels.shape, np.nan)
    best_m = np.full(levels.shape, np.nan)
    for mach in machs:
        ps = specific_excess_power_fps(airframe, alts, float(mach), throttle_deg)
        v = mach * np.array([speed_of_sound_fps(x) for x in alts])
        e = energy_height_ft(alts, v)
        ok = np.isfinite(ps)
        if ok.sum() < 2:
            continue
        inside = (levels >= e[ok][0]) & (levels <= e[ok][-1])
        ps_at = np.interp(levels[inside], e[ok], ps[ok])
        h_at = np.interp(levels[inside], e[ok], alts[ok])
        better = ps_at > best_ps[inside]
        idx = np.flatnonzero(inside)[better]
        best_ps[idx], best_h[idx], best_m[idx] = ps_at[better], h_at[better], mach
    if not np.all(best_ps > 0.0):
        low = levels[~(best_ps > 0.0)][0]
        raise ValueError(f"no positive specific excess power at energy height {low:,.0f} ft")
    time_s = float(np.trapezoid(1.0 / best_ps, levels))
    return EnergyClimbEstimate(
        time_s=time_s,
        initial_energy_ft=float(initial_energy_ft),
        final_energy_ft=float(final_energy_ft),
        energy_ft=levels,
        altitude_ft=best_h,
        mach=best_m,
        specific_excess_power_fps=best_ps,
        throttle_deg=float(throttle_deg),
    )
