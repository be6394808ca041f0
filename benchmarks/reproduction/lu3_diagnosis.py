"""Why controller III moves altitude the wrong way on gentle point-to-point tasks: numbers, a
figure and ``docs/lu3_diagnosis.md``.

    lucontrol report lu3-diagnosis [--out docs] [--no-nmpc]

Two parts:

1. **The stabilator's altitude response against law III's prediction of it.** At trimmed level
   flight, a stabilator step of ``+1 deg`` (trailing edge down) is flown on the nominal model.
   Law III predicts altitude to second order over its horizon, ``dh(Delta) ~ dh_ddot(0+)
   Delta^2 / 2``, and ``dh_ddot(0+) = sin(gamma) dV_dot - V cos(gamma) dalpha_dot`` is the
   stabilator's *direct lift* (``dalpha_dot = -qbar S CL_delta / (m V)``). The real response
   reverses once the pitching moment has rotated the aircraft. The table gives both at
   ``Delta = 1 s`` and the time at which the real response changes sign.
2. **Flights** of gentle tasks (climb-rate demand far inside the aircraft's ability) with
   trim-hold, Lu I, Lu III (the paper's setup), Lu III with a longer horizon, Lu III controlling
   only h and V, Lu III on flight path (``lu3-gamma``, ``baselines.lu_gamma``) and NMPC: E_max,
   E_bar, the final signed error and the largest excursion the wrong way.
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np

import lucontrol_env  # noqa: F401
from baselines.lu import LuControllerIII
from baselines.registry import make_policy
from lucontrol_env.envs.rollout import fly
from lucontrol_env.figures import pyplot as _pyplot
from lucontrol_env.io import atomic_write_bytes, atomic_write_text, to_jsonable
from lucontrol_env.model.airframe import load_airframe
from lucontrol_env.model.dynamics import state_derivative_nominal
from lucontrol_env.model.integrate import simulate
from lucontrol_env.model.trim import solve_trim

_DEG = np.pi / 180.0
#: Trim points of the step-response table: the Challenge points and two more.
STEP_POINTS: tuple[tuple[str, float, float], ...] = (
    ("Challenge 1 start", 9_800.0, 0.5),
    ("Challenge 2 start", 39_800.0, 1.4),
    ("Challenge 3 start", 30_000.0, 0.5),
    ("Challenge 3 end", 30_000.0, 1.4),
    ("20,000 ft, Mach 0.8", 20_000.0, 0.8),
)
#: Gentle tasks on LuPointToPoint-v0 (task arguments).
GENTLE_TASKS: dict[str, dict[str, float]] = {
    "200 ft climb, tau 5 s (20,000 ft, M 0.8)": dict(
        h0_ft=20000.0, mach0=0.8, hf_ft=20200.0, machf=0.8, tau_h_s=5.0, duration_s=60.0
    ),
    "1,000 ft climb, tau 10 s (15,000 ft, M 0.7)": dict(
        h0_ft=15000.0, mach0=0.7, hf_ft=16000.0, machf=0.7, tau_h_s=10.0, duration_s=60.0
    ),
    "1,000 ft descent, tau 10 s (25,000 ft, M 0.9)": dict(
        h0_ft=25000.0, mach0=0.9, hf_ft=24000.0, machf=0.9, tau_h_s=10.0, duration_s=60.0
    ),
    "Mach 0.7 to 0.9, tau 20 s (20,000 ft)": dict(
        h0_ft=20000.0, mach0=0.7, hf_ft=20000.0, machf=0.9, tau_h_s=0.0, tau_v_s=20.0,
        duration_s=90.0,
    ),
}  # fmt: skip


def step_response(altitude_ft: float, mach: float, step_deg: float = 1.0) -> dict[str, Any]:
    """The altitude response to a stabilator step from trim, and law III's view of it."""
    airframe = load_airframe()
    trim = solve_trim(airframe, altitude_ft, mach)
    x0 = np.asarray(trim.state(), dtype=float)
    u0 = np.array([trim.stabilator_deg * _DEG, trim.throttle_deg])
    u1 = u0 + np.array([step_deg * _DEG, 0.0])
    f0 = state_derivative_nominal(airframe, x0, u0)
    f1 = state_derivative_nominal(airframe, x0, u1)
    gamma = x0[2] - x0[1]
    dv_dot, dalpha_dot = f1[0] - f0[0], f1[1] - f0[1]
    h_ddot0 = np.sin(gamma) * dv_dot - x0[0] * np.cos(gamma) * dalpha_dot
    dt = 0.01
    n = 600
    base = simulate(airframe.arrays, x0, np.tile(u0, (n, 1)), dt)
    stepped = simulate(airframe.arrays, x0, np.tile(u1, (n, 1)), dt)
    t = np.arange(n + 1) * dt
    dh = stepped[:, 4] - base[:, 4]
    after = np.nonzero((t > 0.05) & (np.sign(dh) != np.sign(h_ddot0)))[0]
    return {
        "altitude_ft": altitude_ft,
        "mach": mach,
        "trim_stabilator_deg": trim.stabilator_deg,
        "h_ddot_0_per_deg_fps2": float(h_ddot0 / step_deg),
        "predicted_dh_at_1s_ft": float(0.5 * h_ddot0),
        "true_dh_at_1s_ft": float(np.interp(1.0, t, dh)),
        "true_dh_at_2s_ft": float(np.interp(2.0, t, dh)),
        "true_dh_at_5s_ft": float(np.interp(5.0, t, dh)),
        "sign_change_s": float(t[after[0]]) if after.size else None,
        "_t": t,
        "_dh": dh,
    }


def _policies(include_nmpc: bool) -> dict[str, Any]:
    out: dict[str, Any] = {
        "trim-hold": "trim-hold",
        "lu1": "lu1",
        "lu3": "lu3",
        "lu3, Delta 3 s": lambda env: LuControllerIII(
            delta_s=3.0, controlled=("h", "V", "theta"), airframe=env.unwrapped.airframe
        ),
        "lu3, h and V only": lambda env: LuControllerIII(
            controlled=("h", "V"), airframe=env.unwrapped.airframe
        ),
        "lu3-gamma": "lu3-gamma",
    }
    if include_nmpc:
        out["nmpc"] = "nmpc"
    return out


def fly_gentle(include_nmpc: bool = True) -> dict[str, Any]:
    """Every policy of ``_policies`` on every gentle task; metrics and altitude histories."""
    import gymnasium as gym

    results: dict[str, Any] = {}
    for task, args in GENTLE_TASKS.items():
        rows = {}
        dh = args["hf_ft"] - args["h0_ft"]
        for label, spec in _policies(include_nmpc).items():
            dt = 0.1 if spec == "nmpc" else 0.02
            kwargs: dict[str, Any] = {"control_dt_s": dt, **args}
            env = gym.make("LuPointToPoint-v0", **kwargs)
            policy = (
                make_policy(spec, "LuPointToPoint-v0", env) if isinstance(spec, str) else spec(env)
            )
            rec = fly(env, policy)
            e = rec.altitude_error_ft
            moved = rec.state[:, 4] - args["h0_ft"]
            if dh > 0:
                wrong = max(0.0, -float(moved.min()))
            elif dh < 0:
                wrong = max(0.0, float(moved.max()))
            else:  # a speed change at constant altitude: any altitude excursion
                wrong = float(np.abs(moved).max())
            rows[label] = {
                "E_max_ft": rec.metrics["E_max_ft"],
                "E_bar_ft": rec.metrics["E_bar_ft"],
                "max_mach_error": rec.metrics["max_mach_error"],
                "final_error_ft": float(e[-1]),
                "wrong_way_ft": wrong,
                "finished": rec.metrics["finished"],
                "_t": rec.time_s,
                "_e": e,
            }
        results[task] = rows
    return results


def _fmt(x: float | None, digits: int = 1) -> str:
    return "-" if x is None else f"{x:,.{digits}f}"


def write_figure(steps: list[dict[str, Any]], flights: dict[str, Any], path: Path) -> Path:
    """The step response beside law III's prediction, and the first gentle task's flights."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    s0 = steps[0]
    axes[0].plot(s0["_t"], s0["_dh"], label="model: stabilator +1 deg from trim")
    t = s0["_t"]
    axes[0].plot(t, 0.5 * s0["h_ddot_0_per_deg_fps2"] * t**2, ls="--",
                 label="law III's second-order prediction")  # fmt: skip
    axes[0].axvline(1.0, color="grey", lw=0.6)
    axes[0].set_xlim(0.0, 3.0)
    axes[0].set_ylim(min(-2.0, float(np.interp(3.0, t, s0["_dh"]))), 2.0)
    axes[0].set_xlabel("time, s")
    axes[0].set_ylabel("altitude change, ft")
    axes[0].set_title(f"{s0['altitude_ft']:,.0f} ft, Mach {s0['mach']}: trailing edge down")
    axes[0].legend(fontsize=8)
    first = next(iter(flights))
    for label, row in flights[first].items():
        axes[1].plot(row["_t"], row["_e"], lw=1.2, label=label)
    finished = [r["_e"] for r in flights[first].values() if r["finished"]]
    low = min(float(np.min(e)) for e in finished) if finished else -500.0
    high = max(float(np.max(e)) for e in finished) if finished else 500.0
    pad = 0.1 * (high - low + 1.0)
    axes[1].set_ylim(low - pad, high + pad)  # failed flights run off the axes
    axes[1].set_xlabel("time, s")
    axes[1].set_ylabel("h - h*, ft")
    axes[1].set_title(first, fontsize=9)
    axes[1].legend(fontsize=7)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def report_lines(
    steps: list[dict[str, Any]], flights: dict[str, Any], figure: str, level: int = 2
) -> list[str]:
    """The diagnosis as Markdown sections (headings at ``level``), the figure linked as
    ``figure``."""
    h = "#" * level
    lines = [
        f"{h} The stabilator's direct lift",
        "",
        "Law III (Eq. 25) predicts each controlled variable to second order over its horizon "
        "Delta = 1 s. For altitude the stabilator enters h_ddot only through its direct lift "
        "(trailing edge down lifts the tail), so the law sees `dh(Delta) = h_ddot(0+) Delta^2 / 2`. "
        "The aircraft answers the other way once the pitching moment has rotated it: trailing "
        "edge down pitches the nose down and the aircraft descends. Stabilator +1 deg from trim:",
        "",
        "| trim point | h_ddot(0+), ft/s^2 per deg | law III: dh(1 s), ft | model: dh(1 s) | dh(2 s) | dh(5 s) | sign change, s |",
        "|---|---|---|---|---|---|---|",
    ]
    for (name, _, _), s in zip(STEP_POINTS, steps, strict=True):
        lines.append(
            f"| {name} | {_fmt(s['h_ddot_0_per_deg_fps2'], 2)} | {_fmt(s['predicted_dh_at_1s_ft'], 2)} | "
            f"{_fmt(s['true_dh_at_1s_ft'], 2)} | {_fmt(s['true_dh_at_2s_ft'], 1)} | "
            f"{_fmt(s['true_dh_at_5s_ft'], 0)} | {_fmt(s['sign_change_s'], 2)} |"
        )
    lines += [
        "",
        "Where the model's `dh(1 s)` has the opposite sign to law III's, the law's altitude "
        "channel commands the stabilator against its own goal; the Eq. 37 pitch reference (trim "
        "to trim, tau_theta = 20 s) never asks for the pitch a climb needs, so the pitch channel "
        "does not pull it back. A longer horizon only moves more of the reversal inside the "
        "prediction's quadratic: it shrinks the wrong-way excursion without removing it (the "
        "`lu3, Delta 3 s` column); dropping pitch from the controlled variables leaves the "
        "wrong-signed lift as the law's only altitude channel (`lu3, h and V only`). "
        "Controlling pitch as flight path (`lu3-gamma`: theta* = alpha + gamma_c with gamma_c from "
        "the altitude reference and error) keeps law III and its horizon and reaches altitude "
        "through pitch, which the second-order prediction sees with the right sign (q_dot, "
        "Cm_delta).",
        "",
        f"{h} Flights",
        "",
        "E_max / E_bar / final error (ft), and the largest excursion the wrong way (ft). "
        "`nmpc` flies at 0.1 s, the others at 0.02 s.",
        "",
    ]
    labels = list(next(iter(flights.values())).keys())
    lines.append("| task | " + " | ".join(f"`{x}`" for x in labels) + " |")
    lines.append("|---" * (1 + len(labels)) + "|")
    for task, rows in flights.items():
        cells = []
        for label in labels:
            r = rows[label]
            cell = (f"{_fmt(r['E_max_ft'], 0)} / {_fmt(r['E_bar_ft'], 0)} / "
                    f"{_fmt(r['final_error_ft'], 0)}; wrong way {_fmt(r['wrong_way_ft'], 0)}")  # fmt: skip
            if not r["finished"]:
                cell += " **failed**"
            cells.append(cell)
        lines.append(f"| {task} | " + " | ".join(cells) + " |")
    lines += ["", f"![step response and flights]({figure})", ""]
    return lines


def public(steps: list[dict[str, Any]], flights: dict[str, Any]) -> dict[str, Any]:
    """The numbers without the histories (JSON-ready with ``to_jsonable``)."""
    return {
        "steps": [{k: v for k, v in s.items() if not k.startswith("_")} for s in steps],
        "flights": {
            t: {k: {a: b for a, b in r.items() if not a.startswith("_")} for k, r in rows.items()}
            for t, rows in flights.items()
        },  # fmt: skip
    }


def diagnose(include_nmpc: bool = False) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The step responses at ``STEP_POINTS`` and the gentle flights."""
    steps = [step_response(h, m) for _, h, m in STEP_POINTS]
    return steps, fly_gentle(include_nmpc=include_nmpc)


def write_report(
    steps: list[dict[str, Any]], flights: dict[str, Any], out_dir: Path, command: str
) -> list[Path]:
    """Markdown, JSON and the figure into ``out_dir``."""
    png = write_figure(steps, flights, out_dir / "lu3_diagnosis.png")
    lines = [
        "# Why controller III moves altitude the wrong way",
        "",
        f"Generated by `{command}` on tables `{load_airframe().tables_sha256[:12]}`.",
        "",
        *report_lines(steps, flights, "lu3_diagnosis.png"),
    ]
    md = atomic_write_text(out_dir / "lu3_diagnosis.md", "\n".join(lines))
    js = atomic_write_text(
        out_dir / "lu3_diagnosis.json",
        json.dumps(to_jsonable(public(steps, flights)), indent=1) + "\n",
    )
    return [md, png, js]
