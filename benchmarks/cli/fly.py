"""``lucontrol fly ENV_ID --policy P``: fly one episode and print its metrics."""

from __future__ import annotations

import argparse
from typing import cast

import gymnasium as gym

import lucontrol_env
from baselines.plotting import plot_flights
from baselines.registry import make_policy
from benchmarks.cli._common import add_scenario_arguments, print_human, scenario_kwargs
from benchmarks.cli._output import check_figure_path
from lucontrol_env.envs.compile_ahead import compile_for_flight
from lucontrol_env.envs.flight_env import LuFlightEnv
from lucontrol_env.envs.rollout import fly
from lucontrol_env.io import print_json


def _base(env: gym.Env) -> LuFlightEnv:
    """The Lu env under ``gym.make``'s wrappers."""
    return cast(LuFlightEnv, env.unwrapped)


def _fly(args: argparse.Namespace) -> int:
    if args.env_id not in lucontrol_env.ENV_IDS:
        raise ValueError(
            f"unknown env {args.env_id!r}; allowed: {', '.join(lucontrol_env.ENV_IDS)}"
        )
    if not 0 <= args.seed < 2**32:
        raise ValueError(f"--seed must be within [0, 2**32); got {args.seed}")
    if args.plot is not None:
        check_figure_path(args.plot, "--plot")
    kwargs = scenario_kwargs(args)
    try:
        env = gym.make(args.env_id, **kwargs)
        policy = make_policy(args.policy, args.env_id, env)
        # A policy flies at its own control interval (an agent at the one it was trained at)
        # unless --control-dt-s says otherwise.
        own_dt = getattr(policy, "control_dt_s", None)
        if "control_dt_s" not in kwargs and own_dt and own_dt != _base(env).control_dt_s:
            env = gym.make(args.env_id, **kwargs, control_dt_s=float(own_dt))
            policy = make_policy(args.policy, args.env_id, env)
    except TypeError as exc:
        raise ValueError(f"bad argument for {args.env_id}: {exc}") from exc
    compile_for_flight(args.env_id, kwargs, env, policy)  # on a fresh cache, in two processes
    record = fly(env, policy, seed=args.seed)
    out = {
        "env_id": args.env_id,
        "policy": args.policy,
        "seed": args.seed,
        "control_dt_s": _base(env).control_dt_s,
        **record.metrics,
    }
    if args.plot:
        base = _base(env)
        offsets = {k: v for k, v in base._episode_perturbation.as_dict().items() if v}
        scenario = (
            f"perturbation {offsets or 'none'}, wind {'paper' if base._episode_wind.kind else 'none'}, "
            f"aero scale {[round(float(v), 3) for v in base._episode_scale]}"
        )
        plot_flights(
            [record], [args.policy], args.plot,
            title=f"{args.env_id}, {args.policy}, control interval {base.control_dt_s:g} s",
            control_limits=(list(base._lower), list(base._upper)), scenario=scenario,
        )  # fmt: skip
        out["plot"] = str(args.plot)
    if args.json:
        print_json(out)
    else:
        print_human(out, width=24)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``fly``."""
    p = sub.add_parser("fly", help="fly one episode with a policy and print its metrics")
    p.add_argument("env_id", help="e.g. LuClimb-v0, LuChallenge1-v0")
    p.add_argument("--policy", required=True, help="policy name, module:object, or SB3 .zip")
    p.add_argument("--seed", type=int, default=0, help="seed of the episode (its randomisation)")
    add_scenario_arguments(p)
    p.add_argument(
        "--plot",
        default=None,
        metavar="FILE",
        help="write an image of the flight (.png, .pdf, .svg)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_fly)
