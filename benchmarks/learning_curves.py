"""Learning curves of training runs: the evaluation E_max against environment steps, over seeds.

Each run of ``lucontrol train`` evaluates its deterministic policy every ``--eval-freq`` steps on
``--n-eval-episodes`` episodes of its training family and records every episode's E_max, E_bar and
Mach error in ``eval/metrics.npz`` (``baselines.rl.callbacks.ResumableEvalCallback``). At
each evaluation step common to the runs of one task, the curve is the interquartile mean of
E_max over runs x episodes with its 95 % stratified-bootstrap interval (rliable, as the
leaderboard's seed statistics: ``benchmarks.leaderboard.seed_stats.interval_estimates``).
A crashed or departed episode counts with the E_max it reached. The evaluation episodes are
drawn from the training family (randomised starts, wind, aero scale), so their E_max includes the
initial offsets; the figure draws it against the oracle's bound for the task's nominal start
(``lucontrol_env/data/oracle_bounds.json``) and the best scripted entry's E_max there (from the
leaderboard, ``docs/leaderboard/leaderboard.json``) as reference lines. A point-to-point family
run evaluates on new tasks of the generator, which have no bound: its lines are the IQM over the
suite's 20 tasks of the oracle's E_max and of the best observation-only scripted entry's (a
different draw of the same generator; ``benchmarks.point_to_point_agents`` judges the final
agents task by task).

``final_flights`` flies each run's final model on the task's nominal start, under the paper's
wind, with the aerodynamics scaled by 0.7 and 1.3, and from each of Table 1's start perturbations,
and gives per case the E_max and Mach error of every seed and their IQM with its interval. Each
case is set against its bound: the nominal start's for the nominal, wind and aerodynamic cases,
and for a Table 1 start that start's own (``docs/learning_curves/start_bounds.json``, made by
``lucontrol report oracle-bounds --table1-starts``; a start without one shows none).
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import trim_mean

from baselines.pretrained import group_members, pretrained_info
from benchmarks.leaderboard.flights import fly_cases
from benchmarks.leaderboard.seed_stats import interval_estimates
from lucontrol_env.figures import pyplot
from lucontrol_env.io import atomic_write_bytes
from lucontrol_env.model.airframe import load_airframe
from lucontrol_env.tasks.point_to_point_suite import BOUNDS_FILE, POINT_TO_POINT_ENV_ID
from lucontrol_env.tasks.suites import SUITES, Case

LEADERBOARD_FILE = Path(__file__).resolve().parents[1] / "docs" / "leaderboard" / "leaderboard.json"
START_BOUNDS_FILE = (
    Path(__file__).resolve().parents[1] / "docs" / "learning_curves" / "start_bounds.json"
)


def start_bounds(
    env_id: str, bounds_file: str | Path = START_BOUNDS_FILE
) -> dict[str, dict[str, float]]:
    """Table 1 start name -> ``{"E_max_ft", "max_mach_error"}`` of the oracle of ``env_id``
    from that start (``lucontrol report oracle-bounds --table1-starts``); empty if the file is
    missing or was made on other tables (then no start has a bound)."""
    path = Path(bounds_file)
    if not path.is_file():
        return {}
    doc = json.loads(path.read_text())
    if doc.get("tables_sha256") != load_airframe().tables_sha256:
        return {}
    return {
        t["start"]: {"E_max_ft": t["oracle"]["E_max_ft"],
                     "max_mach_error": t["oracle"]["max_mach_error"]}
        for t in doc.get("tasks", [])
        if t.get("env_id") == env_id and t.get("start") and t.get("oracle")
    }  # fmt: skip


def case_bounds(
    env_id: str, nominal: dict[str, float] | None, starts: dict[str, dict[str, float]]
) -> dict[str, float | None]:
    """Each final case's bound (E_max, ft): a Table 1 start's own where computed (``None`` if
    not), the nominal start's for the others."""
    table1 = {c.name for c in SUITES["table1"]}
    out: dict[str, float | None] = {}
    for case in final_cases(env_id):
        if case.name in table1:
            out[case.name] = starts[case.name]["E_max_ft"] if case.name in starts else None
        else:
            out[case.name] = nominal["E_max_ft"] if nominal else None
    return out


def run_info(source: str | Path) -> dict[str, Any]:
    """Env id, algorithm, seed, model file and metrics file of a training run folder or a shipped
    agent's name (its ``NAME_metrics.npz`` is the run's ``eval/metrics.npz``, shipped with it)."""
    meta = pretrained_info(str(source))
    if meta is not None and "path" in meta:
        model = Path(meta["path"])
        return {
            "env_id": meta["env_id"], "algo": str(meta.get("algo", "?")),
            "seed": int(meta["seed"]), "run": str(source),
            "model": str(model), "metrics": str(model.with_name(model.stem + "_metrics.npz")),
        }  # fmt: skip
    run = Path(source)
    if not (run / "config.json").is_file():
        raise ValueError(f"{source} is neither a training run folder nor a shipped agent")
    config = json.loads((run / "config.json").read_text())
    env_id = config.get("env_id") or config.get("env_ids", ["?"])[0]
    return {
        "env_id": env_id, "algo": str(config.get("algo", "?")),
        "seed": int(config.get("seed", 0)), "run": str(run),
        "model": str(run / "model.zip"), "metrics": str(run / "eval" / "metrics.npz"),
    }  # fmt: skip


def expand_sources(sources: list[str]) -> list[str]:
    """Training run folders and shipped agents, a shipped seed group standing for its members."""
    return [m for s in sources for m in (group_members(s) or [s])]


def run_metrics(source: str | Path) -> dict[str, Any] | None:
    """``run_info`` with the evaluation metrics (``timesteps`` (K,), ``E_max_ft`` (K,
    episodes), ``max_mach_error``, ``crashed``, ``departed``); ``None`` if the run recorded none."""
    info = run_info(source)
    if not Path(info["metrics"]).is_file():
        return None
    with np.load(info["metrics"]) as saved:
        return {**info, **{k: saved[k] for k in saved.files}}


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


def _iqm(values: list[float]) -> float:
    """The interquartile mean (rliable's ``aggregate_iqm`` of one run: the 25 % trimmed mean)."""
    return float(trim_mean(np.asarray(values, dtype=np.float64), 0.25))


def suite_lines(
    leaderboard: str | Path = LEADERBOARD_FILE, bounds_file: str | Path = BOUNDS_FILE
) -> tuple[dict[str, Any] | None, dict[str, Any] | None]:
    """``(oracle, best scripted)`` reference lines of the point-to-point family: the IQM over the
    suite's tasks of the oracle's E_max, and of the E_max of the observation-only scripted entry
    with the smallest such IQM (``None`` where the files hold none)."""
    tasks = [
        t["oracle"] for t in json.loads(Path(bounds_file).read_text())["tasks"]
        if t["env_id"] == POINT_TO_POINT_ENV_ID and t.get("oracle")
    ]  # fmt: skip
    oracle = None
    if tasks:
        oracle = {
            "E_max_ft": _iqm([o["E_max_ft"] for o in tasks]),
            "max_mach_error": _iqm([o["max_mach_error"] for o in tasks]),
            "label": f"oracle, IQM over the suite's {len(tasks)} tasks",
        }
    best: dict[str, Any] | None = None
    for entry in json.loads(Path(leaderboard).read_text())["entries"]:
        suite = entry["suites"].get("point_to_point", {})
        if entry["kind"] != "scripted" or entry.get("privileged") or suite.get("status") != "ok":
            continue
        iqm = _iqm([c["E_max_ft"] for c in suite["cases"]])
        if best is None or iqm < best["E_max_ft"]:
            best = {"name": entry["name"], "E_max_ft": iqm,
                    "max_mach_error": _iqm([c["max_mach_error"] for c in suite["cases"]]),
                    "label": f"best scripted ({entry['name']}), IQM over the suite"}  # fmt: skip
    return oracle, best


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
        if c is None:
            continue
        steps = np.asarray(c["timesteps"]) / 1e6
        ax.plot(
            steps, c["iqm"], color="C0",
            label=f"{t['label']} evaluations, training family (IQM, {t['n_runs']} seeds)",
        )  # fmt: skip
        ax.fill_between(steps, c["low"], c["high"], color="C0", alpha=0.25, label="95 % interval")
        nominal = (t.get("final") or {}).get("cases", {}).get("nominal")
        if nominal:
            iqm, (lo, hi) = nominal["E_max_iqm_ft"], nominal["E_max_ci_ft"]
            ax.errorbar(
                [steps[-1]], [iqm], yerr=[[iqm - lo], [hi - iqm]], fmt="o", color="C2",
                capsize=4, label="final models, nominal start (IQM, 95 %)",
            )  # fmt: skip
        if t.get("oracle"):
            label = t["oracle"].get("label", "oracle bound (nominal)")
            ax.axhline(t["oracle"]["E_max_ft"], color="k", ls="--", label=label)
        if t.get("best_scripted"):
            b = t["best_scripted"]
            label = b.get("label", f"best scripted ({b['name']})")
            ax.axhline(b["E_max_ft"], color="C3", ls=":", label=label)
        ax.set_yscale("log")
        ax.set_xlabel("environment steps (millions)")
        ax.set_ylabel("evaluation E_max (ft)")
        ax.set_title(env_id)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    atomic_write_bytes(path, buf.getvalue())
    plt.close(fig)


def summarise(sources: list[str], fly_final: bool = True) -> dict[str, dict[str, Any]]:
    """Per env id: its runs (seeds), the E_max and Mach-error curves, the final evaluation's
    E_max per seed (median over its episodes), the oracle's bound, the best scripted entry and
    (``fly_final``) ``final_flights``."""
    by_env: dict[str, list[dict[str, Any]]] = {}
    for d in expand_sources(sources):
        info = run_info(d)
        by_env.setdefault(info["env_id"], []).append(info)
    out: dict[str, dict[str, Any]] = {}
    for env_id, infos in sorted(by_env.items()):
        algos = sorted({r["algo"] for r in infos})
        if len(algos) > 1:
            raise ValueError(
                f"{env_id}: runs of {', '.join(algos)} given together; a curve is one algorithm's "
                "seeds, so report each algorithm on its own (with its own --out)"
            )
        infos.sort(key=lambda r: r["seed"])
        with_metrics = [m for m in (run_metrics(r["run"]) for r in infos) if m is not None]
        task = "task " + env_id.removeprefix("LuChallenge").removesuffix("-v0")
        family = env_id == POINT_TO_POINT_ENV_ID
        oracle, best = suite_lines() if family else (oracle_bound(env_id), None)
        if env_id.startswith("LuChallenge"):
            best = best_scripted(task)
        out[env_id] = {
            "label": algos[0].upper(),
            "runs": [r["run"] for r in infos],
            "models": [r["model"] for r in infos],
            "seeds": [r["seed"] for r in infos],
            "n_runs": len(with_metrics),
            "curve_seeds": [r["seed"] for r in with_metrics],
            "curve": curve(with_metrics) if with_metrics else None,
            "mach_curve": curve(with_metrics, "max_mach_error") if with_metrics else None,
            "oracle": oracle,
            "best_scripted": best,
        }
        if fly_final and not family:
            final = final_flights(env_id, out[env_id]["models"])
            for name, bound in case_bounds(env_id, oracle, start_bounds(env_id)).items():
                final["cases"][name]["bound_E_max_ft"] = bound
            out[env_id]["final"] = final
    return out


#: The cases each final model flies: nominal, wind, +-30 % aerodynamics, Table 1's starts.
def final_cases(env_id: str) -> list[Case]:
    """The nominal start of ``env_id``, its robustness cases and Table 1's start perturbations."""
    cases = [
        Case(env_id, "nominal"),
        Case(env_id, "wind (Eq. 32)", wind="paper"),
        Case(env_id, "aero +30 %", aero_scale=1.3),
        Case(env_id, "aero -30 %", aero_scale=0.7),
    ]
    return cases + [Case(env_id, c.name, dict(c.perturbation)) for c in SUITES["table1"]]


def final_flights(env_id: str, models: list[str]) -> dict[str, Any]:
    """Each final model flown on ``final_cases`` (the leaderboard's flying code), with the IQM
    and 95 % interval over the models (seeds) of E_max per case."""
    cases = final_cases(env_id)
    per_run = []
    for model in models:
        _, results = fly_cases(model, env_id, cases)
        per_run.append([r.metrics for r in results])
    out: dict[str, Any] = {"env_id": env_id, "cases": {}}
    for j, case in enumerate(cases):
        rows = [m[j] for m in per_run]
        e_max = np.array([[float(r["E_max_ft"])] for r in rows])
        est = interval_estimates({"E_max_ft": e_max})["E_max_ft"]
        out["cases"][case.name] = {
            "E_max_ft": [float(r["E_max_ft"]) for r in rows],
            "max_mach_error": [float(r["max_mach_error"]) for r in rows],
            "failed": [bool(r["crashed"] or r["departed"]) for r in rows],
            "E_max_iqm_ft": est["iqm_ft"],
            "E_max_ci_ft": [est["ci_low_ft"], est["ci_high_ft"]],
            "max_mach_error_iqm": float(
                interval_estimates(
                    {"m": np.array([[x] for x in (r["max_mach_error"] for r in rows)])}
                )["m"]["iqm_ft"]
            ),
        }
    return out


def markdown(tasks: dict[str, dict[str, Any]], command: str) -> str:
    """The learning-curve report as a Markdown page (the figure beside it)."""
    lines = [
        "# Learned agents: learning curves and final flights",
        "",
        f"Made by `{command}` (`benchmarks/learning_curves.py`). The curves: IQM over seeds x "
        "evaluation episodes of E_max at each evaluation step, with its 95 % stratified-bootstrap "
        "interval (rliable); the evaluation episodes are drawn from the training family "
        "(randomised starts, wind, aero scale), so their E_max includes the initial offsets. The "
        "lines are the oracle's bound and the best scripted entry's E_max on the nominal start; "
        "for the point-to-point family, whose evaluation tasks are new draws without a bound, "
        "the IQM of those over the suite's tasks.",
        "",
        "![learning curves](learning_curves.png)",
    ]
    for env_id, t in tasks.items():
        o = t["oracle"]
        b = t["best_scripted"]
        lines += [
            "",
            f"## {env_id}",
            "",
            f"Seeds {t['seeds']} (curves from seeds {t['curve_seeds']}); "
            + (o.get("label", "oracle bound") if o else "oracle bound")
            + ": E_max "
            + (f"{o['E_max_ft']:,.1f} ft, Mach error {o['max_mach_error']:.4f}" if o else "none")
            + (
                f"; {b.get('label', 'best scripted entry')} `{b['name']}`: E_max "
                f"{b['E_max_ft']:,.1f} ft, Mach error "
                f"{b['max_mach_error']:.4f}"
                if b
                else ""
            )
            + ".",
        ]
        final = t.get("final")
        if not final:
            continue
        lines += [
            "",
            "Each seed's final model flown on the case (deterministic); IQM [95 % interval] over "
            "the seeds. The bound: the oracle's E_max from the nominal start for the nominal, "
            "wind and aerodynamic cases, from the case's own start for Table 1's starts "
            "(`lucontrol report oracle-bounds --table1-starts`; '-' where not computed).",
            "",
            "| case | E_max per seed, ft | E_max IQM [95 %], ft | bound, ft | x bound "
            "| Mach error per seed | failed |",
            "|---|---|---|---|---|---|---|",
        ]
        for name, f in final["cases"].items():
            bound = f.get("bound_E_max_ft")
            shown = f"{bound:,.1f}" if bound else "-"
            ratio = f"{f['E_max_iqm_ft'] / bound:.2f}" if bound else "-"
            lines.append(
                f"| {name} | {', '.join(f'{x:,.1f}' for x in f['E_max_ft'])} | "
                f"{f['E_max_iqm_ft']:,.1f} [{f['E_max_ci_ft'][0]:,.1f}, {f['E_max_ci_ft'][1]:,.1f}] "
                f"| {shown} | {ratio} | {', '.join(f'{x:.4f}' for x in f['max_mach_error'])} | "
                f"{sum(f['failed'])} |"
            )
    return "\n".join(lines) + "\n"
