"""Point-to-point agents against the oracle, task by task, on one or more bounded suites.

Every entry (a shipped agent, a seed group standing for its members, a run's ``model.zip`` or a
scripted policy's name) flies every task of each suite from its nominal start with the
leaderboard's flying code (``benchmarks.leaderboard.flights.fly_cases``), and each flight is set
against the oracle's flight of the same task (E_max*, M*: its E_max and Mach error):

    close    E_max <= max(2 E_max*, 50 ft)  and  M <= max(2 M*, 0.02)
    limits   E_max <= 50 ft and M <= 0.01 (the Challenge limits), counted on the tasks where the
             oracle shows them attainable

and scored by the leaderboard's flight ratio ``q = max(E_max / E_max*, M / max(M*, 0.01))``
(``benchmarks.leaderboard.overall_score``; a failure scores 100). A seed group's *median seed*
is the seed with the median suite score (the geometric mean of ``q`` over the tasks): the plain
mean of ``E_max / E_max*`` is dominated by the accelerations, where the oracle's E_max is a few
thousandths of a foot. Over a group, the IQM of E_bar* (the leaderboard's penalised E_bar) over
seeds x tasks is given with its 95 % stratified-bootstrap interval (rliable).

A suite is a bounds file of ``lucontrol report oracle-bounds``: the shipped one (seed 2026) or
one of the point-to-point tasks alone (``--no-challenge --seed S``), e.g. a suite drawn after
the agents were trained.
"""

from __future__ import annotations

import io
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from baselines.pretrained import group_members
from benchmarks.leaderboard.flights import fly_cases
from benchmarks.leaderboard.overall_score import flight_ratio
from benchmarks.leaderboard.scoring import summarise_suite
from benchmarks.leaderboard.seed_stats import interval_estimates, penalised_e_bar
from lucontrol_env.figures import pyplot
from lucontrol_env.io import atomic_write_bytes, atomic_write_text
from lucontrol_env.model.airframe import load_airframe
from lucontrol_env.tasks.point_to_point_suite import (
    BOUNDS_FILE,
    POINT_TO_POINT_ENV_ID,
    load_bounds,
)
from lucontrol_env.tasks.suites import Case

REPO = Path(__file__).resolve().parents[1]
#: E_max and Mach error of a "close" flight: within max(FACTOR x the oracle's, FLOOR).
CLOSE_FACTOR = 2.0
CLOSE_FLOOR_FT = 50.0
CLOSE_FLOOR_MACH = 0.02
#: The scripted entries flown beside the agents: the best that reads only the observation, and NMPC.
DEFAULT_SCRIPTED = ("lu3-gamma", "nmpc")


def suite_tasks(bounds_file: str | Path) -> dict[str, Any]:
    """``{"name", "seed", "file", "tasks": [{"name", "kind", "env_args", "oracle"}]}`` of the
    point-to-point tasks of a bounds file.

    Raises:
        ValueError: The file cannot be read, holds no bounded point-to-point task, or was made
            on other tables than the loaded ones.
    """
    doc = load_bounds(bounds_file)
    tasks = [
        t for t in doc.get("tasks", [])
        if t.get("env_id") == POINT_TO_POINT_ENV_ID and t.get("oracle")
    ]  # fmt: skip
    if not tasks:
        raise ValueError(f"{bounds_file} holds no bounded point-to-point task")
    if doc.get("tables_sha256") != load_airframe().tables_sha256:
        raise ValueError(f"{bounds_file} was computed on other tables than the loaded ones")
    seed = int(doc.get("generator", {}).get("seed", -1))
    return {"name": f"seed {seed}", "seed": seed, "file": shown_path(bounds_file), "tasks": tasks}


def shown_path(path: str | Path) -> str:
    """``path`` relative to the repository when inside it (as the reports show it), else as is."""
    try:
        return str(Path(path).resolve().relative_to(REPO))
    except ValueError:
        return str(path)


def expand_entries(entries: list[str]) -> dict[str, list[str]]:
    """Entry name -> the specs it flies: a shipped seed group's members, else the entry itself."""
    return {e: group_members(e) or [e] for e in entries}


def judge_flight(case: dict[str, Any], oracle: dict[str, Any]) -> dict[str, Any]:
    """One flight's tests against the oracle's flight of its task (see the module docstring)."""
    finished = case["outcome"] == "finished"
    close = (
        finished
        and case["E_max_ft"] <= max(CLOSE_FACTOR * oracle["E_max_ft"], CLOSE_FLOOR_FT)
        and case["max_mach_error"] <= max(CLOSE_FACTOR * oracle["max_mach_error"], CLOSE_FLOOR_MACH)
    )
    attainable = bool(oracle["challenge_limits_attainable"])
    return {
        **case,
        "E_bar_star_ft": penalised_e_bar(case),
        "q": flight_ratio(case, oracle),
        "close": bool(close),
        "attainable": attainable,
        "within_limits": bool(finished and attainable and case["within_challenge_limits"]),
    }


def fly_suite(spec: str, suite: dict[str, Any]) -> list[dict[str, Any]]:
    """``spec`` flown on every task of ``suite``, each flight judged (``judge_flight``)."""
    out = []
    for task in suite["tasks"]:
        case = Case(POINT_TO_POINT_ENV_ID, task["name"], env_args=dict(task["env_args"]))
        _, results = fly_cases(spec, POINT_TO_POINT_ENV_ID, [case])
        flown = summarise_suite("point_to_point", results)["cases"][0]
        out.append(judge_flight(flown, task["oracle"]))
    return out


def run_summary(flights: list[dict[str, Any]]) -> dict[str, Any]:
    """Counts and scores of one run (seed) over a suite."""
    q = np.array([f["q"] for f in flights])
    return {
        "n_tasks": len(flights),
        "n_failed": sum(f["outcome"] != "finished" for f in flights),
        "n_close": sum(f["close"] for f in flights),
        "n_attainable": sum(f["attainable"] for f in flights),
        "n_within_limits": sum(f["within_limits"] for f in flights),
        "suite_score": float(np.exp(np.mean(np.log(np.maximum(q, 1e-9))))),
        "E_bar_mean_ft": float(np.mean([f["E_bar_ft"] for f in flights])),
        "E_max_worst_ft": float(max(f["E_max_ft"] for f in flights)),
    }


def group_summary(runs: dict[str, list[dict[str, Any]]]) -> dict[str, Any]:
    """The median seed (by suite score) and the IQM of E_bar* over seeds x tasks with its interval."""
    names = list(runs)
    scores = {n: run_summary(f)["suite_score"] for n, f in runs.items()}
    ranked = sorted(names, key=lambda n: scores[n])
    median = ranked[(len(ranked) - 1) // 2]
    matrix = np.array([[f["E_bar_star_ft"] for f in runs[n]] for n in names], dtype=np.float64)
    est = interval_estimates({"E_bar_star": matrix})["E_bar_star"]
    return {
        "seeds": names,
        "median_seed": median,
        "median_seed_summary": run_summary(runs[median]),
        "E_bar_star_iqm_ft": est["iqm_ft"],
        "E_bar_star_ci_ft": [est["ci_low_ft"], est["ci_high_ft"]],
    }


def judge(
    entries: list[str], bounds_files: Sequence[str | Path], progress: bool = False
) -> dict[str, Any]:
    """Every entry on every suite: per flight, per run and per entry (see the module docstring)."""
    groups = expand_entries(entries)
    out: dict[str, Any] = {"entries": {e: list(specs) for e, specs in groups.items()}, "suites": []}
    for bounds_file in bounds_files:
        suite = suite_tasks(bounds_file)
        flights: dict[str, dict[str, list[dict[str, Any]]]] = {}
        for entry, specs in groups.items():
            flights[entry] = {}
            for spec in specs:
                if progress:
                    print(f"{suite['name']}: {spec}", flush=True)
                flights[entry][spec] = fly_suite(spec, suite)
        out["suites"].append({
            "name": suite["name"],
            "seed": suite["seed"],
            "file": suite["file"],
            "oracle": [
                {"case": t["name"], "E_max_ft": t["oracle"]["E_max_ft"],
                 "max_mach_error": t["oracle"]["max_mach_error"],
                 "attainable": bool(t["oracle"]["challenge_limits_attainable"])}
                for t in suite["tasks"]
            ],
            "runs": {s: {"summary": run_summary(f), "flights": f}
                     for runs in flights.values() for s, f in runs.items()},
            "groups": {e: group_summary(runs) for e, runs in flights.items()},
        })  # fmt: skip
    return out


def plot(result: dict[str, Any], path: str | Path) -> None:
    """One panel per suite: each task's ratio ``q`` to the oracle, one marker per run (log axis);
    the line q = 2 is the "close" test's factor."""
    plt = pyplot()
    suites = result["suites"]
    fig, axes = plt.subplots(len(suites), 1, figsize=(11.0, 3.6 * len(suites)), squeeze=False)
    for ax, s in zip(axes[:, 0], suites, strict=True):
        names = [o["case"] for o in s["oracle"]]
        x = np.arange(len(names))
        for k, (entry, specs) in enumerate(result["entries"].items()):
            for j, spec in enumerate(specs):
                q = [f["q"] for f in s["runs"][spec]["flights"]]
                ax.scatter(x + 0.12 * (k - 1), q, s=14, color=f"C{k}", alpha=0.8,
                           label=entry if j == 0 else None)  # fmt: skip
        ax.axhline(CLOSE_FACTOR, color="k", ls="--", lw=0.8, label="2 x the oracle")
        ax.set_yscale("log")
        ax.set_xticks(x, [n.removeprefix("p2p-") for n in names], rotation=60, fontsize=7)
        ax.set_ylabel("q = max(E_max / E_max*, M / M*)")
        ax.set_title(f"point-to-point suite {s['name']}: each flight against the oracle's")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7, ncol=4)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    atomic_write_bytes(path, buf.getvalue())
    plt.close(fig)


def markdown(result: dict[str, Any], command: str) -> str:
    """The report as a Markdown page (the figure beside it)."""
    lines = [
        "# Point-to-point agents against the oracle, task by task",
        "",
        f"Made by `{command}` (`benchmarks/point_to_point_agents.py`). A flight is *close* when "
        f"E_max <= max(2 x the oracle's, {CLOSE_FLOOR_FT:.0f} ft) and its Mach error <= max(2 x "
        f"the oracle's, {CLOSE_FLOOR_MACH}); *within the limits* counts the tasks where the oracle "
        "shows the Challenge limits attainable; the suite score is the geometric mean over the "
        "tasks of the leaderboard's ratio q to the oracle (1 = the oracle). A group's median seed "
        "is the one with the median suite score; its IQM of E_bar* is over seeds x tasks, with "
        "the 95 % stratified-bootstrap interval.",
        "",
        "![each flight against the oracle](point_to_point_agents.png)",
    ]
    for s in result["suites"]:
        n = len(s["oracle"])
        att = sum(o["attainable"] for o in s["oracle"])
        lines += [
            "",
            f"## Suite {s['name']} ({n} tasks, {att} with the limits attainable; `{s['file']}`)",
            "",
            "| run | failed | close | within the limits | suite score | E_bar mean, ft | "
            "E_max worst, ft |",
            "|---|---|---|---|---|---|---|",
        ]
        for spec, r in s["runs"].items():
            m = r["summary"]
            lines.append(
                f"| `{spec}` | {m['n_failed']} | {m['n_close']}/{n} | "
                f"{m['n_within_limits']}/{m['n_attainable']} | {m['suite_score']:.2f} | "
                f"{m['E_bar_mean_ft']:,.1f} | {m['E_max_worst_ft']:,.0f} |"
            )
        lines += [
            "",
            "| entry | seeds | median seed | its close | its within the limits | "
            "IQM of E_bar* [95 %], ft |",
            "|---|---|---|---|---|---|",
        ]
        for entry, g in s["groups"].items():
            m = g["median_seed_summary"]
            lo, hi = g["E_bar_star_ci_ft"]
            lines.append(
                f"| `{entry}` | {len(g['seeds'])} | `{g['median_seed']}` | {m['n_close']}/{n} | "
                f"{m['n_within_limits']}/{m['n_attainable']} | "
                f"{g['E_bar_star_iqm_ft']:,.1f} [{lo:,.1f}, {hi:,.1f}] |"
            )
    return "\n".join(lines) + "\n"


def default_bounds_files() -> list[Path]:
    """The shipped suite and the suites bounded beside this report (docs/point_to_point_agents)."""
    here = REPO / "docs" / "point_to_point_agents"
    return [BOUNDS_FILE, *sorted(here.glob("oracle_bounds_seed*.json"))]


def write(result: dict[str, Any], out: Path, command: str) -> list[Path]:
    """``point_to_point_agents.{json,md,png}`` in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "point_to_point_agents.json", out / "point_to_point_agents.md",
             out / "point_to_point_agents.png"]  # fmt: skip
    atomic_write_text(paths[0], json.dumps(result, indent=1) + "\n")
    atomic_write_text(paths[1], markdown(result, command))
    plot(result, paths[2])
    return paths
