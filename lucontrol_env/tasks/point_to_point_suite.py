"""A seeded suite of random point-to-point tasks across the envelope, on ``LuPointToPoint-v0``.

Each task is an Eq. 37 manoeuvre from trimmed level flight at ``(h0, M0)`` to ``(hf, Mf)`` of one
of five kinds, drawn in turn so that every kind appears:

* ``climb`` / ``descent``: an altitude step of 200-3,000 ft at constant Mach;
* ``accelerate`` / ``decelerate``: a Mach change of 0.05-0.4 at constant altitude;
* ``combined``: both at once, each direction at random.

Start altitude is uniform in 5,000-50,000 ft and start Mach uniform in 0.5-1.8, the final point
inside the same ranges; a draw whose start or end has no trimmed level flight on the loaded
tables is drawn again (the suite covers the flyable part of the envelope). Time constants are
log-uniform, ``tau_h`` in 1-12 s and ``tau_V`` in 4-40 s, so that the tasks fall on either side of
what the aircraft can follow (the oracle says which); pitch runs trim to trim with
``tau_theta = 20 s`` as in the Challenge. Duration: ``4 max(tau_h, tau_V)`` rounded up to 10 s,
between 60 and 120 s.

The draw depends on the seed and, through the trim check, on the tables; the stored bounds
(``BOUNDS_FILE``) record both.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from lucontrol_env.model.airframe import load_airframe
from lucontrol_env.model.trim import solve_trim
from lucontrol_env.tasks.catalog import POINT_TO_POINT_ID
from lucontrol_env.tasks.suites import Case

POINT_TO_POINT_ENV_ID = POINT_TO_POINT_ID
DEFAULT_SEED = 2026
DEFAULT_SIZE = 20
KINDS = ("climb", "descent", "accelerate", "decelerate", "combined")
ALTITUDE_RANGE_FT = (5_000.0, 50_000.0)
MACH_RANGE = (0.5, 1.8)
STEP_RANGE_FT = (200.0, 3_000.0)
MACH_STEP_RANGE = (0.05, 0.4)
TAU_H_RANGE_S = (1.0, 12.0)
TAU_V_RANGE_S = (4.0, 40.0)
TAU_THETA_S = 20.0
#: The oracle's bounds of this suite and of the Challenge tasks (see ``lucontrol report oracle-bounds``).
BOUNDS_FILE = Path(__file__).resolve().parent.parent / "data" / "oracle_bounds.json"


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))


def _trimmable(altitude_ft: float, mach: float) -> bool:
    return bool(solve_trim(load_airframe(), altitude_ft, mach).feasible)


def _draw(rng: np.random.Generator, kind: str) -> dict[str, float]:
    h0 = rng.uniform(*ALTITUDE_RANGE_FT)
    m0 = rng.uniform(*MACH_RANGE)
    hf, mf = h0, m0
    tau_h, tau_v = 0.0, 0.0
    up_h = kind == "climb" or (kind == "combined" and rng.random() < 0.5)
    up_m = kind == "accelerate" or (kind == "combined" and rng.random() < 0.5)
    if kind in ("climb", "descent", "combined"):
        hf = h0 + (1.0 if up_h else -1.0) * rng.uniform(*STEP_RANGE_FT)
        tau_h = _log_uniform(rng, *TAU_H_RANGE_S)
    if kind in ("accelerate", "decelerate", "combined"):
        mf = m0 + (1.0 if up_m else -1.0) * rng.uniform(*MACH_STEP_RANGE)
        tau_v = _log_uniform(rng, *TAU_V_RANGE_S)
    duration = min(120.0, max(60.0, 10.0 * math.ceil(4.0 * max(tau_h, tau_v) / 10.0)))
    return {
        "h0_ft": round(float(h0), 0),
        "mach0": round(float(m0), 3),
        "hf_ft": round(float(hf), 0),
        "machf": round(float(mf), 3),
        "tau_h_s": round(tau_h, 2),
        "tau_v_s": round(tau_v, 2),
        "tau_theta_s": TAU_THETA_S,
        "duration_s": duration,
    }


def _inside(task: dict[str, float]) -> bool:
    lo_h, hi_h = ALTITUDE_RANGE_FT
    lo_m, hi_m = MACH_RANGE
    return all(lo_h <= task[k] <= hi_h for k in ("h0_ft", "hf_ft")) and all(
        lo_m <= task[k] <= hi_m for k in ("mach0", "machf")
    )


def point_to_point_tasks(n: int = DEFAULT_SIZE, seed: int = DEFAULT_SEED) -> list[dict[str, Any]]:
    """``n`` tasks (see the module docstring); each ``{"name", "kind", "env_args"}``.

    The same ``(n, seed)`` and tables always give the same tasks.
    """
    if not (isinstance(n, int) and 0 <= n <= 1000):
        raise ValueError(f"n must be an integer in [0, 1000]; got {n!r}")
    rng = np.random.default_rng(seed)
    tasks: list[dict[str, Any]] = []
    while len(tasks) < n:
        kind = KINDS[len(tasks) % len(KINDS)]
        task = draw_task(rng, kind)
        tasks.append({"name": f"p2p-{len(tasks):02d}-{kind}", "kind": kind, "env_args": task})
    return tasks


def draw_task(rng: np.random.Generator, kind: str) -> dict[str, float]:
    """One flyable task of ``kind`` (one of ``KINDS``) drawn with ``rng`` as the suite draws
    its tasks (module docstring): ``LuPointToPoint-v0``'s task arguments.

    Raises:
        ValueError: On an unknown kind, or when 200 draws find no task whose start and end trim.
    """
    if kind not in KINDS:
        raise ValueError(f"unknown task kind {kind!r}; allowed: {', '.join(KINDS)}")
    for _ in range(200):
        task = _draw(rng, kind)
        if (
            _inside(task)
            and _trimmable(task["h0_ft"], task["mach0"])
            and _trimmable(task["hf_ft"], task["machf"])
        ):
            return task
    raise ValueError(f"no flyable {kind} task in 200 draws on these tables")


def point_to_point_cases(n: int = DEFAULT_SIZE, seed: int = DEFAULT_SEED) -> list[Case]:
    """The suite as ``Case`` objects (nominal start)."""
    return [
        Case(POINT_TO_POINT_ENV_ID, t["name"], env_args=dict(t["env_args"]))
        for t in point_to_point_tasks(n, seed)
    ]


def load_bounds(path: str | Path = BOUNDS_FILE) -> dict[str, Any]:
    """The stored oracle bounds (``{"tasks": [...], "generator": ..., "tables_sha256": ...}``).

    Raises:
        ValueError: If the file is missing or not valid JSON, saying how to make it.
    """
    p = Path(path)
    try:
        return dict(json.loads(p.read_text()))
    except (OSError, ValueError) as exc:
        raise ValueError(
            f"cannot read the oracle bounds {p} ({exc}); compute them with "
            "lucontrol report oracle-bounds"
        ) from exc
