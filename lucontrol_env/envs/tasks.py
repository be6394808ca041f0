"""The task environments: each builds its reference and hands it to ``LuFlightEnv``."""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np

from lucontrol_env.envs.config import FlightConfig
from lucontrol_env.envs.flight_env import LuFlightEnv
from lucontrol_env.model.airframe import Airframe, load_airframe
from lucontrol_env.tasks.catalog import CLIMB_ID, POINT_TO_POINT_ID, challenge_env_id
from lucontrol_env.tasks.climb_data import load_climb_reference
from lucontrol_env.tasks.point_to_point import CHALLENGE_TASKS, TASK_LIMITS, build_point_to_point

__all__ = ["CHALLENGE_TASKS", "LuChallengeEnv", "LuClimbEnv", "LuPointToPointEnv"]


def _scenario_options() -> tuple[str, ...]:
    """Keyword arguments every task env passes on to ``LuFlightEnv`` (all but the reference)."""
    params = inspect.signature(FlightConfig.build).parameters
    return tuple(name for name in params if name not in ("cls", "reference"))


class UnknownArgumentError(TypeError, ValueError):
    """An env was given a keyword argument it does not take.

    A ``TypeError``, as Python raises for an unexpected keyword (TorchRL's ``GymEnv`` drops its
    optional arguments on it), and a ``ValueError``, as every other bad env argument.
    """


def _check_options(
    env_name: str, kwargs: dict[str, Any], task_args: tuple[str, ...] = ()
) -> Airframe:
    """Refuse unknown keyword arguments (``UnknownArgumentError`` listing the allowed ones);
    return the airframe."""
    allowed = _scenario_options()
    unknown = sorted(set(kwargs) - set(allowed))
    if unknown:
        raise UnknownArgumentError(
            f"unknown argument(s) {unknown} for {env_name}; allowed: {sorted(task_args + allowed)} "
            # Python's own wording, which TorchRL's GymEnv looks for to drop its optional arguments
            f"({env_name} got an unexpected keyword argument {unknown[0]!r})"
        )
    airframe = kwargs.get("airframe")
    if airframe is None:
        return load_airframe()
    if not isinstance(airframe, Airframe):
        raise ValueError(
            f"airframe must be an Airframe (lucontrol_env.model.airframe.load_airframe()); "
            f"got {type(airframe).__name__}"
        )
    return airframe


class LuPointToPointEnv(LuFlightEnv):
    """Point-to-point manoeuvre on Eq. 37 references for altitude, velocity and pitch.

    The sections not given here (action, observation, rewards, episode end, the scenario
    arguments, version history) are ``LuFlightEnv``'s.

    ## Description

    Fly from one trimmed level-flight point to another along Eq. 37's references,
    y(t) = (y0 - yf) exp(-t / tau) + yf, for altitude (``tau_h_s``), velocity (``tau_v_s``) and
    pitch (``tau_theta_s``, from the start trim pitch to the final trim pitch); a time constant of
    0 makes that reference constant at its final value. The paper's Challenge tasks are three
    such tasks (``LuChallengeEnv``); ``lucontrol oracle`` computes the best achievable flight of
    any of them.

    ## Starting State

    Trimmed level flight at ``h0_ft``, ``mach0`` (an untrimmable start is refused with the reason),
    plus ``perturbation`` or a draw of ``randomisation``.

    ## Arguments

    - ``h0_ft``, ``mach0``: start, in [0, 60,000] ft and Mach [0.2, 2.5] (default 9,800 ft,
      Mach 0.5).
    - ``hf_ft``, ``machf``: target, in the same ranges (default 10,000 ft, Mach 0.5).
    - ``tau_h_s``, ``tau_v_s``: Eq. 37 time constants in [0, 600] s (default 1.5 s and 0).
    - ``tau_theta_s``: pitch time constant in [0.01, 600] s (default 20 s).
    - ``duration_s``: episode length in [1, 1,200] s (default 60 s).
    - ``**kwargs``: the scenario arguments of ``LuFlightEnv`` (perturbation, wind, aero_scale, ...).
    """

    def __init__(
        self,
        h0_ft: float = 9800.0,
        mach0: float = 0.5,
        hf_ft: float = 10000.0,
        machf: float = 0.5,
        tau_h_s: float = 1.5,
        tau_v_s: float = 0.0,
        tau_theta_s: float = 20.0,
        duration_s: float = 60.0,
        **kwargs: Any,
    ) -> None:
        airframe = _check_options(POINT_TO_POINT_ID, kwargs, tuple(TASK_LIMITS))
        reference = build_point_to_point(
            airframe, h0_ft=h0_ft, mach0=mach0, hf_ft=hf_ft, machf=machf, tau_h_s=tau_h_s,
            tau_v_s=tau_v_s, tau_theta_s=tau_theta_s, duration_s=duration_s,
        )  # fmt: skip
        kwargs["airframe"] = airframe
        super().__init__(reference, **kwargs)


class LuChallengeEnv(LuFlightEnv):
    """One of the paper's three AIAA Controls Design Challenge tasks (Sec. VI).

    The sections not given here are ``LuFlightEnv``'s.

    ## Description

    One of the three manoeuvres of the 1991-92 AIAA Controls Design Challenge, flown on Eq. 37
    references (``LuPointToPointEnv`` with fixed arguments,
    ``lucontrol_env.tasks.point_to_point.CHALLENGE_TASKS``):

    1. from 9,800 ft, Mach 0.5: climb 200 ft (tau_h 1.5 s) and hold Mach, 60 s;
    2. the same from 39,800 ft, Mach 1.4, 60 s;
    3. accelerate from Mach 0.5 to 1.4 at 30,000 ft (tau_V 20 s) and hold altitude, 120 s.

    Pitch runs from the start trim pitch to the final trim pitch with tau_theta 20 s (the paper
    starts at 5 deg, its own model's trim; this model trims at 13 deg at 30,000 ft / Mach 0.5,
    and 5 deg there would start task 3 on a -8 deg flight path). The Challenge's limits are
    +-50 ft of altitude and +-0.01 Mach (``info["episode_metrics"]["within_challenge_limits"]``).

    ## Starting State

    Trimmed level flight at the task's start, plus ``perturbation`` or a draw of
    ``randomisation``.

    ## Arguments

    - ``task``: 1, 2 or 3 (each registered as its own id, ``LuChallenge1-v0`` ...).
    - ``**kwargs``: the scenario arguments of ``LuFlightEnv`` (perturbation, wind, aero_scale, ...).
    """

    def __init__(self, task: int = 1, **kwargs: Any) -> None:
        if isinstance(task, bool) or not (
            isinstance(task, (int, np.integer)) and task in CHALLENGE_TASKS
        ):
            raise ValueError(f"task must be one of {sorted(CHALLENGE_TASKS)}; got {task!r}")
        task = int(task)
        airframe = _check_options(challenge_env_id(task), kwargs, ("task",))
        reference = build_point_to_point(
            airframe, name=f"challenge-{task}", **CHALLENGE_TASKS[task]
        )
        kwargs["airframe"] = airframe
        self.task = task
        super().__init__(reference, **kwargs)


class LuClimbEnv(LuFlightEnv):
    """Track the minimum time-to-climb from Eq. 21's state (sea level, 400 ft/s) to 50,000 ft.

    The sections not given here are ``LuFlightEnv``'s.

    ## Description

    Track the minimum-time climb from Eq. 21's state (sea level, 400 ft/s, alpha = theta = 5 deg)
    to 50,000 ft: the shipped reference (``lucontrol_env/data/climb_reference.npz``, 65.9 s, made
    by ``lucontrol trajopt``) of the paper's Sec. V, with its optimal controls u*(t) (the
    ``open-loop`` policy replays them). Every reference entry is defined (the mask is all ones);
    Lu's controllers track h and theta.

    ## Starting State

    Eq. 21's state plus ``perturbation`` (the paper's Tables 1-2) or a draw of ``randomisation``.

    ## Arguments

    - ``**kwargs``: the scenario arguments of ``LuFlightEnv`` (perturbation, wind, aero_scale, ...).
    """

    def __init__(self, **kwargs: Any) -> None:
        _check_options(CLIMB_ID, kwargs)
        super().__init__(load_climb_reference(), **kwargs)
