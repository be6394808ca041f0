"""``lucontrol reproduce``: the paper's experiments, with our numbers beside the paper's."""

from __future__ import annotations

import argparse

from benchmarks.cli._output import check_output_dir, output_set
from benchmarks.reproduction.flights import CONTROL_DT_S, MIN_CONTROL_DT_S
from benchmarks.reproduction.run import run_reproduction
from lucontrol_env.io import print_json

#: Most worker processes ``--workers`` accepts.
MAX_WORKERS = 64


def _reproduce(args: argparse.Namespace) -> int:
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise ValueError(f"--workers must be within [1, {MAX_WORKERS}]; got {args.workers}")
    if not MIN_CONTROL_DT_S <= args.control_dt_s <= 0.1:  # also NaN
        raise ValueError(
            f"--control-dt-s: control_dt_s must be in [{MIN_CONTROL_DT_S:g}, 0.1] s (default "
            f"{CONTROL_DT_S:g}); got {args.control_dt_s:g}"
        )
    out = check_output_dir(args.out, "--out", marker="reproduction.json")
    with output_set(out) as tmp:
        data = run_reproduction(
            tmp,
            quick=args.quick,
            workers=args.workers,
            progress=not args.json,
            control_dt_s=args.control_dt_s,
        )
    if args.json:
        print_json({k: v for k, v in data.items() if k not in ("flights", "paper")})
    else:
        subset = "quick subset" if data["quick"] else "full set"
        print(f"wrote {args.out}/REPRODUCTION.md, reproduction.json and {len(data['figures'])} figures "
              f"in {data['wall_time_s']:.0f} s ({subset}, control interval "
              f"{data['control_dt_s']:g} s, {len(data['flights'])} flights)")  # fmt: skip
        for c in data["claims"]:
            verdict = {True: "holds", False: "does not hold", None: "not evaluated"}[c["holds"]]
            print(f"  [{verdict}] {c['claim']}: {c['ours']}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``reproduce``."""
    p = sub.add_parser("reproduce", help="run the paper's experiments and write a report")
    p.add_argument(
        "--out",
        default="reproduction",
        help="output folder, replaced as a whole when the run completes (new, empty, or a "
        "previous reproduction; default ./reproduction)",
    )
    p.add_argument("--quick", action="store_true", help="a small subset (smoke run)")
    p.add_argument("--workers", type=int, default=None, help="processes (default: up to 2 cores)")
    p.add_argument(
        "--control-dt-s",
        type=float,
        default=CONTROL_DT_S,
        help=f"control interval of the main runs, s, in [{MIN_CONTROL_DT_S:g}, 0.1] (default "
        f"{CONTROL_DT_S:g}, 800 Hz; the envs' default is 0.02); every flight is repeated at half "
        "of it",
    )
    p.add_argument("--json", action="store_true", help="print the JSON summary (no progress bar)")
    p.set_defaults(func=_reproduce)
