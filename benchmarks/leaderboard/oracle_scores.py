"""The oracle row of the leaderboard and every entry's errors as ratios to the oracle's.

The oracle's bounds (``lucontrol_env/data/oracle_bounds.json``, made by
``lucontrol report oracle-bounds``) give, for each Challenge task and each point-to-point
task, the best achievable E_max and E_bar of that very flight (see ``lucontrol_env.trajopt``).
For every entry and flight of those suites the ratios

    r_max = E_max(entry) / E_max(oracle),      r_bar = E_bar(entry) / E_bar(oracle)

are formed (1 is the best any controller can do; a failed flight has no ratio and is counted), and
per suite their geometric mean and worst value, so that a task that is hard for every controller
("the oracle's E_max is large too") reads apart from one a controller flies badly. The oracle is a
bound, marked as such and never ranked. Bounds computed on other tables than the loaded ones are
reported as stale and give no ratios.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from benchmarks.leaderboard.config import SUITE_TITLES
from lucontrol_env.model.airframe import load_airframe
from lucontrol_env.model.provenance import warn_if_other_model
from lucontrol_env.tasks.point_to_point_suite import BOUNDS_FILE, load_bounds

ORACLE_SUITES = ("challenge", "point_to_point")
#: Smallest E_bar of the oracle used as a divisor, ft (a near-perfect flight has E_bar ~ 0).
MIN_DIVISOR_FT = 0.1


def bounds_by_name() -> tuple[dict[str, dict[str, Any]], str | None]:
    try:
        doc = load_bounds()
    except ValueError as exc:
        return {}, str(exc).splitlines()[0]
    warn_if_other_model(doc, f"the stored oracle bounds ({BOUNDS_FILE.name})")
    if doc.get("tables_sha256") != load_airframe().tables_sha256:
        return (
            {},
            "the stored bounds were computed on other tables; rerun lucontrol report oracle-bounds --update-shipped-bounds",
        )
    return {t["name"]: t for t in doc.get("tasks", []) if "oracle" in t}, None


def oracle_summary(result: dict[str, Any]) -> dict[str, Any]:
    """``{"suites": {suite: {"oracle": ..., "entries": {name: ratios}}}}`` or a reason for none."""
    suites = [s for s in result["config"]["suites"] if s in ORACLE_SUITES]
    if not suites:
        return {"status": "n/a", "reason": "no suite with oracle bounds was flown"}
    bounds, why = bounds_by_name()
    if why:
        return {"status": "n/a", "reason": why}
    out: dict[str, Any] = {"status": "ok", "kind": "bound, not ranked", "suites": {}}
    for s in suites:
        some = next(
            (e["suites"][s] for e in result["entries"] if e["suites"][s]["status"] == "ok"), None
        )
        names = [c["case"] for c in some["cases"]] if some else []
        missing = [n for n in names if n not in bounds]
        rows = [bounds[n]["oracle"] for n in names if n in bounds]
        suite_out: dict[str, Any] = {
            "missing_bounds": missing,
            "oracle": {
                "n_cases": len(rows),
                "E_max_ft": float(max((r["E_max_ft"] for r in rows), default=np.nan)),
                "E_bar_ft": float(np.mean([r["E_bar_ft"] for r in rows])) if rows else None,
                "n_attainable": int(sum(bool(r["challenge_limits_attainable"]) for r in rows)),
                "cases": [
                    {
                        "case": n,
                        "E_max_ft": bounds[n]["oracle"]["E_max_ft"],
                        "E_bar_ft": bounds[n]["oracle"]["E_bar_ft"],
                        "max_mach_error": bounds[n]["oracle"]["max_mach_error"],
                        "attainable": bounds[n]["oracle"]["challenge_limits_attainable"],
                    }
                    for n in names
                    if n in bounds
                ],  # fmt: skip
            },
            "entries": {},
        }
        for e in result["entries"]:
            r = e["suites"][s]
            if r["status"] != "ok":
                continue
            suite_out["entries"][e["name"]] = entry_ratios(r["cases"], bounds)
        out["suites"][s] = suite_out
    return out


def entry_ratios(cases: list[dict[str, Any]], bounds: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Ratios of one entry's flights to the oracle's (see the module docstring).

    Also counts, on the tasks the oracle says attainable, the flights within the Challenge limits,
    and on the others the flights within 1.5 x the oracle's E_max.
    """
    r_max, r_bar = [], []
    failed = within = attainable = near = hard = 0
    for c in cases:
        b = bounds.get(c["case"])
        if b is None:
            continue
        o = b["oracle"]
        if c["outcome"] != "finished":
            failed += 1
            continue
        r_max.append(c["E_max_ft"] / max(o["E_max_ft"], MIN_DIVISOR_FT))
        r_bar.append(c["E_bar_ft"] / max(o["E_bar_ft"], MIN_DIVISOR_FT))
        if o["challenge_limits_attainable"]:
            attainable += 1
            within += bool(c["within_challenge_limits"])
        else:
            hard += 1
            near += bool(c["E_max_ft"] <= 1.5 * o["E_max_ft"])

    def gmean(v: list[float]) -> float | None:
        return float(np.exp(np.mean(np.log(np.maximum(v, 1e-9))))) if v else None

    return {
        "E_max_ratio_gmean": gmean(r_max),
        "E_max_ratio_worst": float(max(r_max)) if r_max else None,
        "E_bar_ratio_gmean": gmean(r_bar),
        "E_bar_ratio_worst": float(max(r_bar)) if r_bar else None,
        "n_failed": failed,
        "within_limits_where_attainable": f"{within}/{attainable}",
        "within_1.5x_oracle_elsewhere": f"{near}/{hard}",
    }


def _f(x: float | None) -> str:
    return "-" if x is None else (f"{x:.2f}" if x < 100 else f"{x:.0f}")


def oracle_lines(result: dict[str, Any]) -> list[str]:
    """Markdown section: the oracle row and the ratios of every entry."""
    summary = result.get("oracle") or oracle_summary(result)
    if summary.get("status") != "ok":
        return ["", "## Oracle bounds", "", f"No oracle ratios: {summary.get('reason')}."]
    lines = [
        "",
        "## Oracle bounds and ratios",
        "",
        "The oracle is the best achievable flight of each task (optimal control on the model, "
        "replayed through the env: `lucontrol oracle`); it is a bound, not an entry, and is not "
        "ranked. Ratios are per flight, E_max / E_max(oracle) and E_bar / E_bar(oracle): geometric "
        "mean over the suite's flights, worst in brackets (1 = as good as possible). 'limits' "
        "counts flights within +-50 ft and +-0.01 Mach on the tasks where the oracle shows them "
        "attainable; '1.5x' counts flights within 1.5 x the oracle's E_max on the others.",
    ]
    for s, body in summary["suites"].items():
        o = body["oracle"]
        lines += [
            "",
            f"### {SUITE_TITLES.get(s, s)}",
            "",
            f"`oracle` (bound, not ranked): E_max {_f(o['E_max_ft'])} ft, mean E_bar "
            f"{_f(o['E_bar_ft'])} ft; Challenge limits attainable on {o['n_attainable']} of "
            f"{o['n_cases']} tasks.",
            "",
            "| entry | E_max ratio | E_bar ratio | limits | 1.5x | failed |",
            "|---|---|---|---|---|---|",
        ]
        ranked = result["ranking"].get(s, [])
        for name in ranked:
            r = body["entries"].get(name)
            if r is None:
                continue
            lines.append(
                f"| `{name}` | {_f(r['E_max_ratio_gmean'])} ({_f(r['E_max_ratio_worst'])}) | "
                f"{_f(r['E_bar_ratio_gmean'])} ({_f(r['E_bar_ratio_worst'])}) | "
                f"{r['within_limits_where_attainable']} | {r['within_1.5x_oracle_elsewhere']} | "
                f"{r['n_failed']} |"
            )
        if body["missing_bounds"]:
            lines.append(f"\nNo bound stored for: {', '.join(body['missing_bounds'])}.")
    return lines
