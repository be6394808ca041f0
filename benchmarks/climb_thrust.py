"""Minimum time to climb against installed thrust: what the 80-200 s expectation implies.

The paper's airframe weighs 45,000 lb and has two engines of 34,000 lbf (sea-level static, maximum
afterburner): a static thrust-to-weight ratio of 1.51, the same as the F-15 "Streak Eagle" record
aircraft (about 31,000 lb with two 23,800-lbf F100-PW-100s), which reached 15,000 m in 77 s from
brake release. This study rebuilds the tables with only the sea-level-static thrust changed
(every other design number, and the Mattingly lapse shape, as shipped), solves the same minimum-
time climb (``lucontrol_env.trajopt.climb.solve_min_time_climb``, same options) on each, and
reports the time to 50,000 ft, so the climb time can be read against thrust-to-weight::

    lucontrol report climb-thrust [--out FILE.json] [--thrust-lbf 68000 58200 47600]

The rows are evidence, not a model change: the shipped tables keep the paper's 68,000 lbf.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from lucontrol_env.data.airframe_design import DESIGN
from lucontrol_env.data.build_tables import build
from lucontrol_env.model.airframe import load_airframe
from lucontrol_env.trajopt.climb import solve_min_time_climb

#: Sea-level-static maximum thrust of both engines, lbf: the paper's 2 x 34,000; two
#: F100-PW-229 (29,100 lbf each); two F100-PW-100 (23,800 lbf each, the F-15A and Streak Eagle).
DEFAULT_THRUST_LBF = (68_000.0, 58_200.0, 47_600.0)


def climb_time_at_thrust(thrust_sls_lbf: float, n_intervals: int = 80) -> dict[str, Any]:
    """Build tables with ``thrust_sls_lbf`` and solve the minimum-time climb on them.

    Returns:
        The thrust, static thrust-to-weight ratio, solver status, final time (s) and wall time.
    """
    if not thrust_sls_lbf > 0.0:
        raise ValueError(f"thrust_sls_lbf must be positive, got {thrust_sls_lbf!r}")
    design = replace(DESIGN, thrust_sls_max_lbf=float(thrust_sls_lbf))
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        npz, manifest = build(Path(tmp), design)
        airframe = load_airframe(npz, manifest)
        result = solve_min_time_climb(airframe=airframe, progress=False, n_intervals=n_intervals)
    return {
        "thrust_sls_lbf": float(thrust_sls_lbf),
        "static_thrust_to_weight": float(thrust_sls_lbf) / DESIGN.weight_lbf,
        "solver_status": result.solver_status,
        "final_time_s": float(result.final_time_s),
        "wall_time_s": time.perf_counter() - start,
    }
