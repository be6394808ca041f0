"""Learning curves of training runs: the evaluation E_max against environment steps, over seeds.

Each run of ``lucontrol train`` evaluates its deterministic policy every ``--eval-freq`` steps on
``--n-eval-episodes`` episodes of its training family and records every episode's E_max, E_bar and
Mach error in ``eval/metrics.npz`` (:class:`baselines.rl.callbacks.ResumableEvalCallback`). At
each evaluation step common to the runs of one task, the curve is the interquartile mean of
E_max over runs x episodes with its 95 % stratified-bootstrap interval (rliable, as the
leaderboard's seed statistics: :func:`benchmarks.leaderboard.seed_stats.interval_estimates`).
A crashed or departed episode counts with the E_max it reached. The figure draws it against the
oracle's bound for the task (``lucontrol_env/data/oracle_bounds.json``) and the best scripted
entry's E_max on the task from the leaderboard (``docs/leaderboard/leaderboard.json``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.leaderboard.seed_stats import interval_estimates
from lucontrol_env.figures import pyplot
from lucontrol_env.tasks.point_to_point_suite import BOUNDS_FILE

LEADERBOARD_FILE = Path(__file__).resolve().parents[1] / "docs" / "leaderboard" / "leaderboard.json"


def run_metrics(run_dir: str | Path) -> dict[str, Any]:
    """A run's env id, seed and evaluation metrics (``timesteps`` (K,), ``E_max_ft`` (K, episodes),
    ``max_mach_error``, ``crashed``, ``departed``); ValueError if the run has none."""
    run = Path(run_dir)
    path = run / "eval" / "metrics.npz"
    if not path.is_file():
        raise ValueError(f"{run} has no eval/metrics.npz (train with --eval-freq > 0)")
    config = json.loads((run / "config.json").read_text())
    with np.load(path) as saved:
        out = {k: saved[k] for k in saved.files}
    out["env_id"] = config.get("env_id") or config.get("env_ids", ["?"])[0]
    out["seed"] = int(config.get("seed", 0))
    out["run"] = str(run)
    return out


def oracle_bound(env_id: str, bounds_file: str | Path = BOUNDS_FILE) -> dict[str, float] | None:
    """The oracle's E_max and Mach error for a Challenge task's env id, or ``None``."""
    for task in json.loads(Path(bounds_file).read_text())["tasks"]:
        if task["env_id"] == env_id and task.get("kind") == "challenge" and task.get("oracle"):
            o = task["oracle"]
            return {"E_max_ft": float(o["E_max_ft"]), "max_mach_error": float(o["max_mach_error"])}
    return None


def best_scripted(
    task_name: str, leaderboard: str | Path = LEADERBOARD_FILE
) -> dict[str, Any] | None:
    """The scripted entry with the smallest E_max on a Challenge task (``"task 1"``) among the
    flights that finished, with its E_max and Mach error."""
    best: dict[str, Any] | None = None
    for entry in json.loads(Path(leaderboard).read_text())["entries"]:
        if entry["kind"] != "scripted":
            continue
        for case in entry["suites"].get("challenge", {}).get("cases", []):
            if case["case"] == task_name and case["outcome"] == "finished":
                if best is None or case["E_max_ft"] < best["E_max_ft"]:
                    best = {"name": entry["name"], "E_max_ft": float(case["E_max_ft"]),
                            "max_mach_error": float(case["max_mach_error"])}  # fmt: skip
    return best


def curve(runs: list[dict[str, Any]], metric: str = "E_max_ft") -> dict[str, list[float]]:
    """IQM and 95 % interval of ``metric`` over runs x episodes at each evaluation step that every
    run reached."""
    common = sorted(set.intersection(*(set(r["timesteps"].tolist()) for r in runs)))
    out: dict[str, list[float]] = {"timesteps": [], "iqm": [], "low": [], "high": []}
    for t in common:
        rows = [r[metric][r["timesteps"].tolist().index(t)] for r in runs]
        width = min(len(row) for row in rows)
        matrix = np.asarray([row[:width] for row in rows], dtype=np.float64)
        est = interval_estimates({metric: matrix})[metric]
        out["timesteps"].append(float(t))
        out["iqm"].append(est["iqm_ft"])
        out["low"].append(est["ci_low_ft"])
        out["high"].append(est["ci_high_ft"])
    return out


def plot_curves(tasks: dict[str, dict[str, Any]], path: str | Path) -> None:
    """One panel per task: the IQM curve with its band, the oracle's bound and the best scripted
    entry as horizontal lines (log E_max axis)."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(tasks), figsize=(5.2 * len(tasks), 4.0), squeeze=False)
    for ax, (env_id, t) in zip(axes[0], tasks.items(), strict=True):
        c = t["curve"]
        steps = np.asarray(c["timesteps"]) / 1e6
        ax.plot(steps, c["iqm"], color="C0", label=f"{t['label']} IQM ({t['n_runs']} seeds)")
        ax.fill_between(steps, c["low"], c["high"], color="C0", alpha=0.25, label="95 % interval")
        if t.get("oracle"):
            ax.axhline(t["oracle"]["E_max_ft"], color="k", ls="--", label="oracle bound")
        if t.get("best_scripted"):
            b = t["best_scripted"]
            ax.axhline(b["E_max_ft"], color="C3", ls=":", label=f"best scripted ({b['name']})")
        ax.set_yscale("log")
        ax.set_xlabel("environment steps (millions)")
        ax.set_ylabel("evaluation E_max (ft)")
        ax.set_title(env_id)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def summarise(run_dirs: list[str | Path]) -> dict[str, dict[str, Any]]:
    """Per env id: its runs (seeds), the E_max and Mach-error curves, the final evaluation's
    E_max per seed (median over its episodes), the oracle's bound and the best scripted entry."""
    by_env: dict[str, list[dict[str, Any]]] = {}
    for d in run_dirs:
        r = run_metrics(d)
        by_env.setdefault(r["env_id"], []).append(r)
    out: dict[str, dict[str, Any]] = {}
    for env_id, runs in sorted(by_env.items()):
        runs.sort(key=lambda r: r["seed"])
        task = "task " + env_id.removeprefix("LuChallenge").removesuffix("-v0")
        out[env_id] = {
            "label": "PPO",
            "n_runs": len(runs),
            "runs": [r["run"] for r in runs],
            "seeds": [r["seed"] for r in runs],
            "curve": curve(runs),
            "mach_curve": curve(runs, "max_mach_error"),
            "final_E_max_ft_per_seed": [float(np.median(r["E_max_ft"][-1])) for r in runs],
            "final_mach_error_per_seed": [float(np.median(r["max_mach_error"][-1])) for r in runs],
            "oracle": oracle_bound(env_id),
            "best_scripted": best_scripted(task) if env_id.startswith("LuChallenge") else None,
        }
    return out
