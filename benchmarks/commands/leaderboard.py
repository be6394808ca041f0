"""``lucontrol leaderboard [--out DIR] [--json] [--policy SPEC ...] [--mc-n 100] [--seed 0]
[--backend local|ray] [--address ADDR]``."""

from __future__ import annotations

import argparse
import sys
import time


def _leaderboard(args: argparse.Namespace) -> int:
    from benchmarks.commands._backend import check_local
    from benchmarks.leaderboard import LeaderboardConfig, default_entries, run_leaderboard
    from benchmarks.leaderboard_report import markdown, public, write_outputs
    from lucontrol_env.commands._common import print_json

    entries = [] if args.no_defaults else default_entries()
    if args.entries:
        entries = list(args.entries)
    for spec in args.policy:
        if spec not in entries:
            entries.append(spec)
    _check_specs(entries)
    cfg = LeaderboardConfig(
        entries=tuple(entries),
        suites=tuple(args.suites) if args.suites else LeaderboardConfig.__dataclass_fields__[
            "suites"].default,
        mc_n=args.mc_n,
        seed=args.seed,
        workers=args.workers,
        max_cases=args.max_cases,
    )  # fmt: skip
    start = time.perf_counter()
    if args.backend == "ray":
        from benchmarks.distributed import ray_leaderboard

        result = ray_leaderboard(cfg, address=args.address, progress=not args.no_progress)
    else:
        check_local(args)
        result = run_leaderboard(cfg, progress=not args.no_progress)
    paths = write_outputs(result, args.out, figures=not args.no_figures)
    sys.stderr.write(
        f"leaderboard: {len(entries)} entries in {time.perf_counter() - start:.0f} s; wrote "
        f"{len(paths)} files to {args.out}\n"
    )
    if args.json:
        print_json(public(result))
    else:
        print(markdown(result).split("\n## ")[0])
    return 0


def _check_specs(entries: list[str]) -> None:
    """Fail early, in one line, on a spec that names nothing (the flights are in subprocesses)."""
    from pathlib import Path

    from baselines.registry import policy_names

    names = set(policy_names())
    for spec in entries:
        if spec in names:
            continue
        if spec.endswith(".zip"):
            from baselines.sb3_loading import load_sb3_policy

            load_sb3_policy(spec)
            continue
        if ":" in spec and not Path(spec).exists():
            from baselines.registry import make_policy

            make_policy(spec, "LuChallenge1-v0")
            continue
        raise ValueError(
            f"unknown policy {spec!r}; allowed: {', '.join(sorted(names))}, module:object, or a "
            ".zip SB3 model"
        )


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``leaderboard``."""
    from benchmarks.commands._backend import add_backend_arguments
    from benchmarks.leaderboard import SUITE_ORDER

    p = sub.add_parser(
        "leaderboard",
        help="score every policy (Lu I-III, open loop, pretrained agents, yours) on the suites",
        description="Fly every entry through Table 1 and 2 perturbations, robustness, the "
        "Challenge tasks and a seeded Monte-Carlo suite; write LEADERBOARD.md, leaderboard.json "
        "and figures.",
    )
    p.add_argument("--out", default="out/leaderboard", metavar="DIR", help="output directory")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.add_argument(
        "--policy", action="append", default=[], metavar="SPEC",
        help="add an entry: registered name, module:object, or an SB3 .zip (repeatable)",
    )  # fmt: skip
    p.add_argument("--entries", nargs="+", default=None, metavar="SPEC",
                   help="score exactly these entries instead of the default ones")  # fmt: skip
    p.add_argument("--no-defaults", action="store_true", help="only the --policy entries")
    p.add_argument("--suites", nargs="+", choices=SUITE_ORDER, default=None)
    p.add_argument("--mc-n", type=int, default=100, help="Monte-Carlo cases (default 100)")
    p.add_argument("--seed", type=int, default=0, help="seed of the Monte-Carlo draw")
    p.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    p.add_argument("--max-cases", type=int, default=None, help="first N cases of each suite")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_backend_arguments(p)
    p.set_defaults(func=_leaderboard)
