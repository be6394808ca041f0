"""Minimum-time trajectory optimisation (optional extra: ``pip install 'lucontrol[trajopt]'``).

Direct collocation (Hermite-Simpson or Legendre-Gauss-Radau) over CasADi and IPOPT. CasADi is
imported only when a solver is called, so ``import lucontrol_env.trajopt`` works without it.

Public API:
    solve_bryson_f4: Bryson's F-4 supersonic minimum time to climb (the optimiser's check).
    solve_min_time_climb: Minimum time to climb of the LuControl airframe from the paper's
        Eq. 21 state to 50,000 ft (the reference trajectory).
    solve_min_time: The generic solver, on a ``MinTimeProblem``.
    TrajoptResult, CollocationSettings, InitialGuess, MinTimeProblem: its data types.
"""

from lucontrol_env.trajopt.bryson_f4 import solve_bryson_f4
from lucontrol_env.trajopt.climb import solve_min_time_climb
from lucontrol_env.trajopt.collocation import (
    CollocationSettings,
    InitialGuess,
    MinTimeProblem,
    TrajoptResult,
    solve_min_time,
)

__all__ = [
    "CollocationSettings",
    "InitialGuess",
    "MinTimeProblem",
    "TrajoptResult",
    "solve_bryson_f4",
    "solve_min_time",
    "solve_min_time_climb",
]
