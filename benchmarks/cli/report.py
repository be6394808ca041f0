"""``lucontrol report NAME``: the studies behind the README's and docs' numbers.

``airframe`` (the airframe against published data), ``climb-thrust`` (minimum time to climb
against installed thrust), ``oracle-bounds`` (the oracle's bounds of the Challenge and
point-to-point tasks), ``lu3-diagnosis`` (why Lu III moves altitude the wrong way on gentle tasks),
``nmpc-failures`` (the NMPC's failure classes before and after its state constraints),
``nmpc-ground-margin`` (what the NMPC's ground margin costs on Table 2 and buys on the Monte-Carlo study),
``point-to-point-agents`` (agents against the oracle task by task), ``learning-curves`` and ``ray-scaling`` (the Monte-Carlo study on a Ray cluster against the local backend).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from benchmarks import (
    airframe_report,
    climb_thrust,
    learning_curves,
    oracle_bounds,
    point_to_point_agents,
    ray_scaling,
)
from benchmarks.cli._output import refuse_package_path
from benchmarks.leaderboard.config import SUITE_TITLES
from benchmarks.reproduction import lu3_diagnosis, nmpc_failures, nmpc_ground_margin
from lucontrol_env.io import atomic_write_text
from lucontrol_env.tasks.point_to_point_suite import (
    BOUNDS_FILE,
    DEFAULT_SEED,
    DEFAULT_SIZE,
    load_bounds,
)


def _airframe(args: argparse.Namespace) -> int:
    report = airframe_report.build_report()
    if args.out:
        atomic_write_text(args.out, json.dumps(report, indent=2) + "\n")
    print(airframe_report.markdown(report))
    return 0


def _climb_thrust(args: argparse.Namespace) -> int:
    rows = []
    for thrust in args.thrust_lbf:
        row = climb_thrust.climb_time_at_thrust(thrust, args.intervals)
        rows.append(row)
        print(
            f"SLS thrust {row['thrust_sls_lbf']:>9,.0f} lbf  T/W {row['static_thrust_to_weight']:.2f}"
            f"  time to 50,000 ft {row['final_time_s']:6.1f} s  ({row['solver_status']},"
            f" {row['wall_time_s']:.0f} s wall)"
        )
    if args.out:
        atomic_write_text(args.out, json.dumps({"rows": rows}, indent=2) + "\n")
    return 0


def _oracle_bounds(args: argparse.Namespace) -> int:
    if args.out is not None and args.update_shipped_bounds:
        raise ValueError("give --out FILE or --update-shipped-bounds, not both")
    if args.table1_starts and (args.no_challenge or args.update_shipped_bounds):
        raise ValueError(
            "--table1-starts writes the Challenge tasks' start bounds to their own --out FILE; "
            "it takes neither --no-challenge nor --update-shipped-bounds"
        )
    if args.report:
        source = args.out if args.out is not None else str(BOUNDS_FILE)
        atomic_write_text(args.report, oracle_bounds.bounds_markdown(load_bounds(source)))
        return 0
    if args.out is None and not args.update_shipped_bounds:
        raise ValueError(
            "report oracle-bounds needs --out FILE for the bounds it computes (maintainers: "
            f"--update-shipped-bounds rewrites the shipped {BOUNDS_FILE.name})"
        )
    if args.out is not None:
        refuse_package_path(args.out, "--out")
    out = str(BOUNDS_FILE) if args.update_shipped_bounds else args.out
    oracle_bounds.compute_bounds(
        out,
        args.n,
        args.seed,
        args.intervals,
        args.coarse_intervals,
        args.only,
        challenge=not args.no_challenge,
        starts=args.table1_starts,
    )
    return 0


def _lu3_diagnosis(args: argparse.Namespace) -> int:
    steps, flights = lu3_diagnosis.diagnose(include_nmpc=not args.no_nmpc)
    command = "lucontrol report lu3-diagnosis --out " + args.out
    command += " --no-nmpc" if args.no_nmpc else ""
    paths = lu3_diagnosis.write_report(steps, flights, Path(args.out), command)
    sys.stderr.write("wrote " + ", ".join(str(x) for x in paths) + "\n")
    return 0


def _nmpc_failures(args: argparse.Namespace) -> int:
    rows, records = nmpc_failures.diagnose()
    command = "lucontrol report nmpc-failures --out " + args.out
    paths = nmpc_failures.write_report(rows, records, Path(args.out), command)
    sys.stderr.write("wrote " + ", ".join(str(x) for x in paths) + "\n")
    return 0


def _ray_scaling(args: argparse.Namespace) -> int:
    if args.n < 1:
        raise ValueError(f"--n must be a positive integer; got {args.n}")
    if args.address is None:
        out = ray_scaling.measure_local(args.n, args.policy, args.seed)
    else:
        out = ray_scaling.measure_ray(args.n, args.policy, args.seed, args.address, args.shard_size)
    out["load_average_1min"] = round(os.getloadavg()[0], 2)
    print(json.dumps(out))
    return 0


def _learning_curves(args: argparse.Namespace) -> int:
    out = Path(args.out)
    refuse_package_path(str(out), "--out")
    tasks = learning_curves.summarise(args.runs)
    for t in tasks.values():  # as the reports show paths: relative to the repository
        t["models"] = [point_to_point_agents.shown_path(m) for m in t["models"]]
        t["runs"] = [point_to_point_agents.shown_path(r) for r in t["runs"]]
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "learning_curves.json", json.dumps(tasks, indent=1) + "\n")
    learning_curves.plot_curves(tasks, out / "learning_curves.png")
    command = f"lucontrol report learning-curves {' '.join(args.runs)} --out {args.out}"
    atomic_write_text(out / "LEARNING_CURVES.md", learning_curves.markdown(tasks, command))
    for env_id, t in tasks.items():
        bound = t["oracle"]["E_max_ft"] if t["oracle"] else float("nan")
        for name, f in t.get("final", {}).get("cases", {}).items():
            print(
                f"{env_id} {name}: E_max IQM {f['E_max_iqm_ft']:,.1f} ft "
                f"[{f['E_max_ci_ft'][0]:,.1f}, {f['E_max_ci_ft'][1]:,.1f}] over seeds "
                f"{t['seeds']} (oracle {bound:,.1f} ft); Mach error IQM {f['max_mach_error_iqm']:.4f}"
            )
    sys.stderr.write(f"wrote {out / 'learning_curves.json'}, {out / 'learning_curves.png'}\n")
    return 0


def _nmpc_ground_margin(args: argparse.Namespace) -> int:
    out = Path(args.out)
    refuse_package_path(str(out), "--out")
    rows = nmpc_ground_margin.study(tuple(args.suites), max_cases=args.max_cases)
    command = "lucontrol report nmpc-ground-margin --suites " + " ".join(args.suites)
    if args.max_cases is not None:
        command += f" --max-cases {args.max_cases}"
    for path in nmpc_ground_margin.write(rows, out, command):
        sys.stderr.write(f"wrote {path}\n")
    print(nmpc_ground_margin.markdown(rows, command))
    return 0


def _point_to_point_agents(args: argparse.Namespace) -> int:
    out = Path(args.out)
    refuse_package_path(str(out), "--out")
    files = args.bounds or point_to_point_agents.default_bounds_files()
    result = point_to_point_agents.judge(args.entries + args.scripted, files, progress=True)
    command = "lucontrol report point-to-point-agents " + " ".join(args.entries)
    if args.out != "docs/point_to_point_agents":
        command += f" --out {args.out}"
    for path in point_to_point_agents.write(result, out, command):
        sys.stderr.write(f"wrote {path}\n")
    for s in result["suites"]:
        for entry, g in s["groups"].items():
            m = g["median_seed_summary"]
            print(
                f"suite {s['name']} {entry}: median seed {g['median_seed']} close "
                f"{m['n_close']}/{m['n_tasks']}, within the limits {m['n_within_limits']}/"
                f"{m['n_attainable']}; IQM of E_bar* {g['E_bar_star_iqm_ft']:.1f} ft "
                f"[{g['E_bar_star_ci_ft'][0]:.1f}, {g['E_bar_star_ci_ft'][1]:.1f}]"
            )
    return 0


def _first_line(doc: str | None) -> str:
    return (doc or "").strip().splitlines()[0]


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``report`` and its studies."""
    p = sub.add_parser(
        "report", help="the studies behind the README's numbers (airframe, oracle bounds, ...)",
        description=__doc__,
    )  # fmt: skip
    reports = p.add_subparsers(dest="report", required=True, metavar="NAME")

    r = reports.add_parser(
        "airframe", help=_first_line(airframe_report.__doc__), description=airframe_report.__doc__
    )
    r.add_argument("--out", type=Path, default=None, help="JSON file to write")
    r.set_defaults(func=_airframe)

    r = reports.add_parser(
        "climb-thrust", help=_first_line(climb_thrust.__doc__), description=climb_thrust.__doc__
    )
    r.add_argument(
        "--thrust-lbf", type=float, nargs="+", default=list(climb_thrust.DEFAULT_THRUST_LBF),
        help="sea-level-static thrusts of both engines (lbf), one climb each",
    )  # fmt: skip
    r.add_argument("--intervals", type=int, default=80, help="collocation intervals")
    r.add_argument("--out", type=Path, help="JSON file of the rows")
    r.set_defaults(func=_climb_thrust)

    r = reports.add_parser(
        "oracle-bounds", help=_first_line(oracle_bounds.__doc__), description=oracle_bounds.__doc__
    )
    r.add_argument(
        "--out",
        default=None,
        help="the bounds file (JSON) to write (with --report: to read; default the shipped one)",
    )
    r.add_argument(
        "--update-shipped-bounds",
        action="store_true",
        help=f"maintainers: rewrite the shipped {BOUNDS_FILE.name} instead of --out",
    )
    r.add_argument("--n", type=int, default=DEFAULT_SIZE, help="point-to-point tasks")
    r.add_argument("--seed", type=int, default=DEFAULT_SEED, help="seed of the task generator")
    r.add_argument("--intervals", type=int, default=200, help="collocation intervals")
    r.add_argument(
        "--coarse-intervals", type=int, default=40, help="intervals of the first, coarse solve"
    )
    r.add_argument("--only", nargs="+", default=None, metavar="NAME", help="just these tasks")
    r.add_argument(
        "--no-challenge",
        action="store_true",
        help="the point-to-point tasks alone (a suite of another --seed)",
    )
    r.add_argument("--table1-starts", action="store_true",
                   help="the Challenge tasks from each of Table 1's starts, nothing else")  # fmt: skip
    r.add_argument("--report", default=None, metavar="FILE.md",
                   help="only write a Markdown table of the stored bounds (no solving)")  # fmt: skip
    r.set_defaults(func=_oracle_bounds)

    r = reports.add_parser(
        "lu3-diagnosis", help=_first_line(lu3_diagnosis.__doc__), description=lu3_diagnosis.__doc__
    )
    r.add_argument("--out", default="docs", help="folder of the Markdown, JSON and figure")
    r.add_argument("--no-nmpc", action="store_true", help="skip the NMPC flights (slow)")
    r.set_defaults(func=_lu3_diagnosis)

    r = reports.add_parser(
        "nmpc-failures", help=_first_line(nmpc_failures.__doc__),
        description=nmpc_failures.__doc__,
    )  # fmt: skip
    r.add_argument("--out", default="docs", help="folder of the Markdown, JSON and figure")
    r.set_defaults(func=_nmpc_failures)

    r = reports.add_parser(
        "nmpc-ground-margin", help=_first_line(nmpc_ground_margin.__doc__),
        description=nmpc_ground_margin.__doc__,
    )  # fmt: skip
    r.add_argument("--suites", nargs="+", default=list(nmpc_ground_margin.DEFAULT_SUITES),
                   choices=sorted(SUITE_TITLES), help="leaderboard suites to fly")  # fmt: skip
    r.add_argument("--max-cases", type=int, default=None, help="the first N cases of each suite")
    r.add_argument("--out", default="docs/nmpc", help="folder of the JSON and Markdown")
    r.set_defaults(func=_nmpc_ground_margin)

    r = reports.add_parser(
        "point-to-point-agents", help=_first_line(point_to_point_agents.__doc__),
        description=point_to_point_agents.__doc__,
    )  # fmt: skip
    r.add_argument(
        "entries", nargs="+", help="shipped agents, seed groups, model files or policies"
    )
    r.add_argument("--scripted", nargs="*", default=list(point_to_point_agents.DEFAULT_SCRIPTED),
                   help="scripted entries flown beside them")  # fmt: skip
    r.add_argument("--bounds", nargs="+", default=None, metavar="FILE",
                   help="bounds files of the suites (default: the shipped suite and "
                   "docs/point_to_point_agents/oracle_bounds_seed*.json)")  # fmt: skip
    r.add_argument("--out", default="docs/point_to_point_agents", help="folder of the report")
    r.set_defaults(func=_point_to_point_agents)

    r = reports.add_parser(
        "learning-curves", help=_first_line(learning_curves.__doc__),
        description=learning_curves.__doc__,
    )  # fmt: skip
    r.add_argument(
        "runs", nargs="+",
        help="run folders of lucontrol train, shipped agents or their seed groups (by env id)",
    )  # fmt: skip
    r.add_argument("--out", required=True, help="folder of learning_curves.json and .png")
    r.set_defaults(func=_learning_curves)

    r = reports.add_parser(
        "ray-scaling", help=_first_line(ray_scaling.__doc__), description=ray_scaling.__doc__
    )
    r.add_argument("--n", type=int, default=10_000, help="flights")
    r.add_argument("--policy", default="lu3", help="Lu controller")
    r.add_argument("--seed", type=int, default=0, help="seed of the Monte-Carlo draw")
    r.add_argument(
        "--address", default=None, help="Ray cluster HOST:PORT (default: the local backend)"
    )
    r.add_argument("--shard-size", type=int, default=None, help="flights per Ray task")
    r.set_defaults(func=_ray_scaling)
