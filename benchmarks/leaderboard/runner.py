"""The leaderboard: every policy, scripted or learned, flown through the same suites and judged by
the paper's metrics.

Suites (``lucontrol_env.tasks.suites``): ``table1`` and ``table2`` (the paper's initial-state
perturbations on the minimum-time climb), ``robustness`` (wind of Eq. 32, aero +-30 %),
``challenge`` (the three Eq. 37 tasks) and ``monte_carlo`` (the first ``mc_n`` flights of the
Monte-Carlo study with ``seed``, the very flights ``lucontrol montecarlo --seed SEED`` starts
with: the paper's randomisation, h0 0-1,000 ft, each flight on its own seed). Per flight: E_max = max |h - h_ref|, E_bar = (1/t_f) integral |h - h_ref| dt
(Eq. 23) over the time flown, and whether it crashed (h below the ground at -35 ft) or departed
the model's envelope.

Per suite and entry: E_max is the worst flight's, E_bar the mean over the suite's flights; the
Monte-Carlo suite adds E_bar's 95th percentile and worst value and the crash rate (crash or
departure). Ranking within a suite: fewer failed flights first (a crash or departure ranks below
every finished flight), then lower mean E_bar, then lower E_max. Overall: the mean of the per-suite
ranks (a suite the entry cannot fly, "n/a", counts as one place below that suite's last), then
fewer failed flights over all suites.

Each entry flies at its own control interval: a policy's ``control_dt_s`` attribute (the pretrained
agents carry the one they were trained at), else the env default 0.02 s. The flights of one entry
on one suite chunk are flown in lockstep with one batched ``predict`` per step, in a process pool
(spawn). Results depend only on the entries, the suites, ``mc_n`` and ``seed``.

Beside the results (not part of them: wall-clock time varies from run to run) the leaderboard
records each entry's compute time per control step, ``result["compute"]``: the time spent in its
``predict`` calls divided by the control steps of all flights they served (a batched call over N
flights counts N steps), over every suite it flew.
"""

from __future__ import annotations

from concurrent.futures import as_completed
from typing import Any

from tqdm import tqdm

from benchmarks.leaderboard.config import (
    CHUNK_SIZE,
    LeaderboardConfig,
    suite_cases,
)
from benchmarks.leaderboard.flights import FlightResult, fly_task, worker_init
from benchmarks.leaderboard.oracle_scores import ORACLE_SUITES, bounds_by_name, oracle_summary
from benchmarks.leaderboard.overall_score import overall_order, overall_scores
from benchmarks.leaderboard.scoring import (
    compute_times,
    entry_info,
    headline,
    mean_suite_ranks,
    rank,
    seed_groups,
    summarise_suite,
)
from benchmarks.worker_pool import worker_pool
from lucontrol_env.envs.config import DEFAULT_CONTROL_DT_S
from lucontrol_env.model.provenance import model_stamp


def leaderboard_tasks(
    cfg: LeaderboardConfig, cases: dict[str, list[Any]]
) -> list[tuple[str, str, str, list[Any]]]:
    """The chunks to fly, ``(spec, suite, env_id, cases)``, in the order ``assemble`` reads:
    entry by entry, suite by suite, env id (and task arguments) by env id, at most
    ``CHUNK_SIZE`` cases each."""
    tasks: list[tuple[str, str, str, list[Any]]] = []
    for spec in cfg.entries:
        for suite_name, suite_cases_ in cases.items():
            by_env: dict[tuple[str, str], list[Any]] = {}
            for c in suite_cases_:
                args = sorted(getattr(c, "env_args", {}).items())
                by_env.setdefault((c.env_id, repr(args)), []).append(c)
            for (env_id, _), group in by_env.items():
                for k in range(0, len(group), CHUNK_SIZE):
                    tasks.append((spec, suite_name, env_id, group[k : k + CHUNK_SIZE]))
    return tasks


def run_leaderboard(cfg: LeaderboardConfig, progress: bool = True) -> dict[str, Any]:
    """Fly every entry through every suite and return the JSON-ready result (with the flights'
    histories under the private key ``_flights`` for the figures)."""
    cases = suite_cases(cfg)
    tasks = leaderboard_tasks(cfg, cases)
    outputs: list[dict[str, Any]] = [None] * len(tasks)  # type: ignore[list-item]
    bar = tqdm(total=sum(len(t[3]) for t in tasks), desc="leaderboard", unit="flight",
               disable=not progress)  # fmt: skip
    if cfg.workers == 1:
        worker_init()
        for i, t in enumerate(tasks):
            outputs[i] = fly_task(t)
            bar.update(len(t[3]))
    else:
        order = sorted(range(len(tasks)), key=lambda i: -len(tasks[i][3]))
        with worker_pool(cfg.workers, initializer=worker_init) as pool:
            futures = {pool.submit(fly_task, tasks[i]): i for i in order}
            for fut in as_completed(futures):
                i = futures[fut]
                outputs[i] = fut.result()
                bar.update(len(tasks[i][3]))
    bar.close()
    return assemble(cfg, cases, tasks, outputs)


def assemble(
    cfg: LeaderboardConfig,
    cases: dict[str, list[Any]],
    tasks: list[tuple[str, str, str, list[Any]]],
    outputs: list[dict[str, Any]],
) -> dict[str, Any]:
    """Combine the task outputs into the result dict (deterministic order)."""
    flights: dict[str, dict[str, list[FlightResult]]] = {s: {} for s in cfg.entries}
    reasons: dict[tuple[str, str], str] = {}
    dts: dict[str, float] = {}
    for (spec, suite_name, _, _), out in zip(tasks, outputs, strict=True):
        if out["ok"]:
            flights[spec].setdefault(suite_name, []).extend(out["results"])
            dts.setdefault(spec, out["control_dt_s"])
        else:
            reasons.setdefault((spec, suite_name), out["reason"])
    entries = []
    for spec in cfg.entries:
        info = entry_info(spec)
        info["control_dt_s"] = dts.get(spec)
        info["suites"] = {}
        for suite_name in cfg.suites:
            if (spec, suite_name) in reasons or not cases[suite_name]:
                why = reasons.get((spec, suite_name), "no cases in this suite")
                info["suites"][suite_name] = {"status": "n/a", "reason": why}
            else:
                info["suites"][suite_name] = summarise_suite(suite_name, flights[spec][suite_name])
        entries.append(info)
    result: dict[str, Any] = {
        "config": {
            "suites": list(cfg.suites),
            "mc_n": cfg.mc_n,
            "seed": cfg.seed,
            "max_cases": cfg.max_cases,
            "reference_entry": cfg.reference_entry,
            "default_control_dt_s": DEFAULT_CONTROL_DT_S,
        },
        "entries": entries,
        "model": model_stamp(),
    }
    result["ranking"] = rank(entries, cfg.suites)
    bounds, _ = bounds_by_name()
    if bounds:
        result["overall_score"] = overall_scores(result, bounds, ORACLE_SUITES)
        result["ranking"]["overall"] = overall_order(
            result["overall_score"], mean_suite_ranks(result["ranking"], entries, cfg.suites)
        )
    result["headline"] = headline(result)
    result["seed_groups"] = seed_groups(result)
    result["oracle"] = oracle_summary(result)
    result["compute"] = compute_times(flights)
    result["_flights"] = flights
    return result
