"""``lucontrol trim`` and ``lucontrol envelope``: the aircraft model's trimmed flight and envelope."""

from __future__ import annotations

import argparse
import sys

from benchmarks.cli._common import print_human
from lucontrol_env.io import print_json, to_jsonable
from lucontrol_env.model.airframe import load_airframe
from lucontrol_env.model.envelope import solve_envelope
from lucontrol_env.model.trim import short_period, solve_trim


def _trim(args: argparse.Namespace) -> int:
    if not (0.0 <= args.altitude_ft <= 80000.0):
        raise ValueError(f"--altitude-ft must be within [0, 80000]; got {args.altitude_ft:g}")
    if not (0.05 <= args.mach <= 2.5):
        raise ValueError(f"--mach must be within [0.05, 2.5]; got {args.mach:g}")
    airframe = load_airframe()
    result = solve_trim(airframe, args.altitude_ft, args.mach)
    out = {"altitude_ft": args.altitude_ft, "mach": args.mach, **to_jsonable(result)}
    if result.feasible:
        out["short_period"] = to_jsonable(short_period(airframe, args.altitude_ft, args.mach))
    if args.json:
        print_json(out)
    else:
        print_human(out, width=22)
    if not result.feasible:
        sys.stderr.write(
            f"lucontrol trim: no trimmed level flight at {args.altitude_ft:g} ft, Mach "
            f"{args.mach:g} ({result.binding_limit or 'no solution'}): {result.message}\n"
        )
        return 1
    return 0


def envelope_summary() -> dict:
    """The envelope in full afterburner and on military power, with the headline figures.

    Returns:
        ``max_level_mach`` with its altitude, ``absolute_ceiling_ft``, ``military`` (maximum level
        Mach and its altitude on military power), ``sea_level_max_level_mach``, and both envelopes
        per altitude.
    """
    airframe = load_airframe()
    full = solve_envelope(airframe)
    military = solve_envelope(
        airframe, throttle_max_deg=airframe.throttle_military_deg, refine_ceiling=False
    )
    table_edge = full.altitudes_ft[full.max_mach >= full.mach_table_limit - 1e-6]
    return {
        "max_level_mach": round(full.max_level_mach, 3),
        "max_level_mach_altitude_ft": full.max_level_mach_altitude_ft,
        "altitudes_at_table_edge_ft": [float(h) for h in table_edge],
        "absolute_ceiling_ft": full.absolute_ceiling_ft,
        "sea_level_max_level_mach": round(full.sea_level_max_mach, 3),
        "military": {
            "throttle_deg": military.throttle_max_deg,
            "max_level_mach": round(military.max_level_mach, 3),
            "max_level_mach_altitude_ft": military.max_level_mach_altitude_ft,
            "sea_level_max_level_mach": round(military.sea_level_max_mach, 3),
        },
        "mach_table_limit": full.mach_table_limit,
        "full_afterburner": to_jsonable(full),
        "military_power": to_jsonable(military),
    }


def _envelope(args: argparse.Namespace) -> int:
    out = envelope_summary()
    if args.json:
        print_json(out)
        return 0
    mil = out["military"]
    print(
        f"maximum level Mach    {out['max_level_mach']:.2f} at "
        f"{out['max_level_mach_altitude_ft']:,.0f} ft (full afterburner)"
    )
    print(f"absolute ceiling      {out['absolute_ceiling_ft']:,.0f} ft")
    print(
        f"military power        maximum level Mach {mil['max_level_mach']:.2f} at "
        f"{mil['max_level_mach_altitude_ft']:,.0f} ft"
    )
    print(f"sea level             maximum level Mach {out['sea_level_max_level_mach']:.2f}")
    full = out["full_afterburner"]
    print("altitude_ft  min_mach  max_mach  max_mach_military")
    for h, lo, hi, hm in zip(
        full["altitudes_ft"],
        full["min_mach"],
        full["max_mach"],
        out["military_power"]["max_mach"],
        strict=True,
    ):
        cells = [f"{v:8.2f}" if v is not None and v == v else "       -" for v in (lo, hi, hm)]
        print(f"{h:11,.0f}  " + "  ".join(cells))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``trim`` and ``envelope``."""
    p = sub.add_parser(
        "trim",
        help="trimmed level flight at an altitude and Mach number",
        description="Trimmed level flight at an altitude and Mach number, with its short-period "
        "mode. Exit code 1 (and a line on stderr) when no trim exists there.",
    )
    p.add_argument("--altitude-ft", type=float, required=True, help="altitude, ft, in [0, 80000]")
    p.add_argument("--mach", type=float, required=True, help="Mach number, in [0.05, 2.5]")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_trim)
    p = sub.add_parser("envelope", help="maximum level Mach against altitude and the ceiling")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_envelope)
