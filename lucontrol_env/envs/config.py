"""The one owner of every environment parameter: ``FlightConfig``, built and checked once.

The single environment and the vector environment both take a ``FlightConfig`` (the vector
env's lanes all fly one); a new parameter is one field here, its check in ``FlightConfig.build``,
and, if the compiled step needs it, one field of ``FlightSetup``.
``FlightConfig.draw_episode`` picks one episode's perturbation, wind and aero scale (the
randomisation, then the reset options), for one env or for each lane of a vector env.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from lucontrol_env.model.airframe import Airframe, load_airframe
from lucontrol_env.model.state import IH, STATE_LOWER, STATE_UPPER
from lucontrol_env.model.wind import WindProfile, make_wind
from lucontrol_env.sim.action import ACTION_BOUND, N_ACTIONS
from lucontrol_env.sim.core import FlightSetup
from lucontrol_env.sim.kernel import GROUND_ALTITUDE_FT
from lucontrol_env.sim.observation import OBS_BOUND, OBS_DIM
from lucontrol_env.tasks.references import Reference
from lucontrol_env.tasks.scenarios import (
    Perturbation,
    RandomisationSpec,
    parse_aero_scale,
    parse_perturbation,
    parse_randomisation,
)

#: The default control interval (s): 50 Hz.
DEFAULT_CONTROL_DT_S = 0.02
#: The control intervals an env accepts (s): ``[MIN_CONTROL_DT_S, MAX_CONTROL_DT_S]``. The
#: shortest, 0.1 ms, keeps an episode of the longest reference within about a million steps.
MIN_CONTROL_DT_S = 1e-4
MAX_CONTROL_DT_S = 1.0
RENDER_MODES = ("rgb_array",)
#: Keys of ``reset(options=...)`` that set one episode's scenario.
EPISODE_OPTION_KEYS = ("perturbation", "wind", "aero_scale")
#: What ``randomisation`` draws at every reset (so it cannot be given as well).
RANDOMISED_ARGUMENTS = ("perturbation", "wind", "aero_scale")
_DEG = np.pi / 180.0


def check_control_dt(control_dt_s: Any) -> float:
    """A control interval in [``MIN_CONTROL_DT_S``, ``MAX_CONTROL_DT_S``] s, as a float.

    Raises:
        ValueError: Otherwise (a bool, a non-number, out of range), saying what is allowed.
    """
    message = (
        f"control_dt_s must be a number of seconds in [{MIN_CONTROL_DT_S:g}, "
        f"{MAX_CONTROL_DT_S:g}]; got {control_dt_s!r}"
    )
    if isinstance(control_dt_s, (bool, np.bool_, str, bytes)):
        raise ValueError(message)
    try:
        dt = float(control_dt_s)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ValueError(message) from exc
    if not (np.isfinite(dt) and MIN_CONTROL_DT_S <= dt <= MAX_CONTROL_DT_S):
        raise ValueError(message)
    return dt


def check_seed(seed: Any) -> int | None:
    """A reset seed: ``None`` or a non-negative integer (Python or NumPy), as an int.

    Raises:
        ValueError: Otherwise (a bool, a float such as 1.0, a negative number), saying what is
            allowed.
    """
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be None or a non-negative integer; got {seed!r}")
    return int(seed)


def vector_reset_seeds(seed: Any, n: int) -> list[int | None]:
    """The seeds of a vector env's ``n`` environments: from ``None`` (none), one integer ``s``
    (environment i gets ``s + i``, Gymnasium's convention) or one seed per environment.

    Raises:
        ValueError: On anything else (a float, a bool, a seed that is not a non-negative
            integer, a list of another length), naming the value and what is allowed.
    """
    allowed = (
        f"seed must be None, a non-negative integer (environment i gets seed + i) or a list of "
        f"{n} seeds (None or non-negative integers)"
    )
    if seed is None:
        return [None] * n
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
        if seed < 0:
            raise ValueError(f"{allowed}; got {seed!r}")
        return [int(seed) + i for i in range(n)]
    if not isinstance(seed, (list, tuple, np.ndarray)):
        raise ValueError(f"{allowed}; got {seed!r:.80}")
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"{allowed}; got {len(seeds)} seeds")
    for i, s in enumerate(seeds):
        if s is not None and (
            isinstance(s, (bool, np.bool_)) or not isinstance(s, (int, np.integer)) or s < 0
        ):
            raise ValueError(f"{allowed}; seed {i} is {s!r}")
    return [None if s is None else int(s) for s in seeds]


def check_randomised_arguments(randomisation: Any, given: Mapping[str, Any]) -> None:
    """Refuse an explicit perturbation, wind or aero scale beside a randomisation (which draws
    them at every reset and would drop them).

    Raises:
        ValueError: Naming the arguments and what to do instead.
    """
    clash = [k for k in RANDOMISED_ARGUMENTS if given.get(k) is not None]
    if randomisation is not None and clash:
        raise ValueError(
            f"randomisation={randomisation!r} draws the perturbation, wind and aero scale of every "
            f"episode, so {', '.join(clash)} cannot be given too; drop them, or pass them per "
            "episode as reset(options=...)"
        )


def parse_ground(ground_altitude_ft: Any) -> float | None:
    """Check the ``ground_altitude_ft`` option: a finite altitude in ft, or ``None`` (no ground).

    Raises:
        ValueError: If it is neither, or lies outside the state envelope's altitude range.
    """
    if ground_altitude_ft is None:
        return None
    lo, hi = float(STATE_LOWER[IH]), float(STATE_UPPER[IH])
    message = (
        f"ground_altitude_ft must be a number of ft in [{lo:g}, {hi:g}] or None (no ground); "
        f"got {ground_altitude_ft!r}"
    )
    try:
        value = float(ground_altitude_ft)
    except (TypeError, ValueError) as exc:
        raise ValueError(message) from exc
    if not (np.isfinite(value) and lo <= value <= hi):
        raise ValueError(message)
    return value


def ground_param(ground_altitude_ft: float | None) -> float:
    """The compiled step's ground in ft: ``-inf`` for no ground."""
    return -np.inf if ground_altitude_ft is None else float(ground_altitude_ft)


def _positive_or_zero(value: float | None, name: str) -> float:
    if value is None:
        return 0.0
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a positive number or None; got {value!r}") from exc
    if not np.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be a positive number or None; got {value!r}")
    return v


@dataclass(frozen=True)
class FlightConfig:
    """Everything one environment flies, checked (build it with ``build``).

    Attributes:
        reference: The reference trajectory (and nominal initial state).
        airframe: Model tables and actuator limits.
        control_dt_s: Control interval (s).
        perturbation: Offsets of the initial state.
        wind: The wind profile (none, the paper's Eq. 32, or a table).
        aero_scale: Truth-model factors on CL, CD, Cm (3,).
        randomisation: Drawn at every reset, or ``None``.
        render_mode: ``None`` or ``"rgb_array"``.
        rate_limit_rad_s: Stabilator rate limit (rad/s); 0: none.
        engine_lag_s: Engine time constant (s); 0: none.
        ground_altitude_ft: The ground (ft), or ``None`` for none.
    """

    reference: Reference
    airframe: Airframe
    control_dt_s: float
    perturbation: Perturbation
    wind: WindProfile
    aero_scale: np.ndarray
    randomisation: RandomisationSpec | None
    render_mode: str | None
    rate_limit_rad_s: float
    engine_lag_s: float
    ground_altitude_ft: float | None

    @classmethod
    def build(
        cls,
        reference: Reference,
        *,
        perturbation: dict | Perturbation | None = None,
        wind: Any = None,
        aero_scale: Any = None,
        control_dt_s: float = DEFAULT_CONTROL_DT_S,
        randomisation: Any = None,
        render_mode: str | None = None,
        stabilator_rate_limit_deg_s: float | None = None,
        engine_lag_s: float | None = None,
        ground_altitude_ft: float | None = GROUND_ALTITUDE_FT,
        airframe: Airframe | None = None,
    ) -> FlightConfig:
        """Check every argument (the env classes' arguments, documented there) and build the config.

        Raises:
            ValueError: On a bad argument, saying what is allowed.
        """
        if not isinstance(reference, Reference):
            raise ValueError(f"reference must be a Reference; got {type(reference).__name__}")
        dt = check_control_dt(control_dt_s)
        check_randomised_arguments(
            randomisation, {"perturbation": perturbation, "wind": wind, "aero_scale": aero_scale}
        )
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be None or 'rgb_array'; got {render_mode!r}")
        return cls(
            reference=reference,
            airframe=airframe or load_airframe(),
            control_dt_s=dt,
            perturbation=parse_perturbation(perturbation),
            wind=make_wind(wind),
            aero_scale=parse_aero_scale(aero_scale),
            randomisation=parse_randomisation(randomisation),
            render_mode=render_mode,
            rate_limit_rad_s=_positive_or_zero(
                stabilator_rate_limit_deg_s, "stabilator_rate_limit_deg_s"
            )
            * _DEG,
            engine_lag_s=_positive_or_zero(engine_lag_s, "engine_lag_s"),
            ground_altitude_ft=parse_ground(ground_altitude_ft),
        )

    @property
    def max_episode_steps(self) -> int:
        """Steps to the end of the reference."""
        return int(np.ceil(self.reference.duration_s / self.control_dt_s - 1e-9))

    def flight_setup(self, max_steps: int | None = None) -> FlightSetup:
        """The flight core's shared parameters (truncation at ``max_steps``, default the end of
        the reference)."""
        return FlightSetup(
            control_dt_s=self.control_dt_s,
            max_steps=self.max_episode_steps if max_steps is None else int(max_steps),
            rate_limit_rad_s=self.rate_limit_rad_s,
            engine_lag_s=self.engine_lag_s,
            ground_ft=ground_param(self.ground_altitude_ft),
        )

    def draw_episode(
        self, rng: Any, options: Mapping[str, Any]
    ) -> tuple[Perturbation, WindProfile, np.ndarray]:
        """One episode's perturbation, wind and aero scale: the configured ones, or a draw of the
        randomisation from ``rng``; then ``options`` (keys of ``EPISODE_OPTION_KEYS``) override.

        ``rng`` is only called with a randomisation (it may be a callable returning the generator,
        so that a lane's generator is loaded only when it is drawn from).
        """
        pert, wind, scale = self.perturbation, self.wind, self.aero_scale
        if self.randomisation is not None:
            generator = rng() if callable(rng) else rng
            pert, wind_on, scale = self.randomisation.sample(generator)
            wind = make_wind("paper" if wind_on else None)
        if "perturbation" in options:
            pert = parse_perturbation(options["perturbation"])
        if "wind" in options:
            wind = make_wind(options["wind"])
        if "aero_scale" in options:
            scale = parse_aero_scale(options["aero_scale"])
        return pert, wind, scale


def single_spaces() -> tuple[spaces.Box, spaces.Box]:
    """One aircraft's observation space (float32, ``OBS_DIM``, within +-``OBS_BOUND``) and action
    space (float32 [-1, 1]^2)."""
    return (
        spaces.Box(-OBS_BOUND, OBS_BOUND, shape=(OBS_DIM,), dtype=np.float32),
        spaces.Box(-ACTION_BOUND, ACTION_BOUND, shape=(N_ACTIONS,), dtype=np.float32),
    )


def check_options(options: Any, allowed: tuple[str, ...]) -> dict[str, Any]:
    """``reset`` options as a dict with keys among ``allowed``.

    Raises:
        ValueError: If ``options`` is not a mapping or has other keys.
    """
    if options is not None and not isinstance(options, Mapping):
        raise ValueError(
            f"reset options must be one dict with keys among {list(allowed)} (not one per "
            f"environment); got a {type(options).__name__}: {options!r:.80}"
        )
    options = dict(options or {})
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise ValueError(f"unknown reset options {unknown}; allowed: {list(allowed)}")
    return options
