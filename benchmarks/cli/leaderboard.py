"""``lucontrol leaderboard [--out DIR] [--json] [--policy SPEC ...] [--mc-n 100] [--seed 0]
[--backend local|ray] [--address ADDR]``."""

from __future__ import annotations

import argparse
import sys
import time

from baselines.registry import make_policy, policy_names
from baselines.sb3_loading import load_sb3_policy
from benchmarks.cli._backend import add_backend_arguments, check_local
from benchmarks.cli._output import check_output_dir, output_set
from benchmarks.distributed import ray_leaderboard
from benchmarks.leaderboard.config import (
    SUITE_ORDER,
    LeaderboardConfig,
    default_entries,
    suite_cases,
)
from benchmarks.leaderboard.report import markdown, public, write_outputs
from benchmarks.leaderboard.runner import run_leaderboard
from lucontrol_env.io import print_json


def _leaderboard(args: argparse.Namespace) -> int:
    _check_numbers(args)
    out = check_output_dir(args.out, "--out", marker="leaderboard.json")
    entries = [] if args.no_defaults else default_entries()
    if args.entries:
        entries = list(args.entries)
    for spec in args.policy:
        if spec not in entries:
            entries.append(spec)
    _check_specs(entries)
    cfg = LeaderboardConfig(
        entries=tuple(entries),
        suites=tuple(args.suites) if args.suites else SUITE_ORDER,
        mc_n=args.mc_n,
        seed=args.seed,
        workers=args.workers,
        max_cases=args.max_cases,
    )  # fmt: skip
    start = time.perf_counter()
    if args.backend == "ray":
        result = ray_leaderboard(cfg, address=args.address, progress=not args.no_progress)
    else:
        check_local(args)
        result = run_leaderboard(cfg, progress=not args.no_progress)
    with output_set(out) as tmp:
        paths = write_outputs(result, tmp, figures=not args.no_figures)
    flown = ", ".join(f"{s} {len(c)}" for s, c in suite_cases(cfg).items())
    sys.stderr.write(
        f"leaderboard: {len(entries)} entries in {time.perf_counter() - start:.0f} s; cases per "
        f"entry: {flown}; wrote {len(paths)} files to {args.out}\n"
    )
    if args.json:
        print_json(public(result))
    else:
        print(markdown(result).split("\n## ")[0])
    return 0


#: Largest ``--mc-n`` (Monte-Carlo cases per entry) and ``--workers`` accepted.
MAX_MC_N = 100_000
MAX_WORKERS = 64


def _check_numbers(args: argparse.Namespace) -> None:
    """The numeric options' ranges, before any work."""
    if not 1 <= args.mc_n <= MAX_MC_N:
        raise ValueError(f"--mc-n must be within [1, {MAX_MC_N:,}]; got {args.mc_n}")
    if args.max_cases is not None and args.max_cases < 1:
        raise ValueError(
            f"--max-cases must be at least 1 (or left out for all); got {args.max_cases}"
        )
    if not 1 <= args.workers <= MAX_WORKERS:
        raise ValueError(f"--workers must be within [1, {MAX_WORKERS}]; got {args.workers}")
    if not 0 <= args.seed < 2**32:
        raise ValueError(f"--seed must be within [0, 2**32); got {args.seed}")


def _check_specs(entries: list[str]) -> None:
    """Fail early, in one line, on a spec that names nothing (the flights are in subprocesses)."""
    from pathlib import Path

    names = set(policy_names())
    for spec in entries:
        if spec in names:
            continue
        if spec.endswith(".zip"):
            load_sb3_policy(spec)
            continue
        if ":" in spec and not Path(spec).exists():
            make_policy(spec, "LuChallenge1-v0")
            continue
        raise ValueError(
            f"unknown policy {spec!r}; allowed: {', '.join(sorted(names))}, module:object, or a "
            ".zip SB3 model"
        )


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``leaderboard``."""
    p = sub.add_parser(
        "leaderboard",
        help="score every policy (Lu I-III, open loop, pretrained agents, yours) on the suites",
        description="Fly every entry through Table 1 and 2 perturbations, robustness, the "
        "Challenge tasks and a seeded Monte-Carlo suite; write LEADERBOARD.md, leaderboard.json "
        "and figures.",
    )
    p.add_argument(
        "--out", default="out/leaderboard", metavar="DIR",
        help="output folder, replaced as a whole when the run completes (new, empty, or a "
        "previous leaderboard)",
    )  # fmt: skip
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.add_argument(
        "--policy", action="append", default=[], metavar="SPEC",
        help="add an entry: registered name, module:object, or an SB3 .zip (repeatable)",
    )  # fmt: skip
    p.add_argument("--entries", nargs="+", default=None, metavar="SPEC",
                   help="score exactly these entries instead of the default ones")  # fmt: skip
    p.add_argument("--no-defaults", action="store_true", help="only the --policy entries")
    p.add_argument(
        "--suites",
        nargs="+",
        choices=SUITE_ORDER,
        default=None,
        help="suites to fly (default: all)",
    )
    p.add_argument("--mc-n", type=int, default=100, help=f"Monte-Carlo cases, in [1, {MAX_MC_N:,}]")
    p.add_argument("--seed", type=int, default=0, help="seed of the Monte-Carlo draw")
    p.add_argument("--workers", type=int, default=2, help=f"processes, in [1, {MAX_WORKERS}]")
    p.add_argument(
        "--max-cases",
        type=int,
        default=None,
        help="fly only the first N >= 1 cases of each suite (quick runs)",
    )
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_backend_arguments(p)
    p.set_defaults(func=_leaderboard)
