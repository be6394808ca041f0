"""Named scenario suites: the paper's test cases as data, and a Monte-Carlo generator.

A ``Case`` is one flight: an env id plus the truth-model options (initial-state perturbation,
wind, aerodynamic scale). Suites (``SUITES``):

* ``table1`` - the paper's Table 1 initial-state perturbations on ``LuClimb-v0`` (controllers I, II);
* ``table2`` - Table 2's perturbations (controller III), including the extreme ones;
* ``robustness`` - Sec. V: the wind of Eq. 32, aero +30 %, aero -30 % (nominal initial state);
* ``challenge`` - the three Eq. 37 tasks ``LuChallenge1-3-v0``, nominal.

``monte_carlo`` gives the flights of the Monte-Carlo study (``lucontrol montecarlo``) as cases:
the paper's randomisation (``lucontrol_env.tasks.scenarios.PAPER_RANDOMISATION``: V +-80 ft/s,
alpha and theta +-5 deg, q +-8 deg/s, h 0..1000 ft, the wind with probability 1/2, one aero factor
in [0.7, 1.3]) drawn with each flight's own seed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lucontrol_env.tasks.catalog import CHALLENGE_IDS, CLIMB_ID
from lucontrol_env.tasks.scenarios import (
    PAPER_RANDOMISATION,
    parse_aero_scale,
    parse_perturbation,
    study_flight_seeds,
)

CLIMB_ENV_ID = CLIMB_ID


@dataclass(frozen=True)
class Case:
    """One scenario.

    Attributes:
        env_id: Gymnasium id.
        name: Short label (the paper's wording, e.g. ``"+80 ft/s V0"``).
        perturbation: Initial-state offsets (keys of ``lucontrol_env.tasks.scenarios.PERTURBATION_KEYS``,
            display units: ft/s, deg, deg/s, ft).
        wind: ``None`` or ``"paper"`` (Eq. 32).
        aero_scale: Truth-model factor on CL, CD and Cm together.
        env_args: Task arguments of ``gym.make(env_id, **env_args)`` (e.g. the point-to-point
            task's ``h0_ft, mach0, ...``); empty for the registered tasks.
    """

    env_id: str
    name: str
    perturbation: dict[str, float] = field(default_factory=dict)
    wind: str | None = None
    aero_scale: float = 1.0
    env_args: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        parse_perturbation(self.perturbation)
        parse_aero_scale(self.aero_scale)
        if self.wind not in (None, "paper"):
            raise ValueError(f"wind must be None or 'paper'; got {self.wind!r}")

    def env_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of ``gym.make(self.env_id, **...)`` for this case."""
        kwargs: dict[str, Any] = dict(self.env_args)
        if self.perturbation:
            kwargs["perturbation"] = dict(self.perturbation)
        if self.wind is not None:
            kwargs["wind"] = self.wind
        if self.aero_scale != 1.0:
            kwargs["aero_scale"] = self.aero_scale
        return kwargs

    def as_dict(self) -> dict[str, Any]:
        """Plain dict (JSON)."""
        return {
            "env_id": self.env_id,
            "name": self.name,
            "perturbation": dict(self.perturbation),
            "wind": self.wind,
            "aero_scale": self.aero_scale,
            "env_args": dict(self.env_args),
        }


# (name, perturbation) rows, exactly the paper's tables.
_TABLE1 = (
    ("+80 ft/s V0", {"velocity_fps": 80.0}),
    ("-80 ft/s V0", {"velocity_fps": -80.0}),
    ("+5 deg alpha0", {"alpha_deg": 5.0}),
    ("-5 deg alpha0", {"alpha_deg": -5.0}),
    ("+5 deg theta0", {"theta_deg": 5.0}),
    ("-5 deg theta0", {"theta_deg": -5.0}),
    ("+8 deg/s q0", {"q_deg_s": 8.0}),
    ("-8 deg/s q0", {"q_deg_s": -8.0}),
    ("+200 ft h0", {"altitude_ft": 200.0}),
)
_TABLE2 = (
    ("+80 ft/s V0", {"velocity_fps": 80.0}),
    ("-80 ft/s V0", {"velocity_fps": -80.0}),
    ("-5 deg alpha0", {"alpha_deg": -5.0}),
    ("-20 deg alpha0", {"alpha_deg": -20.0}),
    ("+5 deg theta0", {"theta_deg": 5.0}),
    ("+50 deg theta0", {"theta_deg": 50.0}),
    ("+200 ft h0", {"altitude_ft": 200.0}),
    ("+1000 ft h0", {"altitude_ft": 1000.0}),
)
#: Table 1 rows the paper also flew with controller II.
TABLE1_CONTROLLER_II = (
    "+80 ft/s V0",
    "-80 ft/s V0",
    "-5 deg alpha0",
    "+5 deg theta0",
    "+200 ft h0",
)

SUITES: dict[str, tuple[Case, ...]] = {
    "table1": tuple(Case(CLIMB_ENV_ID, n, p) for n, p in _TABLE1),
    "table2": tuple(Case(CLIMB_ENV_ID, n, p) for n, p in _TABLE2),
    "robustness": (
        Case(CLIMB_ENV_ID, "wind (Eq. 32)", wind="paper"),
        Case(CLIMB_ENV_ID, "aero +30 %", aero_scale=1.3),
        Case(CLIMB_ENV_ID, "aero -30 %", aero_scale=0.7),
    ),
    "challenge": tuple(Case(env_id, f"task {k}") for k, env_id in CHALLENGE_IDS.items()),
}


def suite(name: str) -> tuple[Case, ...]:
    """The cases of a named suite.

    Raises:
        ValueError: On an unknown name, listing the known ones.
    """
    if name not in SUITES:
        raise ValueError(f"unknown suite {name!r}; allowed: {', '.join(sorted(SUITES))}")
    return SUITES[name]


def monte_carlo(n: int, seed: int = 0, env_id: str = CLIMB_ENV_ID) -> list[Case]:
    """The first ``n`` flights of the Monte-Carlo study with ``seed``, as cases.

    One definition with ``lucontrol montecarlo`` (``benchmarks.monte_carlo``): case i is what
    an env with ``randomisation="paper"`` (``PAPER_RANDOMISATION``) draws at a reset with
    flight i's seed (``study_flight_seeds``), so it starts where flight i of
    ``lucontrol montecarlo --seed SEED`` starts. The same ``(n, seed)`` always gives the same
    cases, and the first cases of a longer draw are those of a shorter one.

    Raises:
        ValueError: ``n`` or ``seed`` is not a non-negative integer.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n must be a non-negative integer; got {n!r}")
    cases = []
    for i, flight_seed in enumerate(study_flight_seeds(seed, n)):
        pert, wind_on, scale = PAPER_RANDOMISATION.sample(np.random.default_rng(flight_seed))
        wind = "paper" if wind_on else None
        cases.append(Case(env_id, f"mc-{seed}-{i:05d}", pert.as_dict(), wind, float(scale[0])))
    return cases
