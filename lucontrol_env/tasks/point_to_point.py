"""The Eq. 37 point-to-point tasks: the paper's three Challenge manoeuvres and their reference builder.

A task starts in trimmed level flight at ``(h0, M0)`` and steers altitude, velocity and pitch to
``(hf, Mf)`` and the trim pitch there along Eq. 37 (``y*(t) = (y0 - yf) exp(-t / tau) + yf``).
"""

from __future__ import annotations

import numpy as np

from lucontrol_env.model.airframe import Airframe
from lucontrol_env.model.atmosphere import speed_of_sound_fps
from lucontrol_env.model.trim import solve_trim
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

TASK_LIMITS = {
    "h0_ft": (0.0, 60000.0),
    "hf_ft": (0.0, 60000.0),
    "mach0": (0.2, 2.5),
    "machf": (0.2, 2.5),
    "tau_h_s": (0.0, 600.0),
    "tau_v_s": (0.0, 600.0),
    "tau_theta_s": (0.01, 600.0),
    "duration_s": (1.0, 1200.0),
}


def _check_task(params: dict[str, float]) -> dict[str, float]:
    clean = {}
    for key, (lo, hi) in TASK_LIMITS.items():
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
