"""``lucontrol bench``: the speed benchmark (ratios against reference runs in the same process)."""

from __future__ import annotations

import argparse
from typing import Any

import lucontrol_env
from benchmarks import speed
from benchmarks.cli._output import check_file_path
from benchmarks.speed import default_env_id, machine_info, single_env_benchmark
from benchmarks.step_split import step_split
from lucontrol_env.io import atomic_write_text, print_json, to_jsonable

#: Longest timing budget per measurement ``--seconds`` accepts (s).
MAX_SECONDS = 600.0


def _bench(args: argparse.Namespace) -> int:
    if not 0.0 < args.seconds <= MAX_SECONDS:  # also NaN and infinity
        raise ValueError(f"--seconds must be within (0, {MAX_SECONDS:g}]; got {args.seconds:g}")
    if args.env_id is not None and args.env_id not in lucontrol_env.ENV_IDS:
        raise ValueError(
            f"--env-id {args.env_id!r} is not a LuControl env; allowed: "
            f"{', '.join(lucontrol_env.ENV_IDS)}"
        )
    if args.out is not None:
        check_file_path(args.out, "--out")
    env_id = args.env_id or default_env_id()
    result: dict[str, Any] = {
        "machine": machine_info(),
        "single_env": single_env_benchmark(env_id, args.seconds),
        "step_split": step_split(env_id, min(args.seconds, 1.0)),
    }

    extra = getattr(speed, "extended_benchmarks", None)
    if extra is not None and not args.quick:
        result.update(extra(args.seconds))
    result["machine"]["load_average_1min_after"] = machine_info()["load_average_1min"]
    if args.out:
        import json

        atomic_write_text(args.out, json.dumps(to_jsonable(result), indent=2))
    if args.json:
        print_json(result)
    else:
        print(format_report(result))
    return 0


def _fmt(value: Any, digits: int = 0) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:,.{digits}f}"
    return str(value)


def format_report(result: dict[str, Any]) -> str:
    """The benchmark result as plain-text tables."""
    m = result["machine"]
    lines = [
        f"machine: {m['processor']}, {m['cpu_count']} CPUs, Numba threads {m['numba_threads']}, "
        f"load average {_fmt(m['load_average_1min'], 2)} -> "
        f"{_fmt(m.get('load_average_1min_after'), 2)}",
    ]
    s = result["single_env"]
    lines += [
        "",
        f"single env ({s['env_id']}): {s['lu_steps_per_s']:,.0f} steps/s; Pendulum-v1 "
        f"{s['pendulum_steps_per_s']:,.0f} steps/s; ratio {s['ratio_to_pendulum']:.2f}",
    ]
    split = result.get("step_split")
    if split:
        lines += ["", *_split_lines(split)]
    batched = result.get("batched")
    if batched:
        lines += [
            "",
            f"batched ({result['env_id']}, LuVectorEnv) against Gymnasium SyncVectorEnv:",
            f"{'N':>6} {'aircraft-steps/s':>17} {'fastest step':>13} {'B/env arrays':>13} "
            f"{'B/env traced':>13} "
            f"{'B/env RSS':>10} {'parallel':>8} {'Sync steps/s':>13} {'speed-up':>9}",
        ]
        for r in batched:
            lines.append(
                f"{r['n_envs']:>6} {_fmt(r['aircraft_steps_per_s']):>17} "
                f"{_fmt(r['aircraft_steps_per_s_fastest_step']):>13} "
                f"{_fmt(r['memory_per_env_bytes']):>13} {_fmt(r['traced_bytes_per_env']):>13} "
                f"{_fmt(r['rss_bytes_per_env']):>10} {r['parallel_fraction']:>8.0%} "
                f"{_fmt(r['sync_vector_steps_per_s']):>13} {_fmt(r['speedup_over_sync'], 1):>9}"
            )
    ppo = result.get("ppo")
    if ppo:
        lines += _section("PPO", ppo, lambda p: [
            f"SB3 PPO training ({p['env_id']}, DummyVecEnv of {p['n_envs']}, {p['total_steps']} "
            f"steps): {p['lu_steps_per_s']:,.0f} steps/s; Pendulum-v1 "
            f"{p['pendulum_steps_per_s']:,.0f} steps/s; ratio {p['ratio_to_pendulum']:.2f}; "
            f"batched adapter {p['lu_batched_adapter_steps_per_s']:,.0f} steps/s"
        ])  # fmt: skip
    control = result.get("control")
    if control:
        lines += _section("controllers", control, _control_lines)
    mc = result.get("monte_carlo")
    if mc:
        lines += _section("Monte-Carlo", mc, lambda m: [
            f"Monte-Carlo ({m['env_id']}, {m['policy']} batched, paper randomisation): "
            f"{m['n_flights']:,} flights in {m['wall_time_s']:.1f} s "
            f"({m['aircraft_steps_per_s']:,.0f} aircraft-steps/s with the controller); "
            f"E_bar mean {m['E_bar_mean_ft']:,.0f} ft, {100 * m['failure_rate']:.1f} % failed"
        ])  # fmt: skip
    cold = result.get("cold_start")
    if cold:
        lines += _section("first run", cold, lambda c: [
            f"first run of `{c['command']}` (empty compile cache, median of "
            f"{len(c['cold_wall_runs_s'])}: {', '.join(f'{w:.1f}' for w in c['cold_wall_runs_s'])} s): "
            f"{c['cold_wall_s']:.1f} s ({c['cold_cpu_s']:.1f} s CPU, {c['cpus']} CPUs); again, "
            f"cached: {c['warm_wall_s']:.1f} s ({c['warm_cpu_s']:.1f} s CPU)"
        ])  # fmt: skip
    return "\n".join(lines)


def _split_lines(split: dict) -> list[str]:
    """One step's time split, in microseconds (what a regression would move)."""
    s = split["single"]
    lines = [
        f"one step, us (holding the initial controls): single env {s['step_us']:.2f} = compiled "
        f"{s['compiled_us']:.2f} + env Python with info {s['env_python_us']:.2f} + gym.make "
        f"wrappers {s['wrappers_us']:.2f}",
    ]
    for v in split["vector"]:
        lines.append(
            f"  vector env N={v['n_envs']}: {v['step_us']:.2f} = compiled {v['compiled_us']:.2f} "
            f"+ Python {v['python_us']:.2f}; per-step info (step_info=True) +{v['info_us']:.2f}"
        )
    return lines


def _section(label: str, data: dict, render) -> list[str]:
    """A blank line, then ``label: skipped (why)`` or ``render(data)``."""
    if "skipped" in data:
        return ["", f"{label}: skipped ({data['skipped']})"]
    return ["", *render(data)]


def _control_lines(control: dict) -> list[str]:
    lines = ["controller evaluations/s (beside the batched env's aircraft-steps/s):"]
    for r in control["rows"]:
        if "error" in r:
            lines.append(f"  {r['controller']:>4} N={r['n_envs']:<5} error: {r['error']}")
            continue
        lines.append(
            f"  {r['controller']:>4} N={r['n_envs']:<5} {r['evaluations_per_s']:>14,.0f}"
            f"   env {_fmt(r['env_aircraft_steps_per_s']):>12}"
            f"   ratio {_fmt(r['ratio_to_env_step'], 2)}"
        )
    return lines


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``bench``."""
    p = sub.add_parser("bench", help="speed benchmark against Gymnasium's Pendulum-v1")
    p.add_argument(
        "--env-id",
        default=None,
        help="Lu env of the single-env figure (default LuClimb-v0, LuChallenge1-v0 without the "
        "climb data)",
    )
    p.add_argument(
        "--seconds",
        type=float,
        default=2.0,
        help=f"timing budget per measurement, s, in (0, {MAX_SECONDS:g}]",
    )
    p.add_argument(
        "--quick", action="store_true", help="the single-env figure and the step's time split only"
    )
    p.add_argument("--out", default=None, help="also write the JSON to this file")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_bench)
