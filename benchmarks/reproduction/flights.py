"""Reproduction of the paper's experiments: Tables 1-2, Sec. V robustness, Sec. VI tasks.

``benchmarks.reproduction.run.run_reproduction`` builds the flights (``Job``), flies them
on all cores (spawn-safe worker ``run_job``), repeats each at half the control interval, and
hands the results to ``benchmarks.reproduction.report``, which writes ``REPRODUCTION.md``, ``reproduction.json`` and
the figures. The paper's numbers come from ``benchmarks/reproduction/paper_numbers.json``.

Sections:

* ``zero-error`` - exact tracking from zero initial error: on the climb's nominal case when
  ``LuClimb-v0`` is available, and always on a reference that is a flight of the nominal model
  itself (``model_flight_reference``), so the claim is tested on a trajectory the model flies;
* ``comparison`` - the union of Table 1 and Table 2 perturbations on the climb, with I, II, III and
  III-QP (the paper flew I on Table 1, II on five of its rows, III on Table 2);
* ``robustness`` - wind (Eq. 32), aero +-30 %, with III, III-QP and the open-loop replay;
* ``challenge`` - tasks 1-3 (Eq. 37) with I, II, III, III-QP; ``sensitivity`` - III on the tasks
  with other weights (the paper says the results are insensitive to them);
* ``halved`` - every flight above again at half the control interval;
* beyond the paper (full run only): why III moves altitude the wrong way on gentle point-to-point
  tasks (``benchmarks.reproduction.lu3_diagnosis.diagnose``), with the ``lu3-gamma`` variant's numbers.
"""

from __future__ import annotations

import json
import time
from concurrent.futures import as_completed
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

import lucontrol_env  # noqa: F401  (registers the ids)
from baselines.lu import make_controller
from baselines.registry import make_policy
from benchmarks.worker_pool import worker_pool
from lucontrol_env.envs import LuFlightEnv
from lucontrol_env.envs.rollout import fly
from lucontrol_env.model.airframe import load_airframe
from lucontrol_env.model.atmosphere import speed_of_sound_fps
from lucontrol_env.model.integrate import simulate
from lucontrol_env.model.trim import solve_trim
from lucontrol_env.sim.kernel import GROUND_ALTITUDE_FT
from lucontrol_env.tasks.climb_data import load_climb_reference, tabulate
from lucontrol_env.tasks.suites import SUITES, TABLE1_CONTROLLER_II, Case

PAPER_NUMBERS_FILE = Path(__file__).resolve().parent / "paper_numbers.json"
#: Control interval of the reproduction (800 Hz): the paper's laws are continuous-time, and at this
#: interval halving it moves no E_max of controllers I and III by more than 2 % (at 0.02 s, some
#: move by more).
CONTROL_DT_S = 0.00125
#: Shortest control interval ``run_reproduction`` accepts (its check then flies half of it).
MIN_CONTROL_DT_S = 0.001
MODEL_FLIGHT_ENV = "model-flight"
#: Interval (s) at which controller II's Delta history is kept for the control-interval check.
DELTA_TRACE_S = 0.1
FIGURE_CASES = {
    ("comparison", "-5 deg alpha0"),
    ("robustness", "wind (Eq. 32)"),
    ("robustness", "aero -30 %"),
    ("challenge", "task 1"),
    ("challenge", "task 2"),
    ("challenge", "task 3"),
    ("zero-error", "nominal"),
    ("zero-error", "model flight"),
}
SENSITIVITY_WEIGHTS: tuple[dict[str, float], ...] = (
    {"theta": 3.0},
    {"theta": 0.3},
    {"V": 10.0},
    {"V": 0.1},
    {"theta": 3.0, "V": 10.0},
)


@dataclass(frozen=True)
class Job:
    """One flight of the reproduction.

    Attributes:
        section: Report section (``comparison``, ``robustness``, ...).
        case: The scenario.
        policy: Registered policy name.
        control_dt_s: Control interval (s).
        policy_kwargs: Overrides for a Lu controller (e.g. weights), as sorted items.
        keep_record: Return the whole flight history (for figures).
        ground_altitude_ft: The env's ground (ft), or None for none (the paper's climbs).
    """

    section: str
    case: Case
    policy: str
    control_dt_s: float = CONTROL_DT_S
    policy_kwargs: tuple = ()
    keep_record: bool = False
    ground_altitude_ft: float | None = GROUND_ALTITUDE_FT

    @property
    def key(self) -> str:
        """Unique label of the flight."""
        extra = "" if not self.policy_kwargs else " " + json.dumps(dict(self.policy_kwargs))
        ground = "" if self.ground_altitude_ft == GROUND_ALTITUDE_FT else "|no ground"
        return (
            f"{self.section}|{self.case.name}|{self.policy}{extra}|dt={self.control_dt_s:g}{ground}"
        )


def load_paper_numbers() -> dict[str, Any]:
    """The paper's published numbers (``benchmarks/reproduction/paper_numbers.json``)."""
    return json.loads(PAPER_NUMBERS_FILE.read_text())


def climb_available() -> tuple[bool, str]:
    """Whether ``LuClimb-v0``'s reference loads, and why not."""
    try:
        load_climb_reference()
    except Exception as exc:  # noqa: BLE001 - any failure means the climb cannot be flown
        return False, f"{type(exc).__name__}: {exc}"
    return True, ""


def model_flight_reference(duration_s: float = 60.0, dt_s: float = 0.01, seed: int = 0):
    """A reference that is a flight of the nominal model itself (all six states, u* known).

    From trimmed level flight at 20,000 ft, Mach 0.7 the model is flown open loop under the trim
    controls plus smooth stabilator (+-1 deg) and throttle (+-8 deg) sinusoids; the states are
    sampled every ``dt_s`` and tabulated as the climb reference is
    (``lucontrol_env.tasks.climb_data.tabulate``: ``s_dot = f(s, u*)``, ``s_ddot`` of the kinematic
    states in closed form). Zero initial error on it must give near-zero tracking error.
    """
    airframe = load_airframe()
    trim = solve_trim(airframe, 20000.0, 0.7)
    deg = np.pi / 180.0
    v0 = 0.7 * float(speed_of_sound_fps(20000.0))
    x0 = np.array([v0, trim.alpha_deg * deg, trim.theta_deg * deg, 0.0, 20000.0, 0.0])
    t = np.arange(int(round(duration_s / dt_s)) + 1) * dt_s
    rng = np.random.default_rng(seed)
    p1, p2 = rng.uniform(0, 2 * np.pi, 2)
    u = np.column_stack(
        [
            trim.stabilator_deg * deg + 1.0 * deg * np.sin(2 * np.pi * t / 17.0 + p1),
            trim.throttle_deg + 8.0 * np.sin(2 * np.pi * t / 23.0 + p2),
        ]
    )
    states = simulate(airframe.arrays, x0, u[:-1], dt_s)
    return tabulate(
        states, u, dt_s, airframe, name="model-flight",
        metadata={"kind": "open-loop flight of the nominal model", "seed": seed},
    )  # fmt: skip


def _make_env(job: Job):
    import gymnasium as gym

    if job.case.env_id == MODEL_FLIGHT_ENV:
        return LuFlightEnv(
            model_flight_reference(),
            control_dt_s=job.control_dt_s,
            ground_altitude_ft=job.ground_altitude_ft,
            **job.case.env_kwargs(),
        )
    return gym.make(
        job.case.env_id,
        control_dt_s=job.control_dt_s,
        ground_altitude_ft=job.ground_altitude_ft,
        **job.case.env_kwargs(),
    )


def run_job(job: Job) -> dict[str, Any]:
    """Fly one job (top-level so spawned workers can import it). Never raises: an error is
    returned in the result as ``error``."""
    start = time.perf_counter()
    try:
        env = _make_env(job)
        env_id = job.case.env_id if job.case.env_id != MODEL_FLIGHT_ENV else "LuClimb-v0"
        if job.policy_kwargs:
            policy = make_controller(job.policy, env_id, env, **dict(job.policy_kwargs))
        else:
            policy = make_policy(job.policy, env_id, env)
        record = fly(env, policy, seed=0)
    except Exception as exc:  # noqa: BLE001 - reported per flight
        return {"key": job.key, "job": job, "error": f"{type(exc).__name__}: {exc}"}
    out: dict[str, Any] = {
        "key": job.key,
        "job": job,
        "metrics": record.metrics,
        "wall_s": time.perf_counter() - start,
        "steps": int(record.time_s.size - 1),
    }
    if "delta_s" in record.extras:
        d = record.extras["delta_s"]
        step = max(1, int(round(DELTA_TRACE_S / job.control_dt_s)))
        out["delta_s"] = {
            "min": float(d.min()),
            "median": float(np.median(d)),
            "max": float(d.max()),
            "trace": [float(v) for v in d[::step]],
        }
    if job.keep_record:
        out["record"] = record
    return out


def build_jobs(quick: bool, climb_ok: bool, control_dt_s: float = CONTROL_DT_S) -> list[Job]:
    """Every flight of the reproduction (``quick``: a small subset for smoke runs), at the control
    interval ``control_dt_s`` and again at half of it."""
    jobs: list[Job] = []

    def add(section: str, case: Case, policies, **kw: Any) -> None:
        kw.setdefault("control_dt_s", control_dt_s)
        for p in policies:
            keep = (section, case.name) in FIGURE_CASES
            jobs.append(Job(section, case, p, keep_record=keep, **kw))

    # On the near-level model flight h and theta alone leave the speed free (the throttle's
    # direct effect on h_ddot is T' sin(theta) / m, tiny), so V is controlled too; the paper's
    # h-and-theta choice is flown as well and reported.
    hvt = (("controlled", ("h", "V", "theta")),)
    lu_all = ("lu3",) if quick else ("lu1", "lu2", "lu3", "lu3-qp")
    add("zero-error", Case(MODEL_FLIGHT_ENV, "model flight"), lu_all, policy_kwargs=hvt)
    if not quick:
        add("zero-error", Case(MODEL_FLIGHT_ENV, "model flight, h and theta only"), lu_all)
    if climb_ok:
        # The paper's climbs had no ground (its Table 1 flies a -5 deg theta0 below h = 0).
        nominal = Case("LuClimb-v0", "nominal")
        add("zero-error", nominal, ("lu3", "open-loop") if quick else
            ("lu1", "lu2", "lu3", "lu3-qp", "open-loop"), ground_altitude_ft=None)  # fmt: skip
        union: dict[str, Case] = {}
        for c in SUITES["table1"] + SUITES["table2"]:
            union.setdefault(c.name, c)
        cases = list(union.values())
        if quick:
            cases = [union["+80 ft/s V0"], union["-5 deg alpha0"]]
        for c in cases:
            add(
                "comparison",
                c,
                ("lu1", "lu2", "lu3") if quick else ("lu1", "lu2", "lu3", "lu3-qp"),
                ground_altitude_ft=None,
            )
        rob = SUITES["robustness"][:1] if quick else SUITES["robustness"]
        for c in rob:
            add(
                "robustness",
                c,
                ("lu3", "open-loop") if quick else ("lu3", "lu3-qp", "open-loop"),
                ground_altitude_ft=None,
            )
    for c in SUITES["challenge"]:
        add("challenge", c, ("lu3",) if quick else ("lu1", "lu2", "lu3", "lu3-qp"))
    base = list(jobs)
    jobs += [replace(j, section="halved", control_dt_s=j.control_dt_s / 2, keep_record=False,
                     policy_kwargs=j.policy_kwargs + (("_of", j.section),))
             for j in base]  # fmt: skip
    if not quick:
        for c in SUITES["challenge"]:
            for weights in SENSITIVITY_WEIGHTS:
                full = {"h": 1.0, "V": 1.0, "theta": 1.0, **weights}
                jobs.append(Job("sensitivity", c, "lu3", policy_kwargs=(("weights", full),),
                                control_dt_s=control_dt_s))  # fmt: skip
    return jobs


def _strip_marker(job: Job) -> Job:
    kwargs = tuple(kv for kv in job.policy_kwargs if kv[0] != "_of")
    return replace(job, policy_kwargs=kwargs)


def _run_one(job: Job) -> dict[str, Any]:
    marker = dict(job.policy_kwargs).get("_of")
    result = run_job(_strip_marker(job))
    result["job"] = job
    result["of"] = marker
    result["key"] = job.key
    return result


def run_jobs(jobs: list[Job], workers: int, progress: bool = True) -> list[dict[str, Any]]:
    """Fly the jobs on ``workers`` spawned processes (in order of the input in the result)."""
    from tqdm import tqdm

    results: dict[str, dict[str, Any]] = {}
    bar = tqdm(total=len(jobs), desc="reproduce", unit="flight", disable=not progress)
    if workers <= 1:
        for job in jobs:
            results[job.key] = _run_one(job)
            bar.update(1)
    else:
        with worker_pool(workers, env={"NUMBA_NUM_THREADS": "1"}) as pool:
            futures = {pool.submit(_run_one, job): job for job in jobs}
            for fut in as_completed(futures):
                res = fut.result()
                results[res["key"]] = res
                bar.update(1)
    bar.close()
    return [results[j.key] for j in jobs]


@dataclass
class Reproduction:
    """Everything the report needs.

    Attributes:
        results: One dict per flight (see ``run_job``).
        climb_ok: Whether LuClimb-v0 could be flown.
        climb_error: Why not, if not.
        quick: Whether this was the quick subset.
        wall_s: Total wall time (s).
        workers: Processes used.
        control_dt_s: Control interval of the main runs (s).
        paper: The paper's numbers.
        lu3_diagnosis: ``(steps, flights)`` of ``benchmarks.reproduction.lu3_diagnosis.diagnose``
            (beyond the paper; not in the quick run), or None.
    """

    results: list[dict[str, Any]]
    climb_ok: bool
    climb_error: str
    quick: bool
    wall_s: float
    workers: int
    control_dt_s: float = CONTROL_DT_S
    paper: dict[str, Any] = field(default_factory=load_paper_numbers)
    lu3_diagnosis: tuple[list[dict[str, Any]], dict[str, Any]] | None = None


__all__ = [
    "TABLE1_CONTROLLER_II",
    "Job",
    "Reproduction",
    "build_jobs",
    "model_flight_reference",
    "run_job",
    "run_jobs",
]
