"""What the NMPC's ground margin costs and buys: its settings against Table 2's IQM and the
Monte-Carlo failures.

    lucontrol report nmpc-ground-margin [--suites table2 monte_carlo] [--out docs/nmpc]

The ground row keeps ``h - m(s) >= ground + clearance`` along the prediction, with the margin
``m = tau s + s^2 / (2 a)`` of the sink rate ``s`` (``baselines.nmpc_constraints``). A larger
margin pulls out of more dives (the Monte-Carlo study's early ground crashes) and slows every
descent onto the climb's sea-level reference (Table 2's ``+200 ft h0``). Each setting of
``MARGINS`` flies the leaderboard's suites with the leaderboard's flying code and otherwise the
shipped ``nmpc``; per suite the failures and the IQM of E_bar* (the leaderboard's penalised
E_bar; ``scipy.stats.trim_mean`` over the flights, as rliable's IQM of one run) are written to
``nmpc_ground_margin.{json,md}``.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import trim_mean

from baselines.nmpc import DEFAULT_LIMITS, NMPCPolicy, make_nmpc
from benchmarks.leaderboard.config import LeaderboardConfig, suite_cases
from benchmarks.leaderboard.flights import fly_cases
from benchmarks.leaderboard.runner import leaderboard_tasks
from benchmarks.leaderboard.scoring import summarise_suite
from benchmarks.leaderboard.seed_stats import penalised_e_bar
from lucontrol_env.io import atomic_write_text

#: The settings compared, as ``StateLimits`` fields of the ground row: the shipped one (a 2 g
#: pull-up scaled by the lift ratio the flight is seen to produce), the same 2 g unscaled, the
#: earlier 1.5 g unscaled, a 2.5 g pull-up scaled, and the first constrained NMPC's 2 s of sink.
MARGINS: tuple[dict[str, Any], ...] = (
    {},
    {"pull_up_scales_with_lift": False},
    {"pull_up_g": 1.5, "pull_up_scales_with_lift": False},
    {"pull_up_g": 2.5},
    {"sink_time_s": 2.0, "pull_up_g": None},
)
DEFAULT_SUITES = ("table2", "monte_carlo")


def _label(margin: dict[str, Any]) -> str:
    lim = replace(DEFAULT_LIMITS, **margin)
    pull = "none" if lim.pull_up_g is None else f"{lim.pull_up_g:g} g"
    if lim.pull_up_g is not None and lim.pull_up_scales_with_lift:
        pull += " x lift ratio"
    return f"tau {lim.sink_time_s:g} s, pull-up {pull}, clearance {lim.ground_clearance_ft:g} ft"


def fly_margin(
    margin: dict[str, Any], suites: tuple[str, ...], max_cases: int | None = None
) -> dict[str, Any]:
    """The shipped ``nmpc`` with the ground row's ``margin`` on ``suites``: per suite the failed
    flights (names), the IQM of E_bar* and the E_bar* of every flight."""
    limits = replace(DEFAULT_LIMITS, **margin)

    def make_policy(spec: str, env_id: str, env: Any) -> NMPCPolicy:
        return make_nmpc(env_id, env, limits=limits)

    cfg = LeaderboardConfig(entries=("nmpc",), suites=suites, max_cases=max_cases)
    results: dict[str, list[Any]] = {}
    for spec, name, env_id, group in leaderboard_tasks(cfg, suite_cases(cfg)):
        results.setdefault(name, []).extend(fly_cases(spec, env_id, group, make_policy)[1])
    out: dict[str, Any] = {"margin": margin, "label": _label(margin), "suites": {}}
    for name, flown in results.items():
        cases = summarise_suite(name, flown)["cases"]
        e_bar = np.array([penalised_e_bar(c) for c in cases])
        out["suites"][name] = {
            "n_flights": len(cases),
            "failed": [c["case"] for c in cases if c["outcome"] != "finished"],
            "E_bar_star_iqm_ft": float(trim_mean(e_bar, 0.25)),
            "E_bar_star_ft": {c["case"]: float(x) for c, x in zip(cases, e_bar, strict=True)},
        }
    return out


def study(
    suites: tuple[str, ...] = DEFAULT_SUITES,
    margins: tuple[dict[str, Any], ...] = MARGINS,
    max_cases: int | None = None,
) -> list[dict[str, Any]]:
    """``fly_margin`` for every setting."""
    return [fly_margin(m, suites, max_cases) for m in margins]


def markdown(rows: list[dict[str, Any]], command: str) -> str:
    """The study as a Markdown table."""
    suites = list(rows[0]["suites"])
    head = " | ".join(f"{s}: failed, IQM of E_bar* (ft)" for s in suites)
    lines = [
        "# NMPC: what the ground margin costs and buys",
        "",
        f"Made by `{command}` (`benchmarks/reproduction/nmpc_ground_margin.py`); the first row "
        "is the shipped setting.",
        "",
        f"| ground margin | {head} |",
        "|---|" + "---|" * len(suites),
    ]
    for r in rows:
        cells = [
            f"{len(r['suites'][s]['failed'])} of {r['suites'][s]['n_flights']}, "
            f"{r['suites'][s]['E_bar_star_iqm_ft']:.3f}"
            for s in suites
        ]
        lines.append(f"| {r['label']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write(rows: list[dict[str, Any]], out: Path, command: str) -> list[Path]:
    """``nmpc_ground_margin.{json,md}`` in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "nmpc_ground_margin.json", out / "nmpc_ground_margin.md"]
    atomic_write_text(paths[0], json.dumps({"command": command, "rows": rows}, indent=1) + "\n")
    atomic_write_text(paths[1], markdown(rows, command))
    return paths
