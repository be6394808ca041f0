"""The reproduction report: tables beside the paper's, the claims checked, figures, JSON."""

from __future__ import annotations

import json
import platform
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TypeGuard, cast

import numpy as np

import lucontrol_env  # noqa: F401
from baselines.lu_model import W_G0, W_G1, new_work, prepare_terms
from baselines.paper_figures import plot_point_to_point
from baselines.plotting import plot_flights
from benchmarks.reproduction.cells import (
    NEAR_ZERO_FT,
    POLICY_LABEL,
    fmt_flight,
    per_controller_text,
)
from benchmarks.reproduction.flights import DELTA_TRACE_S
from benchmarks.reproduction.lu3_diagnosis import public, write_figure
from benchmarks.reproduction.markdown import DIAGNOSIS_FIGURE, render_markdown
from lucontrol_env.envs.flight_env import LuFlightEnv
from lucontrol_env.io import atomic_write_text, to_jsonable
from lucontrol_env.model.dynamics import state_derivative_nominal
from lucontrol_env.model.provenance import model_stamp
from lucontrol_env.sim.kernel import GROUND_ALTITUDE_FT
from lucontrol_env.tasks.suites import TABLE1_CONTROLLER_II

HALVING_TOLERANCE = 0.02
HALVING_ABS_FT = 1.0
ZERO_ERROR_FT = 10.0


def _index(results: list[dict]) -> dict[tuple[str, str, str], dict]:
    out = {}
    for r in results:
        job = r["job"]
        if job.section in ("halved", "sensitivity"):
            continue
        out[(job.section, job.case.name, job.policy)] = r
    return out


def _ok(r: dict | None) -> TypeGuard[dict]:
    return r is not None and "error" not in r


def _flown_by_both(idx: dict, cases: Sequence[str], a: str, b: str) -> list[str]:
    """The comparison cases both policies ``a`` and ``b`` were flown on (crashes included)."""
    return [
        n
        for n in cases
        if _ok(idx.get(("comparison", n, a))) and _ok(idx.get(("comparison", n, b)))
    ]


def _ebar(r: dict | None) -> float:
    if not _ok(r) or not r["metrics"]["finished"]:
        return np.inf
    return r["metrics"]["E_bar_ft"]


def _halving_kind(policy: str, e0: float, e1: float) -> str:
    """Why a flight's E_max may move with the control interval (a label for the report)."""
    if policy == "lu2":
        return "II re-optimises Delta"
    if max(e0, e1) <= NEAR_ZERO_FT:
        return "near-zero error"
    return ""


def _per_controller(rows: list[dict]) -> dict[str, tuple[int, int]]:
    """``{policy: (within, flights)}`` of the halving rows, in the report's controller order."""
    out: dict[str, tuple[int, int]] = {}
    for pol in POLICY_LABEL:
        mine = [r for r in rows if r["policy"] == pol]
        if mine:
            out[pol] = (sum(r["within"] for r in mine), len(mine))
    return out


def delta_branch_time_s(a: dict | None, b: dict | None, factor: float = 2.0) -> float | None:
    """First time (s) at which two flights' Delta histories (kept every ``DELTA_TRACE_S``) differ
    by more than ``factor``; ``None`` if they never do or either has none."""
    ta = ((a or {}).get("delta_s") or {}).get("trace")
    tb = ((b or {}).get("delta_s") or {}).get("trace")
    if not ta or not tb:
        return None
    n = min(len(ta), len(tb))
    ratio = np.abs(np.log(np.asarray(ta[:n]) / np.asarray(tb[:n])))
    parted = np.flatnonzero(ratio > np.log(factor))
    return float(parted[0] * DELTA_TRACE_S) if parted.size else None


def finish_counts(idx: dict, paper: dict[str, Any]) -> dict[str, Any]:
    """How many of the paper's Table 1-2 cases each controller finishes (no crash, no departure).

    Per table and controller: the cases the paper reports for it, how many it flew to the end
    (the paper's: all it reports), and how many ours finishes out of the same cases.
    """
    out: dict[str, Any] = {}
    for table, columns in (("table1", {"I": "lu1", "II": "lu2"}), ("table2", {"III": "lu3"})):
        rows: dict[str, Any] = {}
        for column, policy in columns.items():
            cases = [name for name, d in paper[table].items() if d.get(column) is not None]
            finished = [
                name
                for name in cases
                if _ok(r := idx.get(("comparison", name, policy))) and r["metrics"]["finished"]
            ]
            rows[column] = {
                "policy": policy,
                "paper_cases": len(cases),
                "paper_finished": len(cases),
                "finished": len(finished),
                "not_finished": [name for name in cases if name not in finished],
            }
        out[table] = rows
    return out


#: Controllers whose halving check is reported but not required (II: discontinuous by construction).
HALVING_REPORTED_ONLY = ("lu2",)


def _worst_outside(rows: list[dict]) -> dict | None:
    """The row with the largest relative change among those outside the tolerance (else any)."""
    return max(rows, key=lambda x: x["relative_change"] if not x["within"] else -1.0, default=None)


def halving_check(results: list[dict]) -> dict[str, Any]:
    """Relative change of E_max when the control interval is halved, per flight."""
    base = {}
    for r in results:
        j = r["job"]
        if j.section not in ("halved", "sensitivity"):
            base[(j.section, j.case.name, j.policy)] = r
    rows = []
    for r in results:
        j = r["job"]
        if j.section != "halved":
            continue
        b = base.get((r.get("of"), j.case.name, j.policy))
        if not (_ok(r) and _ok(b)):
            continue
        e0, e1 = b["metrics"]["E_max_ft"], r["metrics"]["E_max_ft"]
        rel = abs(e1 - e0) / max(e0, 1e-9)
        rows.append({
            "section": r.get("of"), "case": j.case.name, "policy": j.policy,
            "E_max_ft": e0, "E_max_half_dt_ft": e1, "relative_change": rel,
            "within": bool(rel <= HALVING_TOLERANCE or abs(e1 - e0) <= HALVING_ABS_FT),
            "kind": _halving_kind(j.policy, e0, e1),
            "delta_branch_s": delta_branch_time_s(b, r),
        })  # fmt: skip
    # Controller II is discontinuous by construction (its Delta jumps between minima of J_k): its
    # flights are reported, the requirement applies to the others.
    required = [x for x in rows if x["policy"] not in HALVING_REPORTED_ONLY]
    return {
        "tolerance": HALVING_TOLERANCE,
        "absolute_floor_ft": HALVING_ABS_FT,
        "n_flights": len(rows),
        "n_within": sum(x["within"] for x in rows),
        "all_within": all(x["within"] for x in rows),
        "reported_only": list(HALVING_REPORTED_ONLY),
        "n_required": len(required),
        "n_required_within": sum(x["within"] for x in required),
        "required_within": all(x["within"] for x in required),
        "worst_required": _worst_outside(required),
        "by_controller": _per_controller(rows),
        "worst": _worst_outside(rows),
        "rows": rows,
    }


def _worst_text(w: dict[str, Any]) -> str:
    return (f"{w['section']} {w['case']} {POLICY_LABEL.get(w['policy'], w['policy'])} "
            f"{w['E_max_ft']:.4g} -> {w['E_max_half_dt_ft']:.4g} ft "
            f"({100 * w['relative_change']:.1f} %)")  # fmt: skip


def challenge_physics(task: int) -> dict[str, float]:
    """What each Eq. 37 reference asks of the model at its start, from the nominal model."""
    import gymnasium as gym

    env = gym.make(f"LuChallenge{task}-v0")
    obs, _ = env.reset(seed=0)
    base = cast(LuFlightEnv, env.unwrapped)
    ref = base.reference
    s, sd, _ = ref.at(0.0)
    x = base.state
    af = base.airframe
    u0 = base._actuator.copy()
    full = state_derivative_nominal(af, x, np.array([u0[0], af.throttle_max_deg]))
    w = new_work()
    prepare_terms(af.arrays, obs.astype(np.float64), af.control_lower, af.control_upper, w)
    deg = np.pi / 180.0
    v = x[0]
    return {
        "h_dot_ref_0_fps": float(sd[4]),
        "gamma_ref_0_deg": float(np.degrees(np.arcsin(np.clip(sd[4] / v, -1, 1)))),
        "gamma_0_deg": float(np.degrees(x[2] - x[1])),
        "theta_ref_0_deg": float(np.degrees(s[2])),
        "alpha_needed_for_gamma_ref_deg": float(np.degrees(s[2]) - np.degrees(np.arcsin(np.clip(sd[4] / v, -1, 1)))),
        "v_dot_ref_0_fps2": float(sd[0]),
        "v_dot_full_afterburner_0_fps2": float(full[0]),
        "h_ddot_per_deg_stabilator_fps2": float(w[W_G0, 1] * deg),
        "h_ddot_per_deg_throttle_fps2": float(w[W_G1, 1]),
        "theta_ddot_per_deg_stabilator_deg_s2": float(np.degrees(w[W_G0, 0]) * deg),
    }  # fmt: skip


def _claims(repro, idx: dict, halving: dict) -> list[dict[str, Any]]:
    claims = []
    climb = repro.climb_ok
    not_run = f"not evaluated: LuClimb-v0 is not available ({repro.climb_error})"

    # 1 exact tracking from zero error
    mf = idx.get(("zero-error", "model flight", "lu3"))
    nom = idx.get(("zero-error", "nominal", "lu3"))
    parts, ok = [], True
    for label, r in (("model flight (h, V, theta controlled)", mf), ("climb nominal", nom)):
        if _ok(r):
            e = r["metrics"]["E_max_ft"]
            parts.append(f"III on the {label}: E_max {e:.3g} ft")
            ok &= e <= ZERO_ERROR_FT and r["metrics"]["finished"]
    claims.append({
        "claim": "exact tracking from zero initial error",
        "paper": "the nominal trajectory is tracked exactly without initial perturbation",
        "ours": "; ".join(parts) + ("" if climb else "; climb " + not_run),
        "holds": ok if parts else None,
        "criterion": f"E_max <= {ZERO_ERROR_FT:g} ft on a reference the model flies",
    })  # fmt: skip

    # 2 II better than I
    if climb:
        flown = _flown_by_both(idx, TABLE1_CONTROLLER_II, "lu2", "lu1")
        better = [n for n in flown
                  if _ebar(idx.get(("comparison", n, "lu2"))) <= _ebar(idx.get(("comparison", n, "lu1")))
                  and np.isfinite(_ebar(idx.get(("comparison", n, "lu2"))))]  # fmt: skip
        n_run = len(flown)
        holds = len(better) == n_run and n_run > 0
        claims.append({
            "claim": "controller II better than controller I",
            "paper": "II improves on I in all five cases tested (Table 1)",
            "ours": f"II's E_bar <= I's in {len(better)} of {n_run} Table 1 cases ({', '.join(better) or 'none'})",
            "holds": holds, "criterion": "II's E_bar not above I's on every Table 1 case II was flown on",
        })  # fmt: skip
        t2 = [c for c in repro.paper["table2"]]
        # Only cases both controllers were flown on count (the quick subset flies a few).
        t2_i = _flown_by_both(idx, t2, "lu3", "lu1")
        t2_ii = _flown_by_both(idx, t2, "lu3", "lu2")
        vs_i = [
            n
            for n in t2_i
            if _ebar(idx.get(("comparison", n, "lu3"))) < _ebar(idx.get(("comparison", n, "lu1")))
        ]
        vs_ii = [
            n
            for n in t2_ii
            if _ebar(idx.get(("comparison", n, "lu3"))) < _ebar(idx.get(("comparison", n, "lu2")))
        ]
        claims.append({
            "claim": "controller III better than I on most cases, usually better than II",
            "paper": "III reduces errors of I by up to 90 %; in general better than II (Tables 1-2)",
            "ours": f"III's E_bar below I's in {len(vs_i)} of {len(t2_i)} Table 2 cases, below "
                    f"II's in {len(vs_ii)} of {len(t2_ii)}",
            "holds": (len(vs_i) > len(t2_i) / 2 and len(vs_ii) >= len(t2_ii) / 2)
                     if t2_i and t2_ii else None,
            "criterion": "III's E_bar below I's on most Table 2 cases and below II's on at least half",
        })  # fmt: skip
        rob = repro.paper["robustness"]
        iii = [idx.get(("robustness", n, "lu3")) for n in rob]
        ol = [idx.get(("robustness", n, "open-loop")) for n in rob]
        iii_ok = all(_ok(r) and r["metrics"]["finished"] for r in iii)
        ol_bad = all(
            _ok(r) and (not r["metrics"]["finished"] or r["metrics"]["E_max_ft"] > 1000.0)
            for r in ol
        )
        claims.append({
            "claim": "III robust to the wind and +-30 % aero where the open-loop controls crash",
            "paper": "III: wind 857/403, +30 % 628/346, -30 % 1170/436; open loop crashed in each",
            "ours": "III: " + "; ".join(f"{n} {fmt_flight(r)}" for n, r in zip(rob, iii, strict=True))
            + ". Open loop: " + "; ".join(f"{n} {fmt_flight(r)}" for n, r in zip(rob, ol, strict=True)),
            "holds": iii_ok and ol_bad,
            "criterion": "III finishes every case; the open loop crashes, departs or errs > 1000 ft in each",
        })  # fmt: skip
    else:
        for c in ("controller II better than controller I",
                  "controller III better than I on most cases, usually better than II",
                  "III robust to the wind and +-30 % aero where the open-loop controls crash"):  # fmt: skip
            claims.append({"claim": c, "paper": "see tables", "ours": not_run, "holds": None,
                           "criterion": ""})  # fmt: skip
    tasks = [idx.get(("challenge", f"task {k}", "lu3")) for k in (1, 2, 3)]
    within = [bool(_ok(r) and r["metrics"]["within_challenge_limits"]) for r in tasks]
    claims.append({
        "claim": "Challenge tasks 1-3 flown within +-50 ft and +-0.01 Mach by III",
        "paper": "all errors well within the limits",
        "ours": "; ".join(
            f"task {k}: E_max {r['metrics']['E_max_ft']:.4g} ft, Mach error {r['metrics']['max_mach_error']:.3g}"
            if _ok(r) else f"task {k}: error" for k, r in zip((1, 2, 3), tasks, strict=True)),
        "holds": all(within),
        "criterion": "E_max <= 50 ft and max Mach error <= 0.01 on each task",
    })  # fmt: skip
    claims.append({
        "claim": "halving the control interval changes no E_max by more than 2 %",
        "paper": "(our check of the numerics, not a claim of the paper)",
        "ours": f"{halving['n_required_within']} of {halving['n_required']} flights of I, III, "
        "III-QP and the open loop within 2 % (or 1 ft)"
        + ("" if halving["required_within"] or not halving["worst_required"] else
           f"; worst: {_worst_text(halving['worst_required'])}")
        + f"; per controller: {per_controller_text(halving['by_controller'])} (II reported, not "
        "required: discontinuous by construction)",
        "holds": halving["required_within"],
        "criterion": "|dE_max| <= 2 % of E_max or <= 1 ft on every flight of I, III, III-QP and "
        "the open loop",
    })  # fmt: skip
    return claims


def _qp_summary(results: list[dict]) -> dict[str, Any]:
    pairs: dict[tuple[str, str], dict[str, dict]] = {}
    for r in results:
        j = r["job"]
        if j.section in ("halved", "sensitivity") or j.policy not in ("lu3", "lu3-qp"):
            continue
        pairs.setdefault((j.section, j.case.name), {})[j.policy] = r
    better = worse = same = 0
    rows = []
    for (sec, name), d in pairs.items():
        if not (_ok(d.get("lu3")) and _ok(d.get("lu3-qp"))):
            continue
        a, b = _ebar(d["lu3"]), _ebar(d["lu3-qp"])
        rows.append({"section": sec, "case": name, "E_bar_clip_ft": a, "E_bar_qp_ft": b})
        if np.isclose(a, b, rtol=1e-3):
            same += 1
        elif b < a:
            better += 1
        else:
            worse += 1
    return {"qp_better": better, "qp_worse": worse, "same": same, "rows": rows}


def _figures(repro, idx: dict, out: Path) -> list[str]:
    written = []

    def rec(sec, name, pol):
        r = idx.get((sec, name, pol))
        return r.get("record") if _ok(r) else None

    def fig(fname, sec, name, pols, title, kind="flights"):
        recs = [(rec(sec, name, p), POLICY_LABEL[p]) for p in pols]
        recs = [(r, lab) for r, lab in recs if r is not None]
        if not recs:
            return
        fn = plot_point_to_point if kind == "p2p" else plot_flights
        fn([r for r, _ in recs], [lab for _, lab in recs], out / fname, title=title)
        written.append(fname)

    fig(
        "fig01-04_alpha0-5deg_I_II.png",
        "comparison",
        "-5 deg alpha0",
        ("lu1", "lu2"),
        "Figs. 1-4: -5 deg alpha0, controllers I and II (altitude, stabilator, throttle, Delta)",
    )
    fig(
        "fig05_wind_III.png",
        "robustness",
        "wind (Eq. 32)",
        ("lu3", "open-loop"),
        "Fig. 5: wind of Eq. 32, controller III and the open-loop controls",
    )
    fig(
        "fig06-07_aero-30_III.png",
        "robustness",
        "aero -30 %",
        ("lu3", "open-loop"),
        "Figs. 6-7: aero -30 %, controller III and the open-loop controls",
    )
    fig(
        "fig_zero_error_climb.png",
        "zero-error",
        "nominal",
        ("lu1", "lu2", "lu3"),
        "Climb from zero initial error",
    )
    fig(
        "fig_zero_error_model_flight.png",
        "zero-error",
        "model flight",
        ("lu1", "lu3"),
        "Zero initial error on a flight of the nominal model",
    )
    for k, figs in ((1, "fig08-09_12"), (2, "fig_task2"), (3, "fig10-11_12")):
        fig(f"{figs}_task{k}_III.png", "challenge", f"task {k}", ("lu3", "lu1"),
            f"Task {k} (Eq. 37): controllers III and I", kind="p2p")  # fmt: skip
    return written


def write_report(repro, out: Path) -> dict[str, Any]:
    """Write ``REPRODUCTION.md``, ``reproduction.json`` and the figures; return the JSON dict."""
    out.mkdir(parents=True, exist_ok=True)
    idx = _index(repro.results)
    halving = halving_check(repro.results)
    claims = _claims(repro, idx, halving)
    physics = {f"task {k}": challenge_physics(k) for k in (1, 2, 3)}
    figures = _figures(repro, idx, out)
    diag = getattr(repro, "lu3_diagnosis", None)
    diagnosis = None
    if diag is not None:
        steps, gentle = diag
        write_figure(steps, gentle, out / DIAGNOSIS_FIGURE)
        figures.append(DIAGNOSIS_FIGURE)
        diagnosis = public(steps, gentle)
    flights = []
    for r in repro.results:
        j = r["job"]
        flights.append({
            "section": j.section, "case": j.case.as_dict(), "policy": j.policy,
            "policy_kwargs": {k: v for k, v in j.policy_kwargs if k != "_of"},
            "control_dt_s": j.control_dt_s, "of": r.get("of"),
            "ground_altitude_ft": j.ground_altitude_ft,
            "metrics": r.get("metrics"), "error": r.get("error"),
            "delta_s": r.get("delta_s"), "wall_s": r.get("wall_s"), "steps": r.get("steps"),
        })  # fmt: skip
    summary = {
        "quick": repro.quick,
        "control_dt_s": repro.control_dt_s,
        "control_rate_hz": 1.0 / repro.control_dt_s,
        "climb_available": repro.climb_ok,
        "climb_error": repro.climb_error,
        "wall_time_s": repro.wall_s,
        "workers": repro.workers,
        "machine": {"python": platform.python_version(), "machine": platform.machine()},
        "ground": {
            "climb (zero-error, Tables 1-2, robustness)": None,
            "model flight and Challenge tasks": GROUND_ALTITUDE_FT,
            "note": "the paper's climbs had no ground (its Table 1 flies a -5 deg theta0 below "
            "h = 0); envs, leaderboard and agents keep the ground",
        },
        "finished_cases": finish_counts(idx, repro.paper) if repro.climb_ok else None,
        "claims": claims,
        "halving_check": halving,
        "qp_vs_clip": _qp_summary(repro.results),
        "challenge_physics": physics,
        "lu3_diagnosis": diagnosis,
        "figures": figures,
        "paper": repro.paper,
        "flights": flights,
        "model": model_stamp(),
    }
    data = to_jsonable(summary)
    atomic_write_text(out / "reproduction.json", json.dumps(data, indent=2))
    atomic_write_text(out / "REPRODUCTION.md", render_markdown(repro, idx, data))
    return data
