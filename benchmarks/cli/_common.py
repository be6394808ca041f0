"""Helpers shared by the subcommands: printed output and scenario options."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from lucontrol_env.io import (
    to_jsonable,
)

#: Smallest control interval (s) the flying commands accept (1 kHz).
MIN_CLI_CONTROL_DT_S = 0.001


def human_number(value: float) -> str:
    """A number for people: four significant digits, no exponent between 1e-3 and 1e6
    (``5.49324036425665`` -> ``5.493``, ``45012.7`` -> ``45013``, ``0.5`` -> ``0.5``,
    ``None``/NaN -> ``-``)."""
    if value is None or not np.isfinite(value):
        return "-"
    v = float(value)
    if v == 0.0:
        return "0"
    if v.is_integer() and abs(v) < 1e15:
        return str(int(v))
    if not 1e-3 <= abs(v) < 1e6:
        return f"{v:.4g}"
    decimals = max(0, 3 - int(np.floor(np.log10(abs(v)))))
    text = f"{v:.{decimals}f}"
    return text.rstrip("0").rstrip(".") if "." in text else text


def human_text(value: Any) -> str:
    """One value of a result, rounded for reading (see ``human_number``)."""
    value = to_jsonable(value)
    if isinstance(value, bool) or value is None:
        return {True: "yes", False: "no", None: "-"}[value]
    if isinstance(value, (int, float)):
        return human_number(value)
    if isinstance(value, list):
        return "[" + ", ".join(human_text(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {human_text(v)}" for k, v in value.items()) + "}"
    return str(value)


def print_human(result: dict[str, Any], width: int = 24) -> None:
    """Print ``key: value`` lines, right-aligned keys, numbers rounded; a nested dict indents."""
    for key, value in result.items():
        value = to_jsonable(value)
        flat = isinstance(value, dict) and all(not isinstance(v, dict) for v in value.values())
        if flat and value:
            print(f"{key:>{width}}:")
            for sub, v in value.items():
                print(f"{sub:>{width + 4}}: {human_text(v)}")
        else:
            print(f"{key:>{width}}: {human_text(value)}")


def add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    """The scenario options every flying command accepts."""
    parser.add_argument(
        "--perturb",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="initial-state offset, repeatable; keys velocity_fps, alpha_deg, theta_deg, q_deg_s, altitude_ft",
    )
    parser.add_argument("--wind", default=None, help="'paper' for Eq. 32's wind (default none)")
    parser.add_argument(
        "--aero-scale", type=float, default=None, help="factor on CL, CD, Cm (e.g. 0.7)"
    )
    parser.add_argument(
        "--control-dt-s",
        type=float,
        default=None,
        help="control interval (s); default: the policy's own (0.02 s for the scripted ones)",
    )
    parser.add_argument(
        "--env-arg",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="extra env argument, repeatable (e.g. h0_ft=20000 for LuPointToPoint-v0)",
    )


def parse_key_values(items: list[str], what: str) -> dict[str, float]:
    """Parse ``KEY=VALUE`` strings into floats, with a clear error."""
    out: dict[str, float] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"{what} must look like KEY=VALUE; got {item!r}")
        key = key.strip()
        if key in out:
            raise ValueError(f"{what} {key} is given twice; give each key once")
        try:
            out[key] = float(value)
        except ValueError as exc:
            raise ValueError(f"{what} {key}: {value!r} is not a number") from exc
    return out


#: Env arguments that have their own option; ``--env-arg`` may not set them (it would be ignored).
_OWN_OPTIONS = {
    "perturbation": "--perturb",
    "wind": "--wind",
    "aero_scale": "--aero-scale",
    "control_dt_s": "--control-dt-s",
}


def scenario_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """Env keyword arguments from the scenario options."""
    kwargs: dict[str, Any] = dict(parse_key_values(args.env_arg, "--env-arg"))
    for key, option in _OWN_OPTIONS.items():
        if key in kwargs:
            raise ValueError(f"--env-arg {key}=... is not used; set it with {option}")
    pert = parse_key_values(args.perturb, "--perturb")
    if pert:
        kwargs["perturbation"] = pert
    if args.wind is not None:
        kwargs["wind"] = args.wind
    if args.aero_scale is not None:
        kwargs["aero_scale"] = args.aero_scale
    if args.control_dt_s is None:  # the command picks the policy's own interval
        return kwargs
    if not MIN_CLI_CONTROL_DT_S <= args.control_dt_s <= 1.0:
        # The env accepts any interval in (0, 1] s; from the command line a tiny one is a typo that
        # would fly millions of steps, so it is refused here.
        raise ValueError(
            f"--control-dt-s must be within [{MIN_CLI_CONTROL_DT_S:g}, 1] s; got {args.control_dt_s:g}"
        )
    kwargs["control_dt_s"] = args.control_dt_s
    return kwargs
