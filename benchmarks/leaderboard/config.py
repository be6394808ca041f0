"""What a leaderboard run scores: the suites, the entries and the run's settings."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from baselines.nmpc import PRIVILEGED
from baselines.pretrained import entry_names
from lucontrol_env.tasks.point_to_point_suite import point_to_point_cases
from lucontrol_env.tasks.suites import monte_carlo, suite

SUITE_ORDER: tuple[str, ...] = (
    "table1", "table2", "robustness", "challenge", "point_to_point", "monte_carlo",
)  # fmt: skip
SUITE_TITLES = {
    "table1": "Table 1 perturbations",
    "table2": "Table 2 perturbations",
    "robustness": "Robustness (wind, aero +-30 %)",
    "challenge": "Challenge tasks",
    "point_to_point": "Point-to-point suite",
    "monte_carlo": "Monte-Carlo",
}
SCRIPTED_ENTRIES: tuple[str, ...] = (
    "lu1", "lu2", "lu3", "lu3-qp", "lu3-gamma", "nmpc", "open-loop",
)  # fmt: skip
#: Entries that read more than the observation, and what (marked "(preview)" on the leaderboard).
PRIVILEGED_ENTRIES: dict[str, str] = {"nmpc": PRIVILEGED}
CHUNK_SIZE = 25
HISTORY_POINTS = 400


@dataclass(frozen=True)
class LeaderboardConfig:
    """What to score.

    Attributes:
        entries: Policy specs (registered names, ``module:object``, ``.zip`` paths).
        suites: Suite names among ``SUITE_ORDER``.
        mc_n: Number of Monte-Carlo cases.
        seed: Seed of the Monte-Carlo study whose first ``mc_n`` flights the ``monte_carlo``
            suite flies (flights themselves are deterministic).
        workers: Processes (1 flies in this process).
        max_cases: Fly only the first ``max_cases`` cases of every suite (quick runs, tests).
        reference_entry: The entry learned agents are compared with in the headline.
    """

    entries: tuple[str, ...]
    suites: tuple[str, ...] = SUITE_ORDER
    mc_n: int = 100
    seed: int = 0
    workers: int = 2
    max_cases: int | None = None
    reference_entry: str = "lu3"

    def __post_init__(self) -> None:
        unknown = [s for s in self.suites if s not in SUITE_ORDER]
        if unknown:
            raise ValueError(f"unknown suites {unknown}; allowed: {', '.join(SUITE_ORDER)}")
        if self.mc_n < 0:
            raise ValueError(f"mc_n must be >= 0; got {self.mc_n}")
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1; got {self.workers}")
        if not self.entries:
            raise ValueError("no entries to score")
        if len(set(self.entries)) != len(self.entries):
            raise ValueError(f"duplicate entries in {list(self.entries)}")


def default_entries() -> list[str]:
    """The scripted controllers and every shipped pretrained agent (not the aliases; a family of
    one agent per task as one entry, not its members)."""
    return list(SCRIPTED_ENTRIES) + entry_names()


def suite_cases(cfg: LeaderboardConfig) -> dict[str, list[Any]]:
    """The ``lucontrol_env.tasks.suites.Case`` list of every configured suite."""
    out: dict[str, list[Any]] = {}
    for name in cfg.suites:
        if name == "point_to_point":
            cases = point_to_point_cases()
        else:
            cases = monte_carlo(cfg.mc_n, cfg.seed) if name == "monte_carlo" else list(suite(name))
        out[name] = cases[: cfg.max_cases] if cfg.max_cases is not None else cases
    return out
