"""The task environments: each builds its reference and hands it to :class:`LuFlightEnv`."""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np

from lucontrol_env.envs.config import FlightConfig
from lucontrol_env.envs.flight_env import LuFlightEnv
from lucontrol_env.model.airframe import Airframe, load_airframe
from lucontrol_env.model.atmosphere import speed_of_sound_fps
from lucontrol_env.model.trim import solve_trim
from lucontrol_env.tasks.catalog import CLIMB_ID, POINT_TO_POINT_ID, challenge_env_id
from lucontrol_env.tasks.climb_data import load_climb_reference
from lucontrol_env.tasks.references import Reference, point_to_point_reference

_DEG = np.pi / 180.0
#: The paper starts every Challenge task at 5 deg pitch (Sec. VI), its model's trim at the start.
#: Our model trims elsewhere (13 deg at 30,000 ft, Mach 0.5), and 5 deg would start task 3 on a
#: -8 deg flight path, so every task starts in trimmed level flight (pitch = trim angle of attack).
PAPER_THETA0_DEG = 5.0

#: The paper's three Challenge manoeuvres (Sec. VI); durations are this project's choice.
CHALLENGE_TASKS: dict[int, dict[str, float]] = {
    1: dict(h0_ft=9800.0, mach0=0.5, hf_ft=10000.0, machf=0.5, tau_h_s=1.5, tau_v_s=0.0,
            tau_theta_s=20.0, duration_s=60.0),
    2: dict(h0_ft=39800.0, mach0=1.4, hf_ft=40000.0, machf=1.4, tau_h_s=1.5, tau_v_s=0.0,
            tau_theta_s=20.0, duration_s=60.0),
    3: dict(h0_ft=30000.0, mach0=0.5, hf_ft=30000.0, machf=1.4, tau_h_s=0.0, tau_v_s=20.0,
            tau_theta_s=20.0, duration_s=120.0),
}  # fmt: skip

_LIMITS = {
    "h0_ft": (0.0, 60000.0),
    "hf_ft": (0.0, 60000.0),
    "mach0": (0.2, 2.5),
    "machf": (0.2, 2.5),
    "tau_h_s": (0.0, 600.0),
    "tau_v_s": (0.0, 600.0),
    "tau_theta_s": (0.01, 600.0),
    "duration_s": (1.0, 1200.0),
}


def _scenario_options() -> tuple[str, ...]:
    """Keyword arguments every task env passes on to :class:`LuFlightEnv` (all but the reference)."""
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
    """Refuse unknown keyword arguments (:class:`UnknownArgumentError` listing the allowed ones);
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


def _check_task(params: dict[str, float]) -> dict[str, float]:
    clean = {}
    for key, (lo, hi) in _LIMITS.items():
        try:
            v = float(params[key])
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{key} must be a number; got {params[key]!r}") from exc
        if not (np.isfinite(v) and lo <= v <= hi):
            raise ValueError(f"{key}={params[key]!r} is outside the allowed range [{lo:g}, {hi:g}]")
        clean[key] = v
    if clean["h0_ft"] != clean["hf_ft"] and clean["tau_h_s"] == 0.0:
        raise ValueError("tau_h_s must be positive when hf_ft differs from h0_ft")
    if clean["mach0"] != clean["machf"] and clean["tau_v_s"] == 0.0:
        raise ValueError("tau_v_s must be positive when machf differs from mach0")
    return clean


_TRIM_CACHE: dict[tuple, tuple[float, float, float, float]] = {}
_TRIM_CACHE_SIZE = 256


def _trim(airframe: Airframe, altitude_ft: float, mach: float) -> tuple[float, float, float, float]:
    """Level trim of ``airframe`` at the point, cached by the tables' hash and the limits.

    Returns:
        ``(alpha_deg, theta_deg, stabilator_deg, throttle_deg)``.

    Raises:
        ValueError: If the airframe has no level trim there.
    """
    key = (
        altitude_ft, mach, airframe.tables_sha256, airframe.weight_lbf, airframe.wing_area_ft2,
        airframe.stabilator_min_deg, airframe.stabilator_max_deg, airframe.throttle_min_deg,
        airframe.throttle_max_deg,
    )  # fmt: skip
    if key not in _TRIM_CACHE:
        result = solve_trim(airframe, altitude_ft, mach)
        if not result.feasible:
            raise ValueError(
                f"no trimmed level flight at {altitude_ft:g} ft, Mach {mach:g}: {result.message}"
            )
        if len(_TRIM_CACHE) >= _TRIM_CACHE_SIZE:
            _TRIM_CACHE.pop(next(iter(_TRIM_CACHE)))
        _TRIM_CACHE[key] = (
            result.alpha_deg, result.theta_deg, result.stabilator_deg, result.throttle_deg
        )  # fmt: skip
    return _TRIM_CACHE[key]


def build_point_to_point(
    airframe: Airframe, *, name: str = "point-to-point", **task: float
) -> Reference:
    """Eq. 37 reference from trimmed flight at ``(h0, M0)`` to ``(hf, Mf)``.

    The aircraft starts in trimmed level flight at ``(h0, M0)`` (trim angle of attack = pitch, trim
    controls, zero pitch rate; see ``PAPER_THETA0_DEG`` for the paper's 5 deg); pitch is steered from
    the start trim pitch to the trim pitch of ``(hf, Mf)``
    with ``tau_theta_s``; velocity runs from ``M0 a(h0)`` to ``Mf a(hf)`` with ``tau_v_s`` (constant
    when the Mach numbers agree); altitude from ``h0`` to ``hf`` with ``tau_h_s``.
    """
    p = _check_task(task)
    a0, th0, stab0, thr0 = _trim(airframe, p["h0_ft"], p["mach0"])
    _, thf, _, _ = _trim(airframe, p["hf_ft"], p["machf"])
    v0 = p["mach0"] * float(speed_of_sound_fps(p["h0_ft"]))
    vf = p["machf"] * float(speed_of_sound_fps(p["hf_ft"])) if p["machf"] != p["mach0"] else v0
    return point_to_point_reference(
        name=name,
        altitude0_ft=p["h0_ft"],
        altitudef_ft=p["hf_ft"],
        velocity0_fps=v0,
        velocityf_fps=vf,
        theta0_rad=th0 * _DEG,
        thetaf_rad=thf * _DEG,
        tau_h_s=p["tau_h_s"],
        tau_v_s=p["tau_v_s"],
        tau_theta_s=p["tau_theta_s"],
        duration_s=p["duration_s"],
        initial_alpha_rad=a0 * _DEG,
        initial_control=np.array([stab0 * _DEG, thr0]),
        metadata={"task": p, "tables_sha256": airframe.tables_sha256},
    )


class LuPointToPointEnv(LuFlightEnv):
    """Point-to-point manoeuvre on Eq. 37 references for altitude, velocity and pitch.

    Args:
        h0_ft, mach0: Start (trimmed level flight).
        hf_ft, machf: Target.
        tau_h_s, tau_v_s, tau_theta_s: Eq. 37 time constants (0 for a constant reference).
        duration_s: Episode length.
        **kwargs: Scenario options of :class:`LuFlightEnv` (perturbation, wind, aero_scale, ...).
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
        airframe = _check_options(POINT_TO_POINT_ID, kwargs, tuple(_LIMITS))
        reference = build_point_to_point(
            airframe, h0_ft=h0_ft, mach0=mach0, hf_ft=hf_ft, machf=machf, tau_h_s=tau_h_s,
            tau_v_s=tau_v_s, tau_theta_s=tau_theta_s, duration_s=duration_s,
        )  # fmt: skip
        kwargs["airframe"] = airframe
        super().__init__(reference, **kwargs)


class LuChallengeEnv(LuFlightEnv):
    """One of the paper's three AIAA Controls Design Challenge tasks (Sec. VI).

    1: from 9,800 ft, Mach 0.5, climb 200 ft (tau_h 1.5 s), hold Mach.
    2: the same from 39,800 ft, Mach 1.4.
    3: accelerate from Mach 0.5 to 1.4 at 30,000 ft (tau_V 20 s), hold altitude.
    Pitch runs from the start trim pitch (the paper: 5 deg) to the final trim pitch with tau_theta 20 s. Limits: +-50 ft, +-0.01 Mach.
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
    """Track the minimum time-to-climb from Eq. 21's state (sea level, 400 ft/s) to 50,000 ft."""

    def __init__(self, **kwargs: Any) -> None:
        _check_options(CLIMB_ID, kwargs)
        super().__init__(load_climb_reference(), **kwargs)
