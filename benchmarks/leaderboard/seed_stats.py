"""Seed statistics of the leaderboard with ``rliable``: interquartile means, 95 % stratified-bootstrap
intervals and performance profiles of E_bar, with crashed flights scored so they never look good.

Score of one flight (ft, lower is better), the *crash-penalised* E_bar:

    E_bar* = (integral_0^t_f |h - h_ref| dt + E_max (T - t_f)) / T = (E_bar t_f + E_max (T - t_f)) / T,

with t_f the time flown and T the reference's duration: a flight that crashes or departs at t_f is
charged its worst error for the rest of the reference, so a short flight that crashed never scores
better than it would have by holding that error to the end. A flight that finished has t_f = T and
E_bar* = E_bar (Eq. 23). The leaderboard's own ranking (fewer failed flights first) is unchanged.

Per entry and suite the runs are the entry's seeds (a pretrained group ``...-s0``, ``-s1``, ... is
one algorithm with several runs; any other entry one run) and the tasks the suite's flights:
``interval_estimates`` gives the IQM over runs x flights (``rliable.metrics.aggregate_iqm``) and
its 95 % interval (``rliable.library.get_interval_estimates``, stratified bootstrap over runs within
each flight, flights resampled too when there is one run). ``rliable`` is in the ``[rl]`` extra;
without it the leaderboard is written without intervals.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

#: Bootstrap resamples of the intervals.
BOOTSTRAP_REPS = 2000
CONFIDENCE = 0.95
_SEED_SUFFIX = re.compile(r"-s\d+$")


def rliable_available() -> bool:
    """Whether ``rliable`` can be imported."""
    try:
        import rliable  # noqa: F401
    except ImportError:
        return False
    return True


def penalised_e_bar(case: dict[str, Any]) -> float:
    """E_bar* of one leaderboard case (see the module docstring), ft."""
    e_bar, e_max = float(case["E_bar_ft"]), float(case["E_max_ft"])
    duration = case.get("duration_s")
    flown = case.get("time_flown_s")
    if case.get("outcome", "finished") == "finished" or not duration or flown is None:
        return e_bar
    flown = min(float(flown), float(duration))
    return (e_bar * flown + e_max * (float(duration) - flown)) / float(duration)


def algorithm_runs(result: dict[str, Any]) -> dict[str, list[str]]:
    """Algorithm name -> its entries (runs): a pretrained group's seeds, else the entry alone."""
    out: dict[str, list[str]] = {}
    for e in result["entries"]:
        key = e.get("group") or e["name"]
        if e.get("group") is None and _SEED_SUFFIX.search(e["name"]):
            key = _SEED_SUFFIX.sub("", e["name"])
        out.setdefault(key, []).append(e["name"])
    return out


def score_matrix(result: dict[str, Any], names: list[str], suite: str) -> np.ndarray | None:
    """E_bar* of ``names`` (runs) on ``suite``'s flights (tasks), shape (runs, flights); ``None`` if
    any run could not fly the suite."""
    by_name = {e["name"]: e for e in result["entries"]}
    rows = []
    for n in names:
        s = by_name[n]["suites"].get(suite)
        if s is None or s.get("status") != "ok" or not s.get("cases"):
            return None
        rows.append([penalised_e_bar(c) for c in s["cases"]])
    if len({len(r) for r in rows}) != 1:
        return None
    return np.asarray(rows, dtype=np.float64)


def interval_estimates(
    scores: dict[str, np.ndarray], reps: int = BOOTSTRAP_REPS, seed: int = 0
) -> dict[str, dict[str, float]]:
    """IQM of each algorithm's (runs, flights) scores and its 95 % stratified-bootstrap interval.

    Each algorithm's bootstrap starts from ``seed``, so its interval depends on its own scores
    alone, not on which other algorithms are scored beside it or in what order.

    Returns:
        ``{algorithm: {"iqm_ft", "ci_low_ft", "ci_high_ft", "runs", "flights"}}``.
    """
    from rliable import library as rly
    from rliable import metrics

    rng_state = np.random.get_state()
    try:
        out: dict[str, dict[str, float]] = {}
        for name, matrix in scores.items():
            np.random.seed(seed)  # rliable draws its bootstrap from NumPy's global generator
            point, interval = rly.get_interval_estimates(
                {name: matrix}, lambda x: np.array([metrics.aggregate_iqm(x)]), reps=reps,
                confidence_interval_size=CONFIDENCE, task_bootstrap=matrix.shape[0] == 1,
            )  # fmt: skip
            out[name] = {
                "iqm_ft": float(point[name][0]),
                "ci_low_ft": float(interval[name][0, 0]),
                "ci_high_ft": float(interval[name][1, 0]),
                "runs": int(matrix.shape[0]),
                "flights": int(matrix.shape[1]),
            }
    finally:
        np.random.set_state(rng_state)
    return out


def seed_statistics(result: dict[str, Any]) -> dict[str, Any] | None:
    """Per suite, the IQM and interval of every algorithm (see the module docstring), or ``None``
    without ``rliable``."""
    if not rliable_available():
        return None
    runs = algorithm_runs(result)
    out: dict[str, Any] = {
        "score": "crash-penalised E_bar (ft)",
        "confidence": CONFIDENCE,
        "bootstrap_reps": BOOTSTRAP_REPS,
        "suites": {},
    }
    for suite in result["config"]["suites"]:
        scores = {}
        for algo, names in runs.items():
            m = score_matrix(result, names, suite)
            if m is not None:
                scores[algo] = m
        out["suites"][suite] = interval_estimates(scores) if scores else {}
    out["runs"] = runs
    return out


def performance_profile_figure(
    result: dict[str, Any], suite: str, algorithms: list[str], ax: Any
) -> bool:
    """Draw on ``ax`` the performance profile of ``algorithms`` on ``suite``: the fraction of
    flights (over runs) with E_bar* <= tau, tau on a log axis, with 95 % stratified-bootstrap
    bands (``rliable.library.create_performance_profile``). False if nothing to draw."""
    from rliable import library as rly

    runs = algorithm_runs(result)
    scores = {}
    for a in algorithms:
        m = score_matrix(result, runs.get(a, []), suite) if a in runs else None
        if m is not None:
            scores[a] = m
    if not scores:
        return False
    all_scores = np.concatenate([m.ravel() for m in scores.values()])
    lo = max(float(np.min(all_scores)), 1e-3)
    hi = max(float(np.max(all_scores)), lo * 10)
    taus = np.logspace(np.log10(lo) - 0.1, np.log10(hi) + 0.1, 80)
    # rliable's profile is the fraction of scores above tau; for an error, at or below is
    # 1 - that, and its interval the mirrored one.
    rng_state = np.random.get_state()
    np.random.seed(0)
    try:
        above, above_ci = rly.create_performance_profile(scores, taus, reps=BOOTSTRAP_REPS // 4)
    finally:
        np.random.set_state(rng_state)
    for a in scores:
        frac = 1.0 - above[a]
        ax.plot(taus, frac, label=a, lw=1.6)
        ax.fill_between(taus, 1.0 - above_ci[a][1], 1.0 - above_ci[a][0], alpha=0.2)
    ax.set_xscale("log")
    ax.set_ylim(0.0, 1.02)
    return True
