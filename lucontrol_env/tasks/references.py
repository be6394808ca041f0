"""Reference trajectories s(t), their derivatives and, where known, the reference controls u*(t).

Every reference is tabulated on a uniform time grid ``t_k = k dt`` and read by linear interpolation,
so the environments, the vector environment and the controllers share one compiled look-up. It
holds, per sample, the state reference ``s`` (6), ``s_dot`` (6), ``s_ddot`` (6), and a mask telling
which components are defined (only those can be tracked; the others carry zeros and zero error).

Two families:

* ``point_to_point_reference`` - Eq. 37, ``y*(t) = (y0 - yf) exp(-t / tau) + yf`` for altitude,
  velocity and pitch (``q* = theta*_dot``), sampled from the closed-form derivatives
  ``y*_dot = -(y0 - yf) exp(-t/tau) / tau`` and ``y*_ddot = (y0 - yf) exp(-t/tau) / tau^2``;
* ``climb_reference`` - the minimum-time climb to 50,000 ft shipped as data (all six states and
  the optimal controls u*(t)), see ``lucontrol_env.tasks.climb_data``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lucontrol_env.model.state import IH, IQ, ITHETA, IV, N_STATE
from lucontrol_env.sim.reference_lookup import _cell, reference_at


@dataclass(frozen=True)
class Reference:
    """A tabulated reference trajectory.

    Attributes:
        name: Short identifier.
        dt_s: Sample interval of the table.
        state: s(t_k), shape (K, 6), internal units.
        state_dot: s_dot(t_k), shape (K, 6).
        state_ddot: s_ddot(t_k), shape (K, 6).
        mask: Which of the six components are defined, shape (6,), float 0/1.
        control: u*(t_k) ``(stabilator_rad, throttle_deg)``, shape (K, 2), or ``None`` if unknown.
        initial_state: Nominal initial state of the aircraft (6,).
        initial_control: Controls the aircraft starts with (trim or u*(0)).
        metadata: Provenance (parameters, hashes).
    """

    name: str
    dt_s: float
    state: np.ndarray
    state_dot: np.ndarray
    state_ddot: np.ndarray
    mask: np.ndarray
    control: np.ndarray | None
    initial_state: np.ndarray
    initial_control: np.ndarray
    metadata: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        """Check shapes and values: the compiled look-ups index the samples without bounds checks.

        Raises:
            ValueError: Naming the field that is misshapen, non-finite or (``dt_s``) not positive.
        """
        try:
            dt = float(self.dt_s)
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"reference dt_s must be a number of seconds; got {self.dt_s!r}"
            ) from exc
        if not (np.isfinite(dt) and dt > 0.0):
            raise ValueError(f"reference dt_s must be positive and finite; got {self.dt_s!r}")
        shape = np.shape(self.state)
        if len(shape) != 2 or shape[0] < 2 or shape[1] != N_STATE:
            raise ValueError(f"reference state must have shape (K, {N_STATE}), K >= 2; got {shape}")
        k = shape[0]
        expected = {
            "state": (k, N_STATE),
            "state_dot": (k, N_STATE),
            "state_ddot": (k, N_STATE),
            "mask": (N_STATE,),
            "initial_state": (N_STATE,),
            "initial_control": (2,),
        }
        if self.control is not None:
            expected["control"] = (k, 2)
        for name, want in expected.items():
            value = getattr(self, name)
            if np.shape(value) != want:
                raise ValueError(f"reference {name} must have shape {want}; got {np.shape(value)}")
            if not np.all(np.isfinite(np.asarray(value, dtype=np.float64))):
                raise ValueError(f"reference {name} holds NaN or infinity")

    @property
    def duration_s(self) -> float:
        """Length of the reference, (K - 1) dt."""
        return float((self.state.shape[0] - 1) * self.dt_s)

    @property
    def time_s(self) -> np.ndarray:
        """Sample times (K,)."""
        return np.arange(self.state.shape[0]) * self.dt_s

    def at(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(s, s_dot, s_ddot)`` at time ``t_s`` (linear interpolation, ends held).

        Raises:
            ValueError: If ``t_s`` is NaN.
        """
        t_s = _check_time(t_s)
        s, sd, sdd = np.empty(N_STATE), np.empty(N_STATE), np.empty(N_STATE)
        reference_at(self.dt_s, self.state, self.state_dot, self.state_ddot, t_s, s, sd, sdd)
        return s, sd, sdd

    def control_at(self, t_s: float) -> np.ndarray:
        """u*(t) by linear interpolation; raises if the reference has no controls or t is NaN."""
        if self.control is None:
            raise ValueError(f"reference {self.name!r} has no reference controls u*(t)")
        k, w = _cell(self.dt_s, self.control.shape[0], _check_time(t_s))
        return (1.0 - w) * self.control[k] + w * self.control[k + 1]


def _check_time(t_s: float) -> float:
    t = float(t_s)
    if np.isnan(t):
        raise ValueError(f"reference time must be a number of seconds; got {t_s!r}")
    return t


def exponential_transition(
    y0: float, yf: float, tau_s: float, t_s: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. 37 and its first two time derivatives.

    Args:
        y0: Initial value.
        yf: Final value.
        tau_s: Time constant; ``0`` means a constant at ``yf``... only if ``y0 == yf``.
        t_s: Times from the start of the transition.

    Returns:
        ``(y, y_dot, y_ddot)`` arrays.
    """
    if tau_s <= 0.0:
        if y0 != yf:
            raise ValueError("a transition between different values needs a positive time constant")
        return np.full_like(t_s, yf), np.zeros_like(t_s), np.zeros_like(t_s)
    e = np.exp(-t_s / tau_s)
    dy = y0 - yf
    return dy * e + yf, -dy * e / tau_s, dy * e / tau_s**2


def point_to_point_reference(
    *,
    name: str,
    altitude0_ft: float,
    altitudef_ft: float,
    velocity0_fps: float,
    velocityf_fps: float,
    theta0_rad: float,
    thetaf_rad: float,
    tau_h_s: float,
    tau_v_s: float,
    tau_theta_s: float,
    duration_s: float,
    initial_alpha_rad: float,
    initial_control: np.ndarray,
    dt_s: float = 0.01,
    metadata: dict | None = None,
) -> Reference:
    """Eq. 37 references for altitude, velocity and pitch (and pitch rate ``q* = theta*_dot``).

    Angle of attack and down-range have no reference (masked). The aircraft starts at
    ``(V0, alpha0, theta0, 0, h0, 0)``.
    """
    t = np.arange(int(round(duration_s / dt_s)) + 1) * dt_s
    k = t.size
    s, sd, sdd = np.zeros((k, N_STATE)), np.zeros((k, N_STATE)), np.zeros((k, N_STATE))
    h, hd, hdd = exponential_transition(altitude0_ft, altitudef_ft, tau_h_s, t)
    v, vd, vdd = exponential_transition(velocity0_fps, velocityf_fps, tau_v_s, t)
    th, thd, thdd = exponential_transition(theta0_rad, thetaf_rad, tau_theta_s, t)
    s[:, IH], sd[:, IH], sdd[:, IH] = h, hd, hdd
    s[:, IV], sd[:, IV], sdd[:, IV] = v, vd, vdd
    s[:, ITHETA], sd[:, ITHETA], sdd[:, ITHETA] = th, thd, thdd
    # q* = theta*_dot; its derivative is theta*_ddot, the next derivative (for s_ddot) closed form.
    s[:, IQ], sd[:, IQ] = thd, thdd
    sdd[:, IQ] = -thdd / tau_theta_s if tau_theta_s > 0 else 0.0
    mask = np.zeros(N_STATE)
    mask[[IV, ITHETA, IQ, IH]] = 1.0
    x0 = np.array([velocity0_fps, initial_alpha_rad, theta0_rad, 0.0, altitude0_ft, 0.0])
    return Reference(
        name=name,
        dt_s=dt_s,
        state=s,
        state_dot=sd,
        state_ddot=sdd,
        mask=mask,
        control=None,
        initial_state=x0,
        initial_control=np.asarray(initial_control, dtype=np.float64),
        metadata=dict(metadata or {}),
    )
