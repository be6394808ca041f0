"""Compute and store the oracle's bounds: the Challenge tasks and the point-to-point suite.

    lucontrol report oracle-bounds (--out FILE | --update-shipped-bounds)
        [--n 24] [--seed 2026] [--intervals 200] [--coarse-intervals 40] [--only NAME ...]
        [--no-challenge | --table1-starts]

Every task is solved by ``benchmarks.oracle_runs.oracle_bound`` (the same as
``lucontrol oracle``; each entry stores its own command line) and the file is rewritten, whole and
atomically, after each task, so an interrupted run keeps every finished task (``complete`` says
whether all are there) and a rerun skips those already computed on the same tables and settings.
The file records the suite generator (seed, size), the tables' hash and this command. With
``--no-challenge`` the file holds the point-to-point tasks alone (a suite drawn with another seed).
With ``--table1-starts`` it holds the three Challenge tasks from each of the paper's Table 1 start
perturbations (``task 1: +5 deg alpha0`` ...), each start's own bound (a +200 ft start already
costs 200 ft), and no point-to-point task.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

from benchmarks.oracle_runs import oracle_bound, oracle_command
from lucontrol_env.io import atomic_write_text, to_jsonable
from lucontrol_env.model.airframe import load_airframe
from lucontrol_env.model.provenance import model_stamp
from lucontrol_env.tasks.catalog import CHALLENGE_IDS
from lucontrol_env.tasks.point_to_point_suite import POINT_TO_POINT_ENV_ID, point_to_point_tasks
from lucontrol_env.tasks.suites import SUITES
from lucontrol_env.trajopt.oracle import OracleSettings

#: The command that makes the bounds file (stored in it, without its options).
PROGRAM = "lucontrol report oracle-bounds"


def task_list(n: int, seed: int, challenge: bool = True) -> list[dict[str, Any]]:
    """``{"name", "kind", "env_id", "env_args"}`` of every task to bound."""
    tasks = []
    if challenge:
        for k, env_id in CHALLENGE_IDS.items():
            tasks.append(
                {"name": f"task {k}", "kind": "challenge", "env_id": env_id, "env_args": {}}
            )
    for t in point_to_point_tasks(n, seed):
        tasks.append({**t, "env_id": POINT_TO_POINT_ENV_ID})
    return tasks


def start_task_list() -> list[dict[str, Any]]:
    """The Challenge tasks from each of Table 1's start perturbations (``--table1-starts``)."""
    return [
        {"name": f"task {k}: {case.name}", "kind": "challenge-start", "env_id": env_id,
         "env_args": {}, "start": case.name, "perturbation": dict(case.perturbation)}
        for k, env_id in CHALLENGE_IDS.items()
        for case in SUITES["table1"]
    ]  # fmt: skip


def _describe(args: dict[str, float]) -> str:
    h0, hf, m0, mf = args["h0_ft"], args["hf_ft"], args["mach0"], args["machf"]
    parts = [
        f"{h0:,.0f} ft" + (f" to {hf:,.0f} ft (tau {args['tau_h_s']:g} s)" if hf != h0 else "")
    ]
    parts.append(f"Mach {m0:g}" + (f" to {mf:g} (tau {args['tau_v_s']:g} s)" if mf != m0 else ""))
    return ", ".join(parts) + f"; {args['duration_s']:g} s"


def bounds_markdown(doc: dict[str, Any]) -> str:
    """A Markdown table of stored bounds (the numbers are the file's, nothing is recomputed)."""
    lines = [
        "# Oracle bounds",
        "",
        f"Made by `{doc['command']}` on tables `{doc['tables_sha256'][:12]}`"
        + ("" if doc.get("complete") else " (incomplete: some tasks missing)")
        + ". E_max, E_bar and the Mach error are the env's metrics of the optimal controls "
        "replayed through the env (with the tracking correction); 'optimiser' is the NLP's own "
        "largest error; 'attainable' says whether the optimiser's flight is within +-50 ft and "
        "+-0.01 Mach; 'bound set at' is when the replay's largest error occurs.",
        "",
        "| task | manoeuvre | E_max, ft | optimiser E_max | E_bar, ft | Mach error | attainable "
        "| bound set at, s | replay - optimiser, ft | solve, s |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for t in doc["tasks"]:
        o = t["oracle"]
        what = _describe(t["env_args"]) if t["env_args"] else "Challenge task (Sec. VI)"
        if t.get("start"):
            what = f"Challenge task (Sec. VI), start {t['start']}"
        lines.append(
            f"| {t['name']} | {what} | {o['E_max_ft']:.1f} | {o['optimiser']['E_max_ft']:.1f} | "
            f"{o['E_bar_ft']:.2f} | {o['max_mach_error']:.4f} | "
            f"{'yes' if o['challenge_limits_attainable'] else 'no'} | "
            f"{o['bound_set']['replay']['time_of_largest_error_s']:.2f} | "
            f"{o['replay']['E_max_minus_optimiser_ft']:+.1f} | {o['optimiser']['wall_time_s']:.0f} |"
        )
    return "\n".join(lines) + "\n"


def bounds_command(
    n: int,
    seed: int,
    intervals: int,
    coarse_intervals: int,
    challenge: bool = True,
    starts: bool = False,
) -> str:
    """The command line stored in the bounds file."""
    if starts:
        return (
            f"{PROGRAM} --table1-starts --intervals {intervals} "
            f"--coarse-intervals {coarse_intervals}"
        )
    return (
        f"{PROGRAM} --n {n} --seed {seed} --intervals {intervals} "
        f"--coarse-intervals {coarse_intervals}" + ("" if challenge else " --no-challenge")
    )


def _options(command: str) -> str:
    """A stored command's options (files written under an earlier program name still match)."""
    return command.partition(" --")[2]


def compute_bounds(
    out: str | Path,
    n: int,
    seed: int,
    intervals: int,
    coarse_intervals: int,
    only: list[str] | None = None,
    challenge: bool = True,
    starts: bool = False,
) -> None:
    """Solve every task (or those named in ``only``; the Challenge tasks too unless
    ``challenge`` is false; with ``starts`` the Challenge tasks from Table 1's starts instead)
    and write the bounds file ``out`` (see the module docstring); tasks already in ``out`` on
    the same tables and settings are kept.

    Raises:
        ValueError: ``n`` outside [1, 200], or an unknown name in ``only``.
    """
    if not 1 <= n <= 200:
        raise ValueError(f"--n must be within [1, 200]; got {n}")
    sha = load_airframe().tables_sha256
    settings = OracleSettings(n_intervals=intervals)
    command = bounds_command(n, seed, intervals, coarse_intervals, challenge, starts)
    tasks = start_task_list() if starts else task_list(n, seed, challenge)
    if only:
        unknown = sorted(set(only) - {t["name"] for t in tasks})
        if unknown:
            raise ValueError(f"unknown task names {unknown}; allowed: {[t['name'] for t in tasks]}")
    out_path = Path(out)
    old: dict[str, Any] = {}
    if out_path.exists():
        try:
            prev = json.loads(out_path.read_text())
        except ValueError:
            prev = {}
        same_settings = _options(prev.get("command", "")) == _options(command)
        if prev.get("tables_sha256") == sha and same_settings:
            old = {t["name"]: t for t in prev.get("tasks", []) if "oracle" in t}
    done: list[dict[str, Any]] = []
    for task in tasks:
        name = task["name"]
        keep = old.get(name)
        if (
            keep is not None
            and keep.get("env_args") == task["env_args"]
            and keep.get("perturbation") == task.get("perturbation")
            and name not in (only or [])
        ):
            done.append(keep)
            continue
        if only and name not in only:
            continue
        env_args = [f"{k}={v:g}" for k, v in task["env_args"].items()]
        perturbation = task.get("perturbation") or {}
        perturb = [f"{k}={v:g}" for k, v in perturbation.items()]
        kwargs = dict(task["env_args"]) | ({"perturbation": perturbation} if perturbation else {})
        start = time.perf_counter()
        result, _ = oracle_bound(
            task["env_id"], kwargs, settings, coarse_intervals,
            oracle_command(task["env_id"], env_args, perturb, intervals, coarse_intervals, "0.01"),
        )  # fmt: skip
        done.append({**task, "oracle": result})
        sys.stderr.write(
            f"{name}: E_max {result['E_max_ft']:.1f} ft (optimiser {result['optimiser']['E_max_ft']:.1f}),"
            f" Mach error {result['max_mach_error']:.4f}, attainable "
            f"{result['challenge_limits_attainable']}, {time.perf_counter() - start:.0f} s\n"
        )
        _write(out_path, n, seed, sha, command, settings, False, done)
    names = {t["name"] for t in done}
    order = [x["name"] for x in tasks]
    _write(out_path, n, seed, sha, command, settings, all(t["name"] in names for t in tasks),
           sorted(done, key=lambda t: order.index(t["name"])))  # fmt: skip


def _write(
    path: Path,
    n: int,
    seed: int,
    sha: str,
    command: str,
    settings: OracleSettings,
    complete: bool,
    tasks: list[dict[str, Any]],
) -> None:
    doc = {
        "generator": {"module": "lucontrol_env.tasks.point_to_point_suite", "n": n, "seed": seed},
        "tables_sha256": sha,
        "lucontrol_version": model_stamp()["lucontrol_version"],
        "command": command,
        "settings": to_jsonable(settings),
        "complete": complete,
        "tasks": tasks,
    }
    atomic_write_text(path, json.dumps(to_jsonable(doc), indent=1) + "\n")
