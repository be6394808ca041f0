"""Compute and store the oracle's bounds: the Challenge tasks and the point-to-point suite.

    python -m benchmarks.oracle_bounds [--out lucontrol_env/data/oracle_bounds.json]
        [--n 24] [--seed 2026] [--intervals 200] [--coarse-intervals 40] [--only NAME ...]

Every task is solved by :func:`lucontrol_env.trajopt.oracle_replay.run_oracle` (the same as
``lucontrol oracle``; each entry stores its own command line) and the file is rewritten, whole and
atomically, after each task, so an interrupted run keeps every finished task (``complete`` says
whether all are there) and a rerun skips those already computed on the same tables and settings.
The file records the suite generator (seed, size), the tables' hash and this command.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from lucontrol_env.tasks.point_to_point_suite import (
    BOUNDS_FILE,
    DEFAULT_SEED,
    DEFAULT_SIZE,
    POINT_TO_POINT_ENV_ID,
    point_to_point_tasks,
)

CHALLENGE_IDS = ("LuChallenge1-v0", "LuChallenge2-v0", "LuChallenge3-v0")


def task_list(n: int, seed: int, challenge: bool = True) -> list[dict[str, Any]]:
    """``{"name", "kind", "env_id", "env_args"}`` of every task to bound."""
    tasks = []
    if challenge:
        for k, env_id in enumerate(CHALLENGE_IDS, start=1):
            tasks.append(
                {"name": f"task {k}", "kind": "challenge", "env_id": env_id, "env_args": {}}
            )
    for t in point_to_point_tasks(n, seed):
        tasks.append({**t, "env_id": POINT_TO_POINT_ENV_ID})
    return tasks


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
        lines.append(
            f"| {t['name']} | {what} | {o['E_max_ft']:.1f} | {o['optimiser']['E_max_ft']:.1f} | "
            f"{o['E_bar_ft']:.2f} | {o['max_mach_error']:.4f} | "
            f"{'yes' if o['challenge_limits_attainable'] else 'no'} | "
            f"{o['bound_set']['replay']['time_of_largest_error_s']:.2f} | "
            f"{o['replay']['E_max_minus_optimiser_ft']:+.1f} | {o['optimiser']['wall_time_s']:.0f} |"
        )
    return "\n".join(lines) + "\n"


def _command(args: argparse.Namespace) -> str:
    parts = ["python -m benchmarks.oracle_bounds", f"--n {args.n}", f"--seed {args.seed}",
             f"--intervals {args.intervals}", f"--coarse-intervals {args.coarse_intervals}"]  # fmt: skip
    return " ".join(parts)


def main(argv: list[str] | None = None) -> int:
    """Entry point (see the module docstring)."""
    p = argparse.ArgumentParser(prog="python -m benchmarks.oracle_bounds", description=__doc__)
    p.add_argument("--out", default=str(BOUNDS_FILE))
    p.add_argument("--n", type=int, default=DEFAULT_SIZE, help="point-to-point tasks")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED)
    p.add_argument("--intervals", type=int, default=200)
    p.add_argument("--coarse-intervals", type=int, default=40)
    p.add_argument("--only", nargs="+", default=None, metavar="NAME", help="just these tasks")
    p.add_argument("--report", default=None, metavar="FILE.md",
                   help="only write a Markdown table of the stored bounds (no solving)")  # fmt: skip
    args = p.parse_args(argv)
    try:
        if args.report:
            from lucontrol_env.io import atomic_write_text
            from lucontrol_env.tasks.point_to_point_suite import load_bounds

            atomic_write_text(args.report, bounds_markdown(load_bounds(args.out)))
            return 0
        return _run(args)
    except ValueError as exc:
        sys.stderr.write(f"oracle_bounds: error: {str(exc).splitlines()[0]}\n")
        return 2


def _run(args: argparse.Namespace) -> int:
    from benchmarks.cli.oracle import oracle_command
    from benchmarks.cli.trajopt import _stdout_to_stderr
    from lucontrol_env.io import atomic_write_text, to_jsonable
    from lucontrol_env.model.airframe import load_airframe
    from lucontrol_env.trajopt.oracle import OracleSettings
    from lucontrol_env.trajopt.oracle_replay import run_oracle

    if not 1 <= args.n <= 200:
        raise ValueError(f"--n must be within [1, 200]; got {args.n}")
    sha = load_airframe().tables_sha256
    settings = OracleSettings(n_intervals=args.intervals)
    tasks = task_list(args.n, args.seed)
    if args.only:
        unknown = sorted(set(args.only) - {t["name"] for t in tasks})
        if unknown:
            raise ValueError(f"unknown task names {unknown}; allowed: {[t['name'] for t in tasks]}")
    out_path = Path(args.out)
    old: dict[str, Any] = {}
    if out_path.exists():
        try:
            prev = json.loads(out_path.read_text())
        except ValueError:
            prev = {}
        same = prev.get("tables_sha256") == sha and prev.get("command") == _command(args)
        if same:
            old = {t["name"]: t for t in prev.get("tasks", []) if "oracle" in t}
    done: list[dict[str, Any]] = []
    for task in tasks:
        name = task["name"]
        keep = old.get(name)
        if (
            keep is not None
            and keep.get("env_args") == task["env_args"]
            and (not args.only or name not in args.only)
        ):
            done.append(keep)
            continue
        if args.only and name not in args.only:
            continue
        env_args = [f"{k}={v:g}" for k, v in task["env_args"].items()]
        start = time.perf_counter()
        with _stdout_to_stderr():
            result = run_oracle(task["env_id"], dict(task["env_args"]), settings,
                                args.coarse_intervals)  # fmt: skip
        result.pop("_flight", None)
        result["command"] = oracle_command(task["env_id"], env_args, [], args.intervals,
                                           args.coarse_intervals, "0.01")  # fmt: skip
        done.append({**task, "oracle": result})
        sys.stderr.write(
            f"{name}: E_max {result['E_max_ft']:.1f} ft (optimiser {result['optimiser']['E_max_ft']:.1f}),"
            f" Mach error {result['max_mach_error']:.4f}, attainable "
            f"{result['challenge_limits_attainable']}, {time.perf_counter() - start:.0f} s\n"
        )
        doc = {
            "generator": {
                "module": "lucontrol_env.tasks.point_to_point_suite",
                "n": args.n,
                "seed": args.seed,
            },  # fmt: skip
            "tables_sha256": sha,
            "command": _command(args),
            "settings": to_jsonable(settings),
            "complete": False,
            "tasks": done,
        }
        atomic_write_text(out_path, json.dumps(to_jsonable(doc), indent=1) + "\n")
    names = {t["name"] for t in done}
    doc = {
        "generator": {
            "module": "lucontrol_env.tasks.point_to_point_suite",
            "n": args.n,
            "seed": args.seed,
        },
        "tables_sha256": sha,
        "command": _command(args),
        "settings": to_jsonable(settings),
        "complete": all(t["name"] in names for t in tasks),
        "tasks": sorted(done, key=lambda t: [x["name"] for x in tasks].index(t["name"])),
    }
    atomic_write_text(out_path, json.dumps(to_jsonable(doc), indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
