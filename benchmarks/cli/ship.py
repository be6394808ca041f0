"""``lucontrol ship``: copy a finished training run into the shipped agents, with its evaluation."""

from __future__ import annotations

import argparse
import json

from benchmarks.ship import reevaluate_shipped, ship_family, ship_run


def _ship(args: argparse.Namespace) -> int:
    if args.family:
        if args.run_dir is not None or args.reevaluate:
            raise ValueError("give --family NAME MEMBER ... alone")
        if len(args.family) < 2:
            raise ValueError("--family needs NAME and at least one MEMBER (shipped agents)")
        path = ship_family(args.family[0], args.family[1:], args.group)
        print(path.read_text())
        return 0
    if args.reevaluate:
        if args.run_dir is not None:
            raise ValueError("give either RUN_DIR NAME (ship a run) or --reevaluate NAME, not both")
        out = {name: reevaluate_shipped(name) for name in args.reevaluate}
        print(json.dumps(out, indent=2))
        return 0
    if args.run_dir is None or args.name is None:
        raise ValueError("ship needs RUN_DIR and NAME (or --reevaluate NAME ...)")
    if args.n_mc < 0:
        raise ValueError(f"--n-mc must be a non-negative integer; got {args.n_mc}")
    path = ship_run(args.run_dir, args.name, tuple(args.alias), args.group, args.n_mc)
    print(json.dumps(json.loads(path.with_suffix(".json").read_text())["eval"], indent=2))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``ship``."""
    p = sub.add_parser(
        "ship",
        help="copy a finished training run into baselines/pretrained/ with its metadata and evaluation",
    )
    p.add_argument("run_dir", nargs="?", help="the run folder of a finished `lucontrol train`")
    p.add_argument(
        "name", nargs="?", help="the agent's name (its files are NAME.zip, NAME.json, ...)"
    )
    p.add_argument(
        "--reevaluate",
        nargs="+",
        metavar="NAME",
        default=None,
        help="fly shipped agents again on their evaluation and rewrite only its numbers",
    )
    p.add_argument(
        "--family",
        nargs="+",
        metavar="NAME",
        default=None,
        help="NAME MEMBER ...: one entry flying each task with its own shipped agent",
    )
    p.add_argument("--alias", action="append", default=[], help="another name of the agent")
    p.add_argument("--group", default=None, help="its seed group (e.g. ppo-climb)")
    p.add_argument(
        "--n-mc", type=int, default=10, help="random combined perturbations in its evaluation"
    )
    p.set_defaults(func=_ship)
