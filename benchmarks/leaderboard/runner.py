"""The leaderboard: every policy, scripted or learned, flown through the same suites and judged by
the paper's metrics.

Suites (:mod:`lucontrol_env.tasks.suites`): ``table1`` and ``table2`` (the paper's initial-state
perturbations on the minimum-time climb), ``robustness`` (wind of Eq. 32, aero +-30 %),
``challenge`` (the three Eq. 37 tasks) and ``monte_carlo`` (``mc_n`` random combined perturbations
drawn with ``seed``). Per flight: E_max = max |h - h_ref|, E_bar = (1/t_f) integral |h - h_ref| dt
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

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

SUITE_ORDER: tuple[str, ...] = (
    "table1", "table2", "robustness", "challenge", "point_to_point", "monte_carlo",
)  # fmt: skip
SUITE_TITLES = {
    "table1": "Table 1 perturbations",
    "table2": "Table 2 perturbations",
    "robustness": "Robustness (wind, aero +-30 %)",
    "challenge": "Challenge tasks",
    "point_to_point": "Point-to-point suite",
    "monte_carlo": "Monte-Carlo",
}
SCRIPTED_ENTRIES: tuple[str, ...] = (
    "lu1", "lu2", "lu3", "lu3-qp", "lu3-gamma", "nmpc", "open-loop",
)  # fmt: skip
DEFAULT_CONTROL_DT_S = 0.02
CHUNK_SIZE = 25
HISTORY_POINTS = 400


@dataclass(frozen=True)
class LeaderboardConfig:
    """What to score.

    Attributes:
        entries: Policy specs (registered names, ``module:object``, ``.zip`` paths).
        suites: Suite names among :data:`SUITE_ORDER`.
        mc_n: Number of Monte-Carlo cases.
        seed: Seed of the Monte-Carlo draw (flights themselves are deterministic).
        workers: Processes (1 flies in this process).
        max_cases: Fly only the first ``max_cases`` cases of every suite (quick runs, tests).
        reference_entry: The entry learned agents are compared with in the headline.
    """

    entries: tuple[str, ...]
    suites: tuple[str, ...] = SUITE_ORDER
    mc_n: int = 100
    seed: int = 0
    workers: int = 2
    max_cases: int | None = None
    reference_entry: str = "lu3"

    def __post_init__(self) -> None:
        unknown = [s for s in self.suites if s not in SUITE_ORDER]
        if unknown:
            raise ValueError(f"unknown suites {unknown}; allowed: {', '.join(SUITE_ORDER)}")
        if self.mc_n < 0:
            raise ValueError(f"mc_n must be >= 0; got {self.mc_n}")
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1; got {self.workers}")
        if not self.entries:
            raise ValueError("no entries to score")
        if len(set(self.entries)) != len(self.entries):
            raise ValueError(f"duplicate entries in {list(self.entries)}")


def default_entries() -> list[str]:
    """The scripted controllers and every shipped pretrained agent (not the aliases)."""
    names = list(SCRIPTED_ENTRIES)
    try:
        from baselines.pretrained import pretrained_names

        names += pretrained_names()
    except ImportError:
        pass
    return names


def suite_cases(cfg: LeaderboardConfig) -> dict[str, list[Any]]:
    """The :class:`lucontrol_env.tasks.suites.Case` list of every configured suite."""
    from lucontrol_env.tasks.suites import monte_carlo, suite

    out: dict[str, list[Any]] = {}
    for name in cfg.suites:
        if name == "point_to_point":
            from lucontrol_env.tasks.point_to_point_suite import point_to_point_cases

            cases = point_to_point_cases()
        else:
            cases = monte_carlo(cfg.mc_n, cfg.seed) if name == "monte_carlo" else list(suite(name))
        out[name] = cases[: cfg.max_cases] if cfg.max_cases is not None else cases
    return out


# ---------------------------------------------------------------------------------------- workers
@dataclass
class FlightResult:
    """One flight's metrics and (downsampled) altitude-error history."""

    case: str
    metrics: dict[str, Any]
    time_s: np.ndarray = field(repr=False)
    altitude_error_ft: np.ndarray = field(repr=False)
    #: Control steps flown, and the chunk's ``predict`` time per flight-step (s); see the module
    #: docstring.
    steps: int = 0
    policy_s_per_step: float = 0.0

    @property
    def failed(self) -> bool:
        """Crashed or departed."""
        return bool(self.metrics["crashed"] or self.metrics["departed"])


def _worker_init() -> None:
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass


def _make_env(env_id: str, control_dt_s: float, env_args: dict[str, Any] | None = None) -> Any:
    import gymnasium as gym

    import lucontrol_env  # noqa: F401 - registers the ids

    return gym.make(env_id, control_dt_s=control_dt_s, **dict(env_args or {})).unwrapped


def resolve_entry(
    spec: str, env_id: str, env_args: dict[str, Any] | None = None
) -> tuple[Any, Any, float]:
    """Build ``(policy, env, control_dt_s)`` for one entry on one env id: the env at the policy's
    control interval (``policy.control_dt_s`` if set, else the default) and the policy for it.

    Raises:
        ValueError: The spec names nothing, or the policy cannot fly this env (e.g. open-loop on
            a reference without stored controls).
    """
    from baselines.registry import make_policy

    env = _make_env(env_id, DEFAULT_CONTROL_DT_S, env_args)
    policy = make_policy(spec, env_id, env)
    dt = getattr(policy, "control_dt_s", None)
    dt = float(dt) if dt else DEFAULT_CONTROL_DT_S
    if not math.isclose(dt, env.control_dt_s):
        env = _make_env(env_id, dt, env_args)
        policy = make_policy(spec, env_id, env)
    return policy, env, dt


def _history_row(env: Any) -> tuple[float, float]:
    from lucontrol_env.model.state import IH

    t = env.time_s
    return t, float(env.state[IH] - env.reference.at(t)[0][IH])


def fly_cases(spec: str, env_id: str, cases: list[Any]) -> tuple[float, list[FlightResult]]:
    """Fly ``cases`` (all of ``env_id``) with one entry, in lockstep with batched predictions
    (falling back to one flight at a time if the policy does not take a batch).

    Returns:
        ``(control_dt_s, results)`` in the order of ``cases``.
    """
    # Cases of one chunk share their task arguments (point-to-point tasks; see leaderboard_tasks).
    env_args = dict(getattr(cases[0], "env_args", {}) or {}) if cases else {}
    policy, env0, dt = resolve_entry(spec, env_id, env_args)
    try:
        return dt, _fly_lockstep(policy, env0, env_id, dt, cases, env_args=env_args)
    except _NoBatch:
        out = []
        for case in cases:
            policy, env0, dt = resolve_entry(spec, env_id, env_args)
            out += _fly_lockstep(policy, env0, env_id, dt, [case], single=True, env_args=env_args)
        return dt, out


class _NoBatch(Exception):
    pass


def _fly_lockstep(
    policy: Any,
    env0: Any,
    env_id: str,
    dt: float,
    cases: list[Any],
    single: bool = False,
    env_args: dict[str, Any] | None = None,
) -> list[FlightResult]:
    envs = [env0] + [_make_env(env_id, dt, env_args) for _ in cases[1:]]
    n = len(cases)
    obs = np.stack([
        env.reset(seed=0, options=_options(case))[0] for env, case in zip(envs, cases, strict=True)
    ])  # fmt: skip
    stride = max(1, int(np.ceil(envs[0].max_episode_steps / HISTORY_POINTS)))
    hist: list[list[tuple[float, float]]] = [[_history_row(env)] for env in envs]
    metrics: list[dict[str, Any] | None] = [None] * n
    done = np.zeros(n, dtype=bool)
    starts = np.ones(n, dtype=bool)
    state = None
    step = 0
    policy_s = 0.0
    steps = np.zeros(n, dtype=np.int64)
    while not done.all():
        tic = time.perf_counter()
        try:
            if single:
                a, state = policy.predict(obs[0], state=state, episode_start=starts[:1])
                actions = np.asarray(a, dtype=np.float64).reshape(1, 2)
            else:
                a, state = policy.predict(obs, state=state, episode_start=starts)
                actions = np.asarray(a, dtype=np.float64).reshape(n, 2)
        except (ValueError, TypeError, RuntimeError) as exc:
            if single or step > 0:
                raise
            raise _NoBatch from exc
        policy_s += time.perf_counter() - tic
        steps[~done] += 1
        starts[:] = False
        step += 1
        for i, env in enumerate(envs):
            if done[i]:
                continue
            o, _, terminated, truncated, info = env.step(actions[i])
            obs[i] = o
            if step % stride == 0 or terminated or truncated:
                hist[i].append(_history_row(env))
            if terminated or truncated:
                done[i] = True
                metrics[i] = dict(info["episode_metrics"])
    per_step = policy_s / max(1, int(steps.sum()))
    return [
        FlightResult(case.name, m or {}, np.array([h[0] for h in rows]), np.array([h[1] for h in rows]),
                     int(k), per_step)
        for case, m, rows, k in zip(cases, metrics, hist, steps, strict=True)
    ]  # fmt: skip


def _options(case: Any) -> dict[str, Any]:
    return {
        "perturbation": dict(case.perturbation),
        "wind": case.wind,
        "aero_scale": case.aero_scale,
    }


def _task(args: tuple[str, str, str, list[Any]]) -> dict[str, Any]:
    """Process-pool task: fly one chunk; errors become an ``n/a`` reason."""
    spec, suite_name, env_id, cases = args
    try:
        dt, results = fly_cases(spec, env_id, cases)
        return {"ok": True, "control_dt_s": dt, "results": results}
    except Exception as exc:  # noqa: BLE001 - any failure of an entry is reported, not fatal
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        return {"ok": False, "reason": f"{type(exc).__name__}: {first}"}


# ------------------------------------------------------------------------------------ aggregation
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
    position: dict[str, dict[str, int]] = {e["name"]: {} for e in entries}
    for suite_name in suites:
        ok = [e for e in entries if e["suites"][suite_name]["status"] == "ok"]
        ordered = sorted(ok, key=lambda e: (_suite_key(e["suites"][suite_name]), e["name"]))
        ranking[suite_name] = [e["name"] for e in ordered]
        for i, e in enumerate(ordered):
            position[e["name"]][suite_name] = i + 1

    def overall(e: dict[str, Any]) -> tuple[float, int, str]:
        s = e["suites"]
        failed = sum(s[k]["n_failed"] for k in suites if s[k]["status"] == "ok")
        ranks = [position[e["name"]].get(k, len(ranking[k]) + 1) for k in suites]
        return (float(np.mean(ranks)) if ranks else math.inf, failed, e["name"])

    ranking["overall"] = [e["name"] for e in sorted(entries, key=overall)]
    return ranking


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
    rows = {}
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
        rows = {}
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


def _entry_info(spec: str) -> dict[str, Any]:
    info: dict[str, Any] = {"name": spec, "kind": "user", "group": None}
    if spec in SCRIPTED_ENTRIES:
        info["kind"] = "scripted"
        return info
    try:
        from baselines.pretrained import pretrained_info

        meta = pretrained_info(spec)
    except ImportError:
        meta = None
    if meta is not None:
        info.update(kind="learned", group=meta.get("group"), algo=meta.get("algo"))
        info["trained_on"] = meta.get("env_id")
    elif spec.endswith(".zip"):
        info["kind"] = "learned"
    else:
        from baselines.registry import POLICIES

        if spec in POLICIES:
            info["kind"] = "scripted"
    return info


# ---------------------------------------------------------------------------------------- driver
def leaderboard_tasks(
    cfg: LeaderboardConfig, cases: dict[str, list[Any]]
) -> list[tuple[str, str, str, list[Any]]]:
    """The chunks to fly, ``(spec, suite, env_id, cases)``, in the order :func:`assemble` reads:
    entry by entry, suite by suite, env id (and task arguments) by env id, at most
    :data:`CHUNK_SIZE` cases each."""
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
    from tqdm import tqdm

    cases = suite_cases(cfg)
    tasks = leaderboard_tasks(cfg, cases)
    outputs: list[dict[str, Any]] = [None] * len(tasks)  # type: ignore[list-item]
    bar = tqdm(total=sum(len(t[3]) for t in tasks), desc="leaderboard", unit="flight",
               disable=not progress)  # fmt: skip
    if cfg.workers == 1:
        _worker_init()
        for i, t in enumerate(tasks):
            outputs[i] = _task(t)
            bar.update(len(t[3]))
    else:
        from benchmarks.worker_pool import worker_pool

        order = sorted(range(len(tasks)), key=lambda i: -len(tasks[i][3]))
        with worker_pool(cfg.workers, initializer=_worker_init) as pool:
            futures = {pool.submit(_task, tasks[i]): i for i in order}
            from concurrent.futures import as_completed

            for fut in as_completed(futures):
                i = futures[fut]
                outputs[i] = fut.result()
                bar.update(len(tasks[i][3]))
    bar.close()
    return assemble(cfg, cases, tasks, outputs)


def compute_times(flights: dict[str, dict[str, list[FlightResult]]]) -> dict[str, Any]:
    """Per entry: its ``predict`` time per control step (ms, a mean over all its flights weighted
    by their steps) and the control steps it was measured on."""
    out: dict[str, Any] = {}
    for spec, suites in flights.items():
        rows = [r for results in suites.values() for r in results]
        n = sum(r.steps for r in rows)
        if n:
            ms = 1e3 * sum(r.policy_s_per_step * r.steps for r in rows) / n
            out[spec] = {"policy_ms_per_step": ms, "control_steps": n}
    return out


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
        info = _entry_info(spec)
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
    }
    result["ranking"] = rank(entries, cfg.suites)
    result["headline"] = headline(result)
    result["seed_groups"] = seed_groups(result)
    from benchmarks.leaderboard.oracle_scores import oracle_summary

    result["oracle"] = oracle_summary(result)
    result["compute"] = compute_times(flights)
    result["_flights"] = flights
    return result
