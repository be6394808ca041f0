"""What the airframe does, against published data: ``lucontrol report airframe``.

Three measurements of the shipped tables, printed as Markdown (the README's model section) and
written as JSON (``--out``):

* thrust: our maximum and military thrust over their sea-level-static values beside the
  F100-PW-200 deck's (``lucontrol_env/data/f100_thrust_deck.json``) at every deck grid point;
* short period of the bare airframe (``lucontrol_env.model.trim.short_period``) in level trim at the
  Challenge points and along the minimum-time climb, with the control anticipation parameter
  ``CAP = omega_n^2 / (n / alpha)``, ``n / alpha = qbar S CL_alpha / W``, beside the MIL-F-8785C
  Level 1 bands (Category A: 0.35 <= zeta <= 1.30, 0.28 <= CAP <= 3.6; Category B:
  0.30 <= zeta <= 2.0, 0.085 <= CAP <= 3.6), reported, not required;
* sea-level specific excess power at Mach 0.9, 1 g, 45,000 lb, full afterburner
  (``lucontrol_env.model.energy_state.specific_excess_power_fps``).
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from lucontrol_env.data.thrust_model import DECK_FILE
from lucontrol_env.model.airframe import Airframe, aero_coefficients, load_airframe, thrust_lbf
from lucontrol_env.model.atmosphere import density_slug_ft3, speed_of_sound_fps
from lucontrol_env.model.energy_state import specific_excess_power_fps
from lucontrol_env.model.state import IH, IV
from lucontrol_env.model.trim import short_period, solve_trim
from lucontrol_env.tasks.climb_data import load_climb_reference

CHALLENGE_POINTS = (
    ("task 1 (9,800 ft, Mach 0.5)", 9_800.0, 0.5),
    ("task 2 (39,800 ft, Mach 1.4)", 39_800.0, 1.4),
    ("task 3 start (30,000 ft, Mach 0.5)", 30_000.0, 0.5),
    ("task 3 end (30,000 ft, Mach 1.4)", 30_000.0, 1.4),
)
LEVEL1 = {
    "A": {"zeta": (0.35, 1.30), "cap": (0.28, 3.6)},
    "B": {"zeta": (0.30, 2.00), "cap": (0.085, 3.6)},
}
"""MIL-F-8785C Level 1 short-period bands: damping ratio and CAP (1/(g s^2))."""


def thrust_ratio_rows(airframe: Airframe) -> list[dict[str, Any]]:
    """Ours over sea-level static beside the deck's, per power setting and deck grid point."""
    deck = json.loads(DECK_FILE.read_text())
    rows = []
    for power, key, throttle in (
        ("maximum", "max_afterburner_lbf", airframe.throttle_max_deg),
        ("military", "military_lbf", airframe.throttle_military_deg),
    ):
        table = np.asarray(deck[key])
        ours_sls = thrust_lbf(airframe.arrays, throttle, 0.0, 0.0)
        for i, mach in enumerate(deck["mach"]):
            for j, h in enumerate(deck["altitude_ft"]):
                ours = thrust_lbf(airframe.arrays, throttle, float(h), float(mach)) / ours_sls
                ref = table[i, j] / table[0, 0]
                rows.append(
                    {
                        "power": power,
                        "mach": mach,
                        "altitude_ft": h,
                        "ours": round(float(ours), 4),
                        "deck": round(float(ref), 4),
                        "relative_difference": round(float(ours / ref - 1.0), 4),
                    }
                )
    return rows


def load_factor_per_rad(airframe: Airframe, altitude_ft: float, mach: float) -> float:
    """``n / alpha = qbar S CL_alpha / W`` at level trim (CL_alpha by central difference)."""
    trim = solve_trim(airframe, altitude_ft, mach)
    a, d, h = np.radians(trim.alpha_deg), np.radians(trim.stabilator_deg), 1e-3
    cl_a = (
        aero_coefficients(airframe.arrays, a + h, mach, d)[0]
        - aero_coefficients(airframe.arrays, a - h, mach, d)[0]
    ) / (2 * h)
    v = mach * speed_of_sound_fps(altitude_ft)
    return (
        float(0.5 * density_slug_ft3(altitude_ft) * v**2 * airframe.wing_area_ft2 * cl_a)
        / airframe.weight_lbf
    )


def short_period_row(airframe: Airframe, label: str, altitude_ft: float, mach: float) -> dict:
    """Frequency, damping, n/alpha and CAP at one level-trim point, with the Level 1 verdicts."""
    sp = short_period(airframe, altitude_ft, mach)
    n_alpha = load_factor_per_rad(airframe, altitude_ft, mach)
    cap = sp.natural_frequency_rad_s**2 / n_alpha
    row: dict[str, Any] = {
        "point": label,
        "altitude_ft": altitude_ft,
        "mach": mach,
        "natural_frequency_rad_s": round(sp.natural_frequency_rad_s, 3),
        "damping_ratio": round(sp.damping_ratio, 3),
        "n_per_alpha_g_per_rad": round(n_alpha, 2),
        "cap_per_g_s2": round(cap, 3),
    }
    for cat, band in LEVEL1.items():
        z_ok = band["zeta"][0] <= sp.damping_ratio <= band["zeta"][1]
        c_ok = band["cap"][0] <= cap <= band["cap"][1]
        row[f"level1_category_{cat}"] = bool(z_ok and c_ok)
    return row


def climb_points(n: int = 8) -> list[tuple[str, float, float]]:
    """``n`` points of the shipped minimum-time climb (time, altitude, Mach), level-trimmable."""
    ref = load_climb_reference()
    out = []
    for k in np.linspace(0, ref.time_s.size - 1, n).astype(int):
        h = float(ref.state[k, IH])
        mach = float(ref.state[k, IV] / speed_of_sound_fps(h))
        out.append((f"climb t = {ref.time_s[k]:.1f} s", max(h, 0.0), round(mach, 3)))
    return out


def build_report() -> dict[str, Any]:
    """All three measurements."""
    airframe = load_airframe()
    sp_rows = []
    for label, h, m in CHALLENGE_POINTS + tuple(climb_points()):
        if solve_trim(airframe, h, m).feasible:
            sp_rows.append(short_period_row(airframe, label, h, m))
        else:
            sp_rows.append({"point": label, "altitude_ft": h, "mach": m, "trim": "infeasible"})
    ps = float(
        specific_excess_power_fps(airframe, np.array([0.0]), 0.9, airframe.throttle_max_deg)[0]
    )
    return {
        "thrust_ratio": thrust_ratio_rows(airframe),
        "short_period": sp_rows,
        "sea_level_specific_excess_power_mach_0_9_fps": round(ps, 1),
        "level1_bands": LEVEL1,
    }


def markdown(report: dict[str, Any]) -> str:
    """The README tables."""
    lines = ["| power | Mach | " + " | ".join(f"{h:,.0f} ft" for h in range(0, 50_001, 10_000))
             + " |", "|---|---|" + "---|" * 6]  # fmt: skip
    rows = report["thrust_ratio"]
    for power in ("maximum", "military"):
        for mach in sorted({r["mach"] for r in rows}):
            cells = [
                f"{r['ours']:.3f} / {r['deck']:.3f}"
                for r in rows
                if r["power"] == power and r["mach"] == mach
            ]
            lines.append(f"| {power} | {mach:.1f} | " + " | ".join(cells) + " |")
    lines += ["", "| point | omega_n, rad/s | zeta | n/alpha, g/rad | CAP | Level 1 A / B |",
              "|---|---|---|---|---|---|"]  # fmt: skip
    for r in report["short_period"]:
        if "trim" in r:
            lines.append(f"| {r['point']} | - | - | - | - | no level trim |")
            continue
        verdict = " / ".join("yes" if r[f"level1_category_{c}"] else "no" for c in ("A", "B"))
        lines.append(
            f"| {r['point']} | {r['natural_frequency_rad_s']:.2f} | {r['damping_ratio']:.3f} | "
            f"{r['n_per_alpha_g_per_rad']:.1f} | {r['cap_per_g_s2']:.2f} | {verdict} |"
        )
    lines += [
        "",
        "Sea-level specific excess power, Mach 0.9, 1 g, 45,000 lb, full afterburner: "
        f"{report['sea_level_specific_excess_power_mach_0_9_fps']:,.0f} ft/s.",
    ]
    return "\n".join(lines)
