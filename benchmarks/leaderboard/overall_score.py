"""The leaderboard's overall score: errors normalised by the oracle, Mach counted, failures counted.

On every suite with oracle bounds (the Challenge tasks and the point-to-point suite) each flight f
gets the ratio

    q_f = min(Q_FAIL, max(E_max / E_max*, M / M*)),    M* = max(oracle's Mach error, 0.01),

with E_max* and the oracle's Mach error those of the oracle's flight of the same task (the best
achievable E_max under the oracle's Mach limit) and M the entry's largest Mach error. The Mach
term matters: the oracle holds Mach first, so an entry that lets Mach go can show a smaller E_max
than the bound; the floor 0.01 is the Challenge's Mach limit (an error within it is never charged
above 1). A flight that crashed or departed scores ``Q_FAIL`` = 100, as does any ratio above it,
so a failure is never better than a finished flight. A suite's score is the geometric mean of its
flights' q; the overall score is the geometric mean of the suite scores over the oracle suites
(1 = the oracle everywhere; lower is better). An entry that does not fly every oracle suite gets
no overall score and ranks after those that do, by its per-suite ranks.

A learned entry is *not trained for* a suite when none of the env ids it was trained on is the
suite's (the climb suites fly ``LuClimb-v0``, the Challenge suite ``LuChallenge1-3-v0``, the
point-to-point suite ``LuPointToPoint-v0``); its score there is marked so in the report.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: The ratio of a failed flight (and the largest any flight scores).
Q_FAIL = 100.0
#: The smallest Mach error the Mach ratio divides by (the Challenge's Mach limit).
MACH_FLOOR = 0.01
#: The env ids each suite flies.
SUITE_ENV_IDS: dict[str, tuple[str, ...]] = {
    "table1": ("LuClimb-v0",),
    "table2": ("LuClimb-v0",),
    "robustness": ("LuClimb-v0",),
    "monte_carlo": ("LuClimb-v0",),
    "challenge": ("LuChallenge1-v0", "LuChallenge2-v0", "LuChallenge3-v0"),
    "point_to_point": ("LuPointToPoint-v0",),
}


def flight_ratio(case: dict[str, Any], bound: dict[str, Any]) -> float:
    """``q_f`` of one flight against the oracle's flight of its task (see the module docstring)."""
    if case["outcome"] != "finished":
        return Q_FAIL
    r_alt = float(case["E_max_ft"]) / max(float(bound["E_max_ft"]), 0.1)
    r_mach = float(case["max_mach_error"]) / max(float(bound["max_mach_error"]), MACH_FLOOR)
    return float(min(Q_FAIL, max(r_alt, r_mach)))


def _gmean(values: list[float]) -> float:
    return float(np.exp(np.mean(np.log(np.maximum(values, 1e-9)))))


def suite_score(cases: list[dict[str, Any]], bounds: dict[str, dict[str, Any]]) -> float | None:
    """Geometric mean of the flights' ``q`` over the cases with a bound, ``None`` if none has."""
    q = [flight_ratio(c, bounds[c["case"]]["oracle"]) for c in cases if c["case"] in bounds]
    return _gmean(q) if q else None


def trained_for(entry: dict[str, Any], suite: str) -> bool | None:
    """Whether a learned entry was trained on the suite's env ids (``None``: not a learned entry
    or its training env ids are unknown)."""
    trained = entry.get("trained_on")
    if entry.get("kind") != "learned" or not trained:
        return None
    ids = {trained} if isinstance(trained, str) else set(trained)
    return bool(ids & set(SUITE_ENV_IDS.get(suite, ())))


def overall_scores(
    result: dict[str, Any], bounds: dict[str, dict[str, Any]], oracle_suites: tuple[str, ...]
) -> dict[str, dict[str, Any]]:
    """Per entry: its score on each oracle suite, the overall score (``None`` unless it flew every
    oracle suite), its failed flights there, and the suites it was not trained for."""
    out: dict[str, dict[str, Any]] = {}
    suites = [s for s in oracle_suites if s in result["config"]["suites"]]
    for e in result["entries"]:
        per: dict[str, float | None] = {}
        failed = 0
        for s in suites:
            r = e["suites"][s]
            if r["status"] != "ok":
                per[s] = None
                continue
            per[s] = suite_score(r["cases"], bounds)
            failed += int(r["n_failed"])
        complete = bool(suites) and all(v is not None for v in per.values())
        flown = [v for v in per.values() if v is not None]
        out[e["name"]] = {
            "suites": per,
            "overall": _gmean(flown) if complete else None,
            "n_failed": failed,
            "not_trained_for": [
                s for s in result["config"]["suites"] if trained_for(e, s) is False
            ],
        }
    return out


def overall_order(scores: dict[str, dict[str, Any]], mean_rank: dict[str, float]) -> list[str]:
    """Entries by overall score (lower first); those without one after, by mean per-suite rank."""

    def key(name: str) -> tuple[int, float, float, str]:
        s = scores[name]["overall"]
        return (0 if s is not None else 1, s if s is not None else 0.0, mean_rank[name], name)

    return sorted(scores, key=key)


def _num(x: float | None) -> str:
    return "-" if x is None else (f"{x:.2f}" if x < 10 else f"{x:.1f}" if x < 100 else f"{x:.0f}")


def score_lines(result: dict[str, Any], titles: dict[str, str]) -> list[str]:
    """Markdown section: the overall score and the per-suite ranks side by side."""
    scores = result.get("overall_score")
    if not scores:
        return []
    suites = result["config"]["suites"]
    oracle_suites = [s for s in next(iter(scores.values()))["suites"]]
    by_name = {e["name"]: e for e in result["entries"]}
    lines = [
        "",
        "## Overall score",
        "",
        "Score = geometric mean over the oracle's suites of each suite's geometric mean, over its "
        "flights, of max(E_max / E_max(oracle), Mach error / max(Mach error(oracle), 0.01)); a "
        f"crashed or departed flight counts {Q_FAIL:g} (1 = the oracle everywhere, lower is "
        "better; `benchmarks/leaderboard/overall_score.py`). The overall rank orders by it; "
        "per-suite ranks beside it (within a suite: fewer failed flights first, then lower mean "
        "E_bar). A rank marked * is on a suite the learned entry was not trained for.",
        "",
        "| rank | entry | kind | score | "
        + " | ".join(f"{titles.get(s, s)} score" for s in oracle_suites)
        + " | failed | "
        + " | ".join(f"{titles.get(s, s)} rank" for s in suites)
        + " |",
        "|---" * (5 + len(oracle_suites) + len(suites)) + "|",
    ]
    for i, name in enumerate(result["ranking"]["overall"], 1):
        s = scores[name]
        ranks = []
        for suite in suites:
            order = result["ranking"].get(suite, [])
            cell = str(order.index(name) + 1) if name in order else "n/a"
            ranks.append(cell + ("*" if suite in s["not_trained_for"] else ""))
        lines.append(
            f"| {i} | `{name}` | {by_name[name]['kind']} | {_num(s['overall'])} | "
            + " | ".join(_num(s["suites"][k]) for k in oracle_suites)
            + f" | {s['n_failed']} | "
            + " | ".join(ranks)
            + " |"
        )
    return lines


def headline_lines(result: dict[str, Any], titles: dict[str, str]) -> list[str]:
    """Markdown: per oracle suite, the best entry by its suite score, the best learned entry
    trained for the suite, and the reference entry, with their scores and failed flights."""
    scores = result.get("overall_score")
    if not scores:
        return []
    by_name = {e["name"]: e for e in result["entries"]}
    ref = result["config"].get("reference_entry")
    oracle_suites = list(next(iter(scores.values()))["suites"])
    lines = [
        "",
        "## Headline by the overall score",
        "",
        f"Overall: `{result['ranking']['overall'][0]}` leads. Per oracle suite, its score (1 = the "
        "oracle; lower is better) and failed flights:",
        "",
        "| suite | best entry | best learned entry trained for it | reference |",
        "|---|---|---|---|",
    ]

    def cell(name: str | None, suite: str) -> str:
        if name is None:
            return "none"
        s = scores[name]["suites"].get(suite)
        failed = by_name[name]["suites"][suite].get("n_failed", 0)
        return f"`{name}` {_num(s)} ({failed} failed)"

    for suite in oracle_suites:
        flown = [n for n in scores if scores[n]["suites"].get(suite) is not None]
        best = min(flown, key=lambda n: scores[n]["suites"][suite], default=None)
        learned = [
            n for n in flown if by_name[n]["kind"] == "learned" and trained_for(by_name[n], suite)
        ]
        best_learned = min(learned, key=lambda n: scores[n]["suites"][suite], default=None)
        lines.append(
            f"| {titles.get(suite, suite)} | {cell(best, suite)} | {cell(best_learned, suite)} | "
            f"{cell(ref if ref in flown else None, suite)} |"
        )
    return lines
