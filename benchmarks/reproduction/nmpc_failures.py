"""The NMPC's failure classes, before and after its state constraints: numbers, a figure and
``docs/nmpc_failures.md``.

    lucontrol report nmpc-failures [--out docs]

One flight of each class the earlier NMPC (``NMPCPolicy(**UNCONSTRAINED)``: no state
constraints, no disturbance estimate, no trust region) failed, flown with it ("before") and with
the ``nmpc`` the leaderboard flies ("after"), at 0.1 s:

* ground, dive from a high start: Table 2's ``+1000 ft h0``;
* ground, a start that sinks: Table 1's ``-5 deg theta0``;
* departure under wind and aerodynamic error: Monte-Carlo flight ``mc-0-00001``;
* departure from a steep start: Table 2's ``+50 deg theta0``;
* departure below the tables' angle of attack: point-to-point task ``p2p-09-combined``.

For each flight: its outcome and errors, the extremes of altitude, angle of attack, pitch rate and
attitude, and what the prediction saw: at every step the lowest altitude and angle of attack of
the prediction the solver linearised about (``policy.last_extras``), from which the time at which
the prediction first showed the ground (or the tables' edge) before the flight reached it.
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import lucontrol_env  # noqa: F401
from baselines.nmpc import UNCONSTRAINED, make_nmpc
from lucontrol_env.envs.rollout import FlightRecord, fly
from lucontrol_env.figures import pyplot as _pyplot
from lucontrol_env.io import atomic_write_bytes, atomic_write_text, to_jsonable
from lucontrol_env.model.state import IALPHA, IH, IQ, ITHETA, STATE_LOWER
from lucontrol_env.sim.kernel import GROUND_ALTITUDE_FT
from lucontrol_env.tasks.point_to_point_suite import point_to_point_cases
from lucontrol_env.tasks.suites import Case, monte_carlo, suite

CONTROL_DT_S = 0.1
#: (class, suite, case name).
CLASSES = (
    ("ground: dive from a high start", "table2", "+1000 ft h0"),
    ("ground: a start that sinks", "table1", "-5 deg theta0"),
    ("departure: wind and aerodynamic error", "monte_carlo", "mc-0-00001"),
    ("departure: a steep start", "table2", "+50 deg theta0"),
    ("departure: angle of attack below the tables", "point_to_point", "p2p-09-combined"),
)
_DEG = np.pi / 180.0


def find_case(suite_name: str, name: str) -> Case:
    """The named case of a leaderboard suite."""
    if suite_name == "monte_carlo":
        cases = monte_carlo(int(name.rsplit("-", 1)[1]) + 1)
    elif suite_name == "point_to_point":
        cases = point_to_point_cases()
    else:
        cases = list(suite(suite_name))
    return next(c for c in cases if c.name == name)


def fly_case(case: Case, settings: dict[str, Any]) -> FlightRecord:
    """One flight of ``case`` with ``nmpc`` (``settings`` override its arguments)."""
    kwargs: dict[str, Any] = {"control_dt_s": CONTROL_DT_S, **case.env_args}
    env = gym.make(case.env_id, **kwargs)
    policy = make_nmpc(case.env_id, env, **settings)
    options = {"perturbation": case.perturbation, "wind": case.wind, "aero_scale": case.aero_scale}
    return fly(env, policy, seed=0, options=options)


def summarise(record: FlightRecord) -> dict[str, Any]:
    """Outcome, errors, extremes and what the prediction saw, of one flight."""
    m = record.metrics
    x = record.state
    t_end = float(record.time_s[-1])
    seen_h = record.extras.get("predicted_min_altitude_ft", np.zeros(0))
    seen_a = record.extras.get("predicted_min_alpha_deg", np.zeros(0))
    steps_t = record.time_s[: seen_h.size]

    def first(mask: np.ndarray) -> float | None:
        hit = np.flatnonzero(mask)
        return float(steps_t[hit[0]]) if hit.size else None

    return {
        "outcome": "finished" if m["finished"] else m["reason"],
        "crashed": bool(m["crashed"]),
        "departed": bool(m["departed"]),
        "time_flown_s": t_end,
        "E_max_ft": float(m["E_max_ft"]),
        "E_bar_ft": float(m["E_bar_ft"]),
        "max_mach_error": float(m.get("max_mach_error") or 0.0),
        "min_altitude_ft": float(x[:, IH].min()),
        "alpha_range_deg": [float(x[:, IALPHA].min() / _DEG), float(x[:, IALPHA].max() / _DEG)],
        "max_abs_q_deg_s": float(np.abs(x[:, IQ]).max() / _DEG),
        "max_abs_theta_deg": float(np.abs(x[:, ITHETA]).max() / _DEG),
        "prediction_first_below_ground_s": first(seen_h < GROUND_ALTITUDE_FT),
        "prediction_first_below_alpha_limit_s": first(seen_a < STATE_LOWER[IALPHA] / _DEG),
        "softened_rows_max": int(np.max(record.extras.get("softened_rows", [0]))),
    }


def diagnose() -> tuple[list[dict[str, Any]], dict[str, dict[str, FlightRecord]]]:
    """Every class's case flown before and after: summaries and the records."""
    rows, records = [], {}
    for label, suite_name, name in CLASSES:
        case = find_case(suite_name, name)
        flown = {"before": fly_case(case, UNCONSTRAINED), "after": fly_case(case, {})}
        records[name] = flown
        rows.append({
            "class": label, "suite": suite_name, "case": name, "case_definition": case.as_dict(),
            **{k: summarise(r) for k, r in flown.items()},
        })  # fmt: skip
    return rows, records


def write_figure(rows: list[dict[str, Any]], records: dict[str, Any], path: Path) -> Path:
    """Altitude (top) and angles (bottom) of each class's flight, before (dashed) and after."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, len(rows), figsize=(4.2 * len(rows), 7.0), squeeze=False)
    for j, row in enumerate(rows):
        top, bottom = axes[0, j], axes[1, j]
        for label, style in (("before", "--"), ("after", "-")):
            r = records[row["case"]][label]
            top.plot(r.time_s, r.state[:, IH], style, lw=1.4, label=f"nmpc {label}")
            bottom.plot(r.time_s, r.state[:, IALPHA] / _DEG, style, color="tab:red", lw=1.2,
                        label=f"alpha {label}")  # fmt: skip
            bottom.plot(r.time_s, r.state[:, ITHETA] / _DEG, style, color="tab:purple", lw=1.2,
                        label=f"theta {label}")  # fmt: skip
        ref = records[row["case"]]["after"]
        top.plot(ref.time_s, ref.reference[:, IH], ":", color="k", lw=1.0, label="reference")
        if ref.state[0, IH] < 5000.0:
            top.axhline(GROUND_ALTITUDE_FT, color="saddlebrown", lw=1.0, label="ground")
        bottom.axhline(STATE_LOWER[IALPHA] / _DEG, color="grey", lw=0.8)
        top.set_title(f"{row['class']}\n{row['case']}", fontsize=10)
        top.set_ylabel("altitude, ft")
        bottom.set_ylabel("deg")
        bottom.set_xlabel("time, s")
        span = max(r.time_s[-1] for r in records[row["case"]].values())
        top.set_xlim(0.0, min(span, 20.0) if "ground" in row["class"] else span)
        if "ground" in row["class"]:  # the first seconds near the ground, not the whole climb
            top.set_ylim(GROUND_ALTITUDE_FT - 100.0, 1600.0)
        bottom.set_xlim(top.get_xlim())
        bottom.set_ylim(-60.0, 190.0)
        if j == 0:
            top.legend(fontsize=8)
            bottom.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())
    return path


def _f(x: float | None, d: int = 1) -> str:
    return "-" if x is None else f"{x:,.{d}f}"


def report_lines(rows: list[dict[str, Any]], command: str) -> list[str]:
    """``nmpc_failures.md``."""
    lines = [
        "# NMPC: the failure classes, before and after the state constraints",
        "",
        f"Made by `{command}` (`benchmarks/reproduction/nmpc_failures.py`); the NMPC itself is "
        "described in [the NMPC guide](guide/nmpc.md). *Before*: `NMPCPolicy(**UNCONSTRAINED)` "
        "(no state constraints, no disturbance estimate, no trust region: the earlier `nmpc`); "
        "*after*: `nmpc` as the leaderboard flies it. 0.1 s control interval.",
        "",
        "![before and after](nmpc_failures.png)",
        "",
        "| class | case | | outcome | t, s | E_max, ft | E_bar, ft | Mach error | min h, ft "
        "| alpha, deg | max abs q, deg/s | max abs theta, deg | prediction below ground at, s |",
        "|---" * 13 + "|",
    ]
    for row in rows:
        for label in ("before", "after"):
            s = row[label]
            lo, hi = s["alpha_range_deg"]
            lines.append(
                f"| {row['class'] if label == 'before' else ''} "
                f"| {row['case'] if label == 'before' else ''} | {label} | {s['outcome']} "
                f"| {s['time_flown_s']:.1f} | {_f(s['E_max_ft'])} | {_f(s['E_bar_ft'])} "
                f"| {s['max_mach_error']:.3f} | {_f(s['min_altitude_ft'], 0)} | {lo:.1f} .. {hi:.1f} "
                f"| {s['max_abs_q_deg_s']:.0f} | {s['max_abs_theta_deg']:.0f} "
                f"| {_f(s['prediction_first_below_ground_s'])} |"
            )
    return lines


def write_report(rows: list[dict[str, Any]], records: dict[str, Any], out: Path,
                 command: str) -> list[Path]:  # fmt: skip
    """``nmpc_failures.json``, ``nmpc_failures.png`` and ``nmpc_failures.md`` in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    paths = [write_figure(rows, records, out / "nmpc_failures.png")]
    doc = {"command": command, "control_dt_s": CONTROL_DT_S, "classes": rows}
    atomic_write_text(out / "nmpc_failures.json", json.dumps(to_jsonable(doc), indent=1) + "\n")
    atomic_write_text(out / "nmpc_failures.md", "\n".join(report_lines(rows, command)) + "\n")
    return paths + [out / "nmpc_failures.json", out / "nmpc_failures.md"]
