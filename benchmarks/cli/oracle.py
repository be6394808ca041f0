"""``lucontrol oracle ENV_ID``: the best achievable flight of a task, by optimal control."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import gymnasium as gym

import lucontrol_env
from benchmarks.cli._common import parse_key_values
from benchmarks.cli._output import check_figure_path, check_file_path
from benchmarks.oracle_runs import oracle_bound, oracle_command
from lucontrol_env.io import atomic_write_text, print_json, to_jsonable
from lucontrol_env.trajopt._casadi import require_casadi
from lucontrol_env.trajopt.oracle import OracleSettings
from lucontrol_env.trajopt.oracle_plot import plot_oracle

#: Env arguments the oracle does not take: it optimises the nominal model.
_REFUSED = {
    "perturbation": "give it with --perturb",
    "wind": "the oracle flies the nominal model (no wind)",
    "aero_scale": "the oracle flies the nominal model (aero scale 1)",
    "randomisation": "the oracle flies one fixed start",
}


def oracle_env_kwargs(env_args: list[str], perturb: list[str]) -> dict[str, Any]:
    """``gym.make`` keyword arguments from ``--env-arg`` and ``--perturb`` (ValueError if bad)."""
    kwargs: dict[str, Any] = dict(parse_key_values(env_args, "--env-arg"))
    for key, why in _REFUSED.items():
        if key in kwargs:
            raise ValueError(f"--env-arg {key}=... is not accepted: {why}")
    pert = parse_key_values(perturb, "--perturb")
    if pert:
        kwargs["perturbation"] = pert
    return kwargs


def _oracle(args: argparse.Namespace) -> int:
    if args.env_id not in lucontrol_env.ENV_IDS:
        raise ValueError(
            f"unknown env {args.env_id!r}; allowed: {', '.join(lucontrol_env.ENV_IDS)}"
        )
    if not 4 <= args.intervals <= 5000:
        raise ValueError(f"--intervals must be within [4, 5000]; got {args.intervals}")
    if args.coarse_intervals is not None and not 4 <= args.coarse_intervals <= 5000:
        raise ValueError(
            f"--coarse-intervals must be within [4, 5000]; got {args.coarse_intervals}"
        )
    mach_limit: float | None
    if args.mach_limit.strip().lower() == "none":
        mach_limit = None
    else:
        try:
            mach_limit = float(args.mach_limit)
        except ValueError as exc:
            raise ValueError(
                f"--mach-limit must be a positive number or 'none'; got {args.mach_limit!r}"
            ) from exc
        if not (mach_limit > 0.0 and mach_limit < 1.0):
            raise ValueError(f"--mach-limit must be in (0, 1) or 'none'; got {args.mach_limit!r}")
    if args.out is not None:
        check_file_path(args.out, "--out")
    if args.plot is not None:
        check_figure_path(args.plot, "--plot")
    kwargs = oracle_env_kwargs(args.env_arg, args.perturb)
    require_casadi()
    try:
        gym.make(args.env_id, **kwargs)  # bad task arguments fail here, in one line
    except TypeError as exc:
        raise ValueError(f"bad argument for {args.env_id}: {exc}") from exc
    settings = OracleSettings(n_intervals=args.intervals, mach_limit=mach_limit)
    command = oracle_command(
        args.env_id, args.env_arg, args.perturb, args.intervals, args.coarse_intervals,
        args.mach_limit,
    )  # fmt: skip
    result, flight = oracle_bound(
        args.env_id, kwargs, settings, args.coarse_intervals, command,
        progress=args.progress, log_to_stderr=args.json or not args.progress,
    )  # fmt: skip
    if not result["optimiser"]["success"]:
        sys.stderr.write(
            "lucontrol oracle: warning: IPOPT did not converge in every stage "
            f"({[s['status'] for s in result['optimiser']['stages']]}); the replay is still the "
            "env's flight of the returned controls\n"
        )
    if args.plot:
        plot_oracle(flight["solution"], flight["replay"], args.plot, title=args.env_id)
        result["plot"] = args.plot
    if args.out:
        atomic_write_text(args.out, json.dumps(to_jsonable(result), indent=2) + "\n")
    if args.json:
        print_json(result)
    else:
        for key in ("E_max_ft", "E_bar_ft", "max_mach_error", "challenge_limits_attainable"):
            print(f"{key:>28}: {result[key]}")
        print(f"{'optimiser E_max_ft':>28}: {result['optimiser']['E_max_ft']}")
        print(
            f"{'bound set at (s)':>28}: {result['bound_set']['replay']['time_of_largest_error_s']}"
        )
        print(f"{'optimiser wall time (s)':>28}: {result['optimiser']['wall_time_s']:.1f}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``oracle``."""
    p = sub.add_parser(
        "oracle",
        help="best achievable flight of a task (optimal control, replayed through the env)",
        description="Minimise the largest altitude error subject to the Mach error limit, then "
        "the mean altitude error, over the whole task, on the nominal model; replay the optimal "
        "controls through the env and report the env's metrics as the task's bound.",
    )
    p.add_argument("env_id", help="e.g. LuChallenge1-v0, LuPointToPoint-v0")
    p.add_argument("--env-arg", action="append", default=[], metavar="KEY=VALUE",
                   help="env argument, repeatable (e.g. h0_ft=20000 for LuPointToPoint-v0)")  # fmt: skip
    p.add_argument("--perturb", action="append", default=[], metavar="KEY=VALUE",
                   help="initial-state offset, repeatable; keys velocity_fps, alpha_deg, "
                   "theta_deg, q_deg_s, altitude_ft")  # fmt: skip
    p.add_argument("--intervals", type=int, default=300, help="collocation intervals (default 300)")
    p.add_argument("--coarse-intervals", type=int, default=60,
                   help="intervals of the first, coarse solve (default 60)")  # fmt: skip
    p.add_argument(
        "--mach-limit", default="0.01", help="Mach error limit, or 'none' (default 0.01)"
    )
    p.add_argument("--out", default=None, metavar="FILE", help="also write the JSON to FILE")
    p.add_argument("--plot", default=None, metavar="FILE", help="PNG of the optimal flight")
    p.add_argument(
        "--progress", action="store_true", help="show IPOPT's log (on stderr with --json)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_oracle)
