"""The leaderboard's numbers from the flights: per-suite summaries, rankings, the headline, the
spread over seeds and the compute times."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from baselines.pretrained import pretrained_info
from baselines.registry import POLICIES
from baselines.rl.metadata import expert_label
from baselines.sb3_loading import agent_label, read_metadata
from benchmarks.leaderboard.config import PRIVILEGED_ENTRIES, SCRIPTED_ENTRIES
from benchmarks.leaderboard.flights import FlightResult
from lucontrol_env.model.provenance import stamp_mismatch, warn_if_other_model


def summarise_suite(name: str, results: list[FlightResult]) -> dict[str, Any]:
    """Suite numbers of one entry (see the module docstring)."""
    m = [r.metrics for r in results]
    e_bar = np.array([x["E_bar_ft"] for x in m])
    e_max = np.array([x["E_max_ft"] for x in m])
    crashed = sum(bool(x["crashed"]) for x in m)
    departed = sum(bool(x["departed"]) for x in m)
    out: dict[str, Any] = {
        "status": "ok",
        "n_cases": len(m),
        "n_failed": crashed + departed,
        "n_crashed": crashed,
        "n_departed": departed,
        "E_max_ft": float(e_max.max()),
        "E_bar_ft": float(e_bar.mean()),
    }
    if name == "monte_carlo":
        out.update(
            E_bar_p95_ft=float(np.percentile(e_bar, 95)),
            E_bar_worst_ft=float(e_bar.max()),
            E_max_mean_ft=float(e_max.mean()),
            crash_rate=(crashed + departed) / len(m),
        )
    if name == "challenge":
        out["n_within_limits"] = sum(bool(x["within_challenge_limits"]) for x in m)
        out["max_mach_error"] = float(max(x["max_mach_error"] for x in m))
    out["cases"] = [
        {
            "case": r.case,
            **{k: r.metrics[k] for k in ("E_max_ft", "E_bar_ft", "max_mach_error")},
            "within_challenge_limits": bool(r.metrics["within_challenge_limits"]),
            "outcome": "finished" if not r.failed else r.metrics["reason"],
            "time_flown_s": r.metrics["time_flown_s"],
            "duration_s": r.metrics["duration_s"],
        }
        for r in results
    ]
    return out


def _suite_key(s: dict[str, Any]) -> tuple[float, float, float]:
    return (s["n_failed"], s["E_bar_ft"], s["E_max_ft"])


def rank(entries: list[dict[str, Any]], suites: tuple[str, ...]) -> dict[str, list[str]]:
    """Per-suite and overall rankings (entry names, best first). Within a suite an entry with more
    failed flights ranks below one with fewer, whatever their errors; overall, entries are ordered
    by their mean per-suite rank (a suite it cannot fly counts as one place below the last), then
    by their total failed flights."""
    ranking: dict[str, list[str]] = {}
    for suite_name in suites:
        ok = [e for e in entries if e["suites"][suite_name]["status"] == "ok"]
        ordered = sorted(ok, key=lambda e: (_suite_key(e["suites"][suite_name]), e["name"]))
        ranking[suite_name] = [e["name"] for e in ordered]

    mean_rank = mean_suite_ranks(ranking, entries, suites)

    def overall(e: dict[str, Any]) -> tuple[float, int, str]:
        s = e["suites"]
        failed = sum(s[k]["n_failed"] for k in suites if s[k]["status"] == "ok")
        return (mean_rank[e["name"]], failed, e["name"])

    ranking["overall"] = [e["name"] for e in sorted(entries, key=overall)]
    return ranking


def mean_suite_ranks(
    ranking: dict[str, list[str]], entries: list[dict[str, Any]], suites: tuple[str, ...]
) -> dict[str, float]:
    """Each entry's mean rank over ``suites`` (a suite it cannot fly counts one below the last)."""
    out: dict[str, float] = {}
    for e in entries:
        ranks = [
            ranking[k].index(e["name"]) + 1 if e["name"] in ranking[k] else len(ranking[k]) + 1
            for k in suites
        ]
        out[e["name"]] = float(np.mean(ranks)) if ranks else math.inf
    return out


def headline(result: dict[str, Any]) -> dict[str, Any]:
    """The best learned entry (best overall rank) against the reference entry, suite by suite:
    ``ratio = E_bar(learned) / E_bar(reference)`` (below 1: the learned agent tracks better); when
    the entry is one seed of a group, also the ratio of the group's mean E_bar over its seeds."""
    by_name = {e["name"]: e for e in result["entries"]}
    ref = by_name.get(result["config"]["reference_entry"])
    learned = [n for n in result["ranking"]["overall"] if by_name[n]["kind"] == "learned"]
    if ref is None or not learned:
        return {}
    best = by_name[learned[0]]
    rows: dict[str, dict[str, Any] | None] = {}
    for suite_name in result["config"]["suites"]:
        a, b = best["suites"][suite_name], ref["suites"][suite_name]
        if a["status"] != "ok" or b["status"] != "ok":
            rows[suite_name] = None
            continue
        rows[suite_name] = {
            "learned_E_bar_ft": a["E_bar_ft"],
            "reference_E_bar_ft": b["E_bar_ft"],
            "ratio": a["E_bar_ft"] / b["E_bar_ft"] if b["E_bar_ft"] > 0 else None,
            "learned_failed": a["n_failed"],
            "reference_failed": b["n_failed"],
        }
    out: dict[str, Any] = {"learned": best["name"], "reference": ref["name"], "suites": rows}
    group = [e for e in result["entries"] if best.get("group") and e.get("group") == best["group"]]
    if len(group) > 1:
        out["group"] = best["group"]
        out["group_members"] = [e["name"] for e in group]
        for suite_name, row in rows.items():
            vals = [e["suites"][suite_name] for e in group]
            if row is None or any(v["status"] != "ok" for v in vals):
                continue
            mean = float(np.mean([v["E_bar_ft"] for v in vals]))
            ref_e = row["reference_E_bar_ft"]
            row["group_mean_E_bar_ft"] = mean
            row["group_mean_ratio"] = mean / ref_e if ref_e > 0 else None
            row["group_failed"] = int(sum(v["n_failed"] for v in vals))
    return out


def seed_groups(result: dict[str, Any]) -> dict[str, Any]:
    """Mean and spread (sample std, min, max) of per-suite E_bar over the seeds of each pretrained
    group that has more than one seed."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for e in result["entries"]:
        if e.get("group"):
            groups.setdefault(e["group"], []).append(e)
    out = {}
    for group, members in sorted(groups.items()):
        if len(members) < 2:
            continue
        rows: dict[str, dict[str, float] | None] = {}
        for suite_name in result["config"]["suites"]:
            vals = [m["suites"][suite_name] for m in members]
            if any(v["status"] != "ok" for v in vals):
                rows[suite_name] = None
                continue
            e_bar = np.array([v["E_bar_ft"] for v in vals])
            rows[suite_name] = {
                "E_bar_mean_ft": float(e_bar.mean()),
                "E_bar_std_ft": float(e_bar.std(ddof=1)),
                "E_bar_min_ft": float(e_bar.min()),
                "E_bar_max_ft": float(e_bar.max()),
                "n_failed_total": int(sum(v["n_failed"] for v in vals)),
            }
        out[group] = {"members": [m["name"] for m in members], "suites": rows}
    return out


def _agent_metadata(spec: str) -> dict[str, Any] | None:
    """A learned entry's metadata (shipped, or the JSON beside a ``.zip``), ``None`` if none."""
    meta = pretrained_info(spec)
    if meta is None and spec.endswith(".zip"):
        try:
            meta = read_metadata(Path(spec))
        except (OSError, ValueError):
            meta = None  # its flights say what is wrong with it
    return meta


def entry_info(spec: str) -> dict[str, Any]:
    """Name, kind (scripted, learned, user) and, for a pretrained agent, its group and algorithm
    (and ``warm_start``: env id -> the expert its agent was warm-started from, if any);
    for a learned one from other airframe tables (or another version), that note, under
    ``other_model``, also given as an ``OtherModelWarning``."""
    info: dict[str, Any] = {"name": spec, "kind": "user", "group": None}
    if spec in SCRIPTED_ENTRIES:
        info["kind"] = "scripted"
        if spec in PRIVILEGED_ENTRIES:
            info["privileged"] = PRIVILEGED_ENTRIES[spec]
        return info
    meta = _agent_metadata(spec)
    if pretrained_info(spec) is not None and meta is not None:
        info.update(kind="learned", group=meta.get("group"), algo=meta.get("algo"))
        info["trained_on"] = meta.get("env_ids") or meta.get("env_id")
        experts = meta.get("warm_start_expert") or {}
        if not experts and meta.get("warm_start"):
            experts = {meta.get("env_id"): expert_label(meta["warm_start"])}
        if experts:
            info["warm_start"] = experts
    elif spec.endswith(".zip"):
        info["kind"] = "learned"
    elif spec in POLICIES:
        info["kind"] = "scripted"
    if meta is not None:
        what = agent_label(meta.get("path", spec))  # as loading it says (one line, once)
        note = stamp_mismatch(meta, what)
        if note is not None:
            info["other_model"] = note
            warn_if_other_model(meta, what)
    return info


def compute_times(flights: dict[str, dict[str, list[FlightResult]]]) -> dict[str, Any]:
    """Per entry: its ``predict`` time per control step (ms, a mean over all its flights weighted
    by their steps), the 99th percentile of single steps' times (ms; see
    ``FlightResult.step_times_s``) and the control steps it was measured on."""
    out: dict[str, Any] = {}
    for spec, suites in flights.items():
        rows = [r for results in suites.values() for r in results]
        n = sum(r.steps for r in rows)
        if n:
            ms = 1e3 * sum(r.policy_s_per_step * r.steps for r in rows) / n
            out[spec] = {"policy_ms_per_step": ms, "control_steps": n}
            samples = [r.step_times_s for r in rows if len(r.step_times_s)]
            if samples:
                out[spec]["policy_ms_p99"] = 1e3 * float(np.percentile(np.concatenate(samples), 99))
    return out
