"""``lucontrol trajopt``: regenerate the minimum-time-climb reference, or solve Bryson's F-4 check."""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.cli._common import print_human
from benchmarks.cli._output import check_figure_path, check_file_path
from benchmarks.oracle_runs import stdout_to_stderr
from lucontrol_env.figures import pyplot as _pyplot
from lucontrol_env.io import atomic_write_bytes, print_json
from lucontrol_env.model.airframe import load_airframe
from lucontrol_env.model.atmosphere import speed_of_sound_fps
from lucontrol_env.model.energy_state import energy_climb_estimate, energy_height_ft
from lucontrol_env.model.state import IH, IV
from lucontrol_env.tasks.climb_data import (
    CLIMB_FILE,
    build_climb_reference,
    save_climb_reference,
)
from lucontrol_env.trajopt import solve_bryson_f4
from lucontrol_env.trajopt.climb import solve_min_time_climb

_DEG = 180.0 / np.pi


def climb_summary(reference: Any, airframe: Any, throttle_bound_deg: float) -> dict[str, Any]:
    """Final time, Mach and altitude at key points, and the time spent on each control limit."""
    t = reference.time_s
    x, u = reference.state, reference.control
    mach = x[:, IV] / np.array([speed_of_sound_fps(h) for h in x[:, IH]])
    dt = reference.dt_s
    key = {}
    for frac in (0.0, 0.25, 0.5, 0.75, 1.0):
        k = int(round(frac * (len(t) - 1)))
        key[f"{int(frac * 100)}%"] = {
            "time_s": round(float(t[k]), 3),
            "altitude_ft": round(float(x[k, IH]), 1),
            "mach": round(float(mach[k]), 3),
        }
    supersonic = np.nonzero(mach >= 1.0)[0]
    tol_deg = 0.05
    return {
        "final_time_s": reference.duration_s,
        "final_altitude_ft": float(x[-1, IH]),
        "final_mach": float(mach[-1]),
        "max_mach": float(mach.max()),
        "altitude_at_mach_1_ft": float(x[supersonic[0], IH]) if supersonic.size else None,
        "key_points": key,
        "time_on_limit_s": {
            "throttle_at_reference_bound": float(
                np.sum(u[:-1, 1] >= throttle_bound_deg - tol_deg) * dt
            ),
            "throttle_at_full_afterburner": float(
                np.sum(u[:-1, 1] >= airframe.throttle_max_deg - tol_deg) * dt
            ),
            "throttle_at_idle": float(
                np.sum(u[:-1, 1] <= airframe.throttle_min_deg + tol_deg) * dt
            ),
            "stabilator_at_min": float(
                np.sum(u[:-1, 0] * _DEG <= airframe.stabilator_min_deg + tol_deg) * dt
            ),
            "stabilator_at_max": float(
                np.sum(u[:-1, 0] * _DEG >= airframe.stabilator_max_deg - tol_deg) * dt
            ),
        },
        "throttle_mean_deg": float(u[:-1, 1].mean()),
    }


def energy_state_check(reference: Any, airframe: Any, throttle_deg: float) -> dict[str, Any]:
    """The energy-state (Rutowski) time between the climb's first and last energy heights.

    The optimal climb flies the same tables at the same throttle bound, so it may not be faster
    than this estimate (``lucontrol_env.model.energy_state``).
    """
    x = reference.state
    e0 = float(energy_height_ft(x[0, IH], x[0, IV]))
    ef = float(energy_height_ft(x[-1, IH], x[-1, IV]))
    est = energy_climb_estimate(airframe, e0, ef, throttle_deg)
    return {
        "time_s": round(est.time_s, 2),
        "initial_energy_ft": round(e0, 1),
        "final_energy_ft": round(ef, 1),
        "throttle_deg": throttle_deg,
        "climb_not_faster": bool(reference.duration_s >= est.time_s),
        "climb_over_estimate": round(reference.duration_s / est.time_s, 3),
        "max_ps_path": [
            {
                "energy_ft": round(float(e)),
                "altitude_ft": round(float(h)),
                "mach": round(float(m), 2),
            }
            for e, h, m in zip(
                est.energy_ft[::50], est.altitude_ft[::50], est.mach[::50], strict=True
            )
        ],
    }


def plot_climb(reference: Any, path: str) -> None:
    """Altitude against Mach, and the control histories."""
    plt = _pyplot()
    x, u, t = reference.state, reference.control, reference.time_s
    mach = x[:, IV] / np.array([speed_of_sound_fps(h) for h in x[:, IH]])
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    axes[0].plot(mach, x[:, IH], lw=1.5)
    axes[0].set_xlabel("Mach")
    axes[0].set_ylabel("altitude, ft")
    axes[0].set_title("minimum-time climb path")
    axes[1].plot(t, u[:, 0] * _DEG, lw=1.2)
    axes[1].set_xlabel("time, s")
    axes[1].set_ylabel("stabilator, deg")
    axes[2].plot(t, u[:, 1], lw=1.2)
    axes[2].set_xlabel("time, s")
    axes[2].set_ylabel("throttle, deg")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format=Path(path).suffix.lstrip(".").lower() or "png", dpi=110)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


#: Collocation intervals ``--intervals`` accepts.
INTERVALS_RANGE = (10, 1000)


def _check_arguments(args: argparse.Namespace) -> None:
    """Every option's range and the output files, before the optimiser runs."""
    if args.problem == "climb":
        if not (5000.0 <= args.target_altitude_ft <= 55000.0):  # also NaN
            raise ValueError(
                f"--target-altitude-ft must be within [5000, 55000]; got {args.target_altitude_ft:g}"
            )
        af = load_airframe()
        if not af.throttle_min_deg < args.throttle_max_deg <= af.throttle_max_deg:
            raise ValueError(
                f"--throttle-max-deg must be within ({af.throttle_min_deg:g}, "
                f"{af.throttle_max_deg:g}] (idle to full afterburner); got {args.throttle_max_deg:g}"
            )
        lo, hi = INTERVALS_RANGE
        if not lo <= args.intervals <= hi:
            raise ValueError(f"--intervals must be within [{lo}, {hi}]; got {args.intervals}")
    if args.plot is not None:
        check_figure_path(args.plot, "--plot")
    if args.problem == "climb":
        check_reference_output(args)


def check_reference_output(args: argparse.Namespace) -> None:
    """Where the climb reference goes: ``--out FILE`` (outside the installed package), or the
    shipped reference with the maintainer flag ``--update-shipped-reference``; never by default.

    Raises:
        ValueError: Neither or both given (one line: what to give).
    """
    if args.out is None and not args.update_shipped_reference:
        raise ValueError(
            "trajopt --problem climb needs --out FILE for the new reference (maintainers: "
            f"--update-shipped-reference rewrites the shipped {CLIMB_FILE.name} and its manifest)"
        )
    if args.out is not None and args.update_shipped_reference:
        raise ValueError("give --out FILE or --update-shipped-reference, not both")
    if args.out is not None:
        check_file_path(args.out, "--out")


def _trajopt(args: argparse.Namespace) -> int:
    _check_arguments(args)  # before CasADi and any solve
    try:
        import casadi  # noqa: F401
    except ImportError as exc:
        raise ImportError(
            "trajectory optimisation needs CasADi: pip install 'lucontrol[trajopt]'"
        ) from exc
    if args.problem == "bryson-f4":
        with stdout_to_stderr() if args.json else contextlib.nullcontext():
            result = solve_bryson_f4()
        out = {
            "problem": "bryson-f4",
            "final_time_s": result.final_time_s,
            "published_final_time_s": 320.25,
            "relative_difference": result.final_time_s / 320.25 - 1.0,
            "success": result.success,
            "solver_status": result.solver_status,
            "iterations": result.iterations,
            "wall_time_s": result.wall_time_s,
        }
    else:
        start = time.perf_counter()
        airframe = load_airframe()
        with stdout_to_stderr():
            result = solve_min_time_climb(
                target_altitude_ft=args.target_altitude_ft,
                n_intervals=args.intervals,
                progress=not args.quiet,
                throttle_max_deg=args.throttle_max_deg,
            )
            if not result.success:
                raise ValueError(f"the optimiser did not converge: {result.solver_status}")
            print(
                f"optimum: t_f = {result.final_time_s:.2f} s; building the run-time reference ...",
                file=sys.stderr,
            )
            reference = build_climb_reference(
                result.time_s,
                result.states,
                result.controls,
                airframe=airframe,
                metadata={
                    "optimiser_final_time_s": result.final_time_s,
                    "optimiser": {
                        "status": result.solver_status,
                        "iterations": result.iterations,
                        "wall_time_s": result.wall_time_s,
                        "settings": result.settings,
                        "problem": result.problem_settings,
                    },
                    "target_altitude_ft": args.target_altitude_ft,
                    "throttle_max_deg": args.throttle_max_deg,
                },
            )
        out_path = str(CLIMB_FILE) if args.update_shipped_reference else args.out
        energy = energy_state_check(reference, airframe, args.throttle_max_deg)
        npz, manifest = save_climb_reference(reference, out_path)
        out = {
            "problem": "climb",
            "optimiser_final_time_s": result.final_time_s,
            **climb_summary(reference, airframe, args.throttle_max_deg),
            "energy_state": energy,
            "optimiser_wall_time_s": result.wall_time_s,
            "wall_time_s": time.perf_counter() - start,
            "reference_file": str(npz),
            "manifest_file": str(manifest),
        }
        if args.plot:
            plot_climb(reference, args.plot)
            out["plot"] = args.plot
    if args.json:
        print_json(out)
    else:
        print_human(out, width=28)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``trajopt``."""
    p = sub.add_parser(
        "trajopt", help="regenerate the minimum-time-climb reference (or the F-4 check)"
    )
    p.add_argument(
        "--problem", choices=("climb", "bryson-f4"), default="climb", help="which problem to solve"
    )
    p.add_argument(
        "--target-altitude-ft",
        type=float,
        default=50000.0,
        help="final altitude, ft, in [5000, 55000]",
    )
    p.add_argument(
        "--throttle-max-deg",
        type=float,
        default=127.0,
        help="reference throttle bound, deg, above idle and at most full afterburner",
    )
    p.add_argument("--intervals", type=int, default=80, help="collocation intervals, in [10, 1000]")
    p.add_argument("--out", default=None, help="reference file to write (--problem climb)")
    p.add_argument(
        "--update-shipped-reference", action="store_true",
        help=f"maintainers: rewrite the shipped {CLIMB_FILE.name} and its manifest instead",
    )  # fmt: skip
    p.add_argument(
        "--plot",
        default=None,
        metavar="FILE",
        help="image of the path and controls (.png, .pdf, .svg)",
    )
    p.add_argument("--quiet", action="store_true", help="no IPOPT log")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_trajopt)
