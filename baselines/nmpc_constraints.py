"""State constraints of the NMPC policy, linearised along its prediction as rows of a QP.

Along the predicted states ``x_{k+1}`` (end of interval ``k``, flown with ``u_k``), five quantities
are kept inside limits:

    ground clearance   h_{k+1} - m(h_dot)                 >= h_ground + clearance
    angle of attack    alpha_lo <= alpha_{k+1}         <= alpha_hi
    Mach               M_{k+1} = V / a(h)              <= M_max
    load factor        n_lo <= n_{k+1} = L / (m g)     <= n_hi,   L = qbar S CL(alpha, M, delta_H)
    pitch rate         |q_{k+1}|                       <= q_max
    pitch attitude     |theta_{k+1}|                   <= theta_max

``h_dot = V sin(theta - alpha)``; the margin of a descent, ``m = tau s + s^2 / (2 a)`` with the sink
rate ``s = max(0, -h_dot)``, keeps ``tau`` seconds of sink and the height a pull-up at a constant
vertical deceleration ``a`` (``pull_up_g`` g) loses before the sink is stopped above the floor. The
first term alone makes the floor approached no faster than ``exp(-t / tau)``; the second lets a slow
descent settle onto a low reference at full speed and still pulls a fast dive out before the ground is
inside the horizon. With ``pull_up_scales_with_lift`` the pull-up is ``a k_L``, ``k_L`` the lift ratio
that the disturbance estimate shows (``lift_ratio``): a flight seen to make 72 % of the nominal
lift counts on 72 % of the pull-up. ``n`` is the nominal model's (no aerodynamic scale). Each quantity ``c(x, u)`` is linearised by
central differences, ``c(x + dx, u + du) ~ c + (dc/dx) dx + (dc/du) du``; with the condensed
sensitivities ``dx_{k+1} = G_k dv`` and ``du_k = S dv_k`` of the scaled control increments ``dv``
the row reads ``(dc/dx G_k + dc/du S E_k) dv <= limit - c``. Every row is divided by its
quantity's scale (``CONSTRAINT_SCALES``), so that a row's slack in the QP (``baselines.nmpc_qp``:
the rows already violated at the linearisation point get one each, an exact L1 penalty) is in
units of that scale.

Default limits (``StateLimits``): 25 ft above the ground with the pull-up term alone, ``a = 2 g``
scaled by the lift ratio (``tau = 0``; ``lucontrol report nmpc-ground-margin`` compares the
settings); alpha in [-20, 30] deg (the tables span
[-30, 90] deg and a flight below -30 deg has departed); Mach at most 2.4 (the tables end at 2.5);
n in [-3, 7.33] (the climb oracle's bounds); |q| at most 40 deg/s; |theta| at most 80 deg (a
flight beyond 180 deg has departed; short of energy, a tracking law would otherwise zoom over the
top to hold the altitude).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from lucontrol_env.model.airframe import G_FPS2, ModelArrays, aero_coefficients
from lucontrol_env.model.atmosphere import density_slug_ft3, speed_of_sound_fps
from lucontrol_env.model.state import IALPHA, IH, IQ, ITHETA, IV

_DEG = np.pi / 180.0
#: The constrained quantities, in the order of the compiled function's output.
QUANTITIES = ("altitude_ft", "alpha_rad", "mach", "load_factor", "q_rad_s", "theta_rad")
C_H, C_ALPHA, C_MACH, C_N, C_Q, C_THETA = range(len(QUANTITIES))
N_QUANTITIES = len(QUANTITIES)
#: Row kinds: (name, quantity, sign) with sign +1 for an upper and -1 for a lower limit.
KINDS = (
    ("ground", C_H, -1.0),
    ("alpha_low", C_ALPHA, -1.0),
    ("alpha_high", C_ALPHA, 1.0),
    ("mach_high", C_MACH, 1.0),
    ("load_factor_low", C_N, -1.0),
    ("load_factor_high", C_N, 1.0),
    ("q_low", C_Q, -1.0),
    ("q_high", C_Q, 1.0),
    ("theta_low", C_THETA, -1.0),
    ("theta_high", C_THETA, 1.0),
)
#: Row scales per quantity (a violation of one scale costs one unit of slack).
CONSTRAINT_SCALES = np.array([25.0, 2.0 * _DEG, 0.02, 0.5, 5.0 * _DEG, 5.0 * _DEG])
#: The range a lift-ratio estimate is clipped to (``lift_ratio``).
LIFT_RATIO_RANGE = (0.5, 1.0)
#: Smallest ``|n|`` of the nominal model at which the lift ratio is estimated (below, it is held).
LIFT_RATIO_MIN_LOAD_FACTOR = 0.3
#: Central-difference steps: state (V ft/s, alpha, theta, q rad, h ft, d ft), control (rad, deg).
_EPS_X = np.array([1e-2, 1e-5, 1e-5, 1e-5, 1e-2, 1.0])
_EPS_U = np.array([1e-5, 1e-3])


@dataclass(frozen=True)
class StateLimits:
    """The limits the prediction keeps (units in the names; see the module docstring).

    Attributes:
        ground_altitude_ft: The ground (the env's ``ground_altitude_ft``); ``None``: no ground row.
        ground_clearance_ft: Height above the ground the prediction stays at.
        sink_time_s: ``tau``: seconds of the present sink rate kept above the floor.
        pull_up_g: ``a / g`` of the margin's pull-up term; ``None``: no such term.
        pull_up_scales_with_lift: Scale ``a`` by the lift ratio ``k_L`` the flight is seen to
            produce (``lift_ratio``), so that a flight with less lift than the nominal model's
            counts on a gentler pull-up.
        alpha_range_deg: ``(alpha_lo, alpha_hi)``.
        mach_max: Upper Mach limit.
        load_factor_range: ``(n_lo, n_hi)``.
        q_max_deg_s: Pitch-rate limit (both signs).
        theta_max_deg: Pitch-attitude limit (both signs).
    """

    ground_altitude_ft: float | None = -35.0
    ground_clearance_ft: float = 25.0
    sink_time_s: float = 0.0
    pull_up_g: float | None = 2.0
    pull_up_scales_with_lift: bool = True
    alpha_range_deg: tuple[float, float] = (-20.0, 30.0)
    mach_max: float = 2.4
    load_factor_range: tuple[float, float] = (-3.0, 7.33)
    q_max_deg_s: float = 40.0
    theta_max_deg: float = 80.0

    def __post_init__(self) -> None:
        lo, hi = self.alpha_range_deg
        nlo, nhi = self.load_factor_range
        checks = {
            "alpha_range_deg (low < high, within the tables' [-30, 90])": -30.0 <= lo < hi <= 90.0,
            "load_factor_range (low < high)": nlo < nhi,
            "mach_max in (0, 2.5]": 0.0 < self.mach_max <= 2.5,
            "q_max_deg_s > 0": self.q_max_deg_s > 0.0,
            "theta_max_deg in (0, 180)": 0.0 < self.theta_max_deg < 180.0,
            "ground_clearance_ft >= 0": self.ground_clearance_ft >= 0.0,
            "sink_time_s >= 0": self.sink_time_s >= 0.0,
            "pull_up_g > 0 or None": self.pull_up_g is None or self.pull_up_g > 0.0,
        }
        bad = [name for name, ok in checks.items() if not ok]
        if bad:
            raise ValueError(f"invalid StateLimits: {'; '.join(bad)}; got {self!r}")

    def ground_margin(self, lift_ratio: float = 1.0) -> tuple[float, float]:
        """``(tau_s, 1 / (2 a))`` of the ground margin ``m = tau s + s^2 / (2 a)`` (s in ft/s),
        ``a = pull_up_g g``, times ``lift_ratio`` if ``pull_up_scales_with_lift``."""
        if self.pull_up_g is None:
            return self.sink_time_s, 0.0
        a_fps2 = self.pull_up_g * G_FPS2
        if self.pull_up_scales_with_lift:
            if not (LIFT_RATIO_RANGE[0] <= lift_ratio <= LIFT_RATIO_RANGE[1]):
                raise ValueError(f"lift_ratio must be in {LIFT_RATIO_RANGE}; got {lift_ratio!r}")
            a_fps2 *= lift_ratio
        return self.sink_time_s, 1.0 / (2.0 * a_fps2)

    def bounds(self) -> np.ndarray:
        """``(len(KINDS),)`` limits in internal units, ``-inf``/``inf`` where a row is off."""
        ground = -np.inf if self.ground_altitude_ft is None else self.ground_altitude_ft
        return np.array([
            ground + self.ground_clearance_ft,
            self.alpha_range_deg[0] * _DEG, self.alpha_range_deg[1] * _DEG,
            self.mach_max,
            self.load_factor_range[0], self.load_factor_range[1],
            -self.q_max_deg_s * _DEG, self.q_max_deg_s * _DEG,
            -self.theta_max_deg * _DEG, self.theta_max_deg * _DEG,
        ])  # fmt: skip


@njit(cache=True)
def nominal_load_factor(m: ModelArrays, x: np.ndarray, u: np.ndarray) -> float:
    """``n = qbar S CL(alpha, M, delta_H) / (m g)`` of the nominal model at ``(x, u)``."""
    v, h = x[IV], x[IH]
    cl, _, _ = aero_coefficients(m, x[IALPHA], v / speed_of_sound_fps(h), u[0])
    return 0.5 * density_slug_ft3(h) * v * v * m.wing_area_ft2 * cl / (m.mass_slug * G_FPS2)


def lift_ratio(load_factor: float, drift_alpha_rad_s: float, v_fps: float) -> float | None:
    """The lift ratio ``k_L`` (true lift over the nominal model's) that the alpha row's drift shows.

    With ``alpha_dot = q - (k_L L + T sin(alpha) - m g cos(gamma)) / (m V)``, a prediction on the
    nominal model (``k_L = 1``) misses ``alpha_dot`` by ``w_alpha = (1 - k_L) L / (m V)
    = (1 - k_L) n g / V``, so ``k_L = 1 - w_alpha V / (n g)``, clipped to ``LIFT_RATIO_RANGE``
    (in a push-over, ``n < 0``, as in a pull-up). Returns ``None`` where
    ``|n| < LIFT_RATIO_MIN_LOAD_FACTOR`` (too little lift to tell).
    """
    if not (
        abs(load_factor) >= LIFT_RATIO_MIN_LOAD_FACTOR and np.isfinite(drift_alpha_rad_s * v_fps)
    ):
        return None
    k_l = 1.0 - drift_alpha_rad_s * v_fps / (load_factor * G_FPS2)
    return float(np.clip(k_l, *LIFT_RATIO_RANGE))


@njit(cache=True, inline="always")
def _quantities(m: ModelArrays, x: np.ndarray, u: np.ndarray, tau_s: float, inv_2a: float,
                out: np.ndarray) -> None:  # fmt: skip
    v, h = x[IV], x[IH]
    sink = max(0.0, -v * np.sin(x[ITHETA] - x[IALPHA]))
    out[C_H] = h - sink * (tau_s + inv_2a * sink)
    out[C_ALPHA] = x[IALPHA]
    out[C_MACH] = v / speed_of_sound_fps(h)
    out[C_N] = nominal_load_factor(m, x, u)
    out[C_Q] = x[IQ]
    out[C_THETA] = x[ITHETA]


@njit(cache=True)
def linearise_quantities(m: ModelArrays, states: np.ndarray, controls: np.ndarray, tau_s: float,
                         inv_2a: float, value: np.ndarray, d_x: np.ndarray,
                         d_u: np.ndarray) -> None:  # fmt: skip
    """For each node ``k``: ``value[k]`` (Q,) the quantities at ``(states[k + 1], controls[k])``,
    ``d_x[k]`` (Q, 6) and ``d_u[k]`` (Q, 2) their central-difference gradients."""
    nq = value.shape[1]
    plus, minus = np.empty(nq), np.empty(nq)
    z, zp = np.empty(8), np.empty(8)  # (x, u) stacked, and its perturbed copy
    eps = np.concatenate((_EPS_X, _EPS_U))
    for k in range(controls.shape[0]):
        z[:6], z[6:] = states[k + 1], controls[k]
        _quantities(m, z[:6], z[6:], tau_s, inv_2a, value[k])
        for j in range(8):
            zp[:] = z
            zp[j] = z[j] + eps[j]
            _quantities(m, zp[:6], zp[6:], tau_s, inv_2a, plus)
            zp[j] = z[j] - eps[j]
            _quantities(m, zp[:6], zp[6:], tau_s, inv_2a, minus)
            grad = d_x[k, :, j] if j < 6 else d_u[k, :, j - 6]
            for i in range(nq):
                grad[i] = (plus[i] - minus[i]) / (2.0 * eps[j])


def constraint_rows(
    m: ModelArrays,
    states: np.ndarray,
    controls: np.ndarray,
    sensitivity: np.ndarray,
    control_scale: np.ndarray,
    limits: np.ndarray,
    ground_margin: tuple[float, float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The linearised rows ``A dv <= b`` (scaled; see the module docstring).

    Args:
        m: Nominal model arrays.
        states: Predicted states ``(N + 1, 6)``.
        controls: Controls ``(N, 2)``.
        sensitivity: ``G_k = d x_{k+1} / d v``, ``(N, 6, 2N)``.
        control_scale: Controls per unit of ``v`` (2,).
        limits: ``StateLimits.bounds()``.
        ground_margin: ``StateLimits.ground_margin()``.

    Returns:
        ``(a, b, kind)``: rows ``(R, 2N)``, right-hand sides ``(R,)`` and each row's kind
        (index into ``KINDS``), for the finite limits only.
    """
    n = controls.shape[0]
    value = np.empty((n, N_QUANTITIES))
    d_x = np.empty((n, N_QUANTITIES, 6))
    d_u = np.empty((n, N_QUANTITIES, 2))
    linearise_quantities(m, states, controls, *ground_margin, value, d_x, d_u)
    grad = np.einsum("kqs,ksv->kqv", d_x, sensitivity)  # (N, Q, 2N)
    for k in range(n):
        grad[k, :, 2 * k : 2 * k + 2] += d_u[k] * control_scale
    rows, rhs, kinds = [], [], []
    for j, (_, quantity, sign) in enumerate(KINDS):
        if not np.isfinite(limits[j]):
            continue
        scale = CONSTRAINT_SCALES[quantity]
        rows.append(sign * grad[:, quantity, :] / scale)
        rhs.append(sign * (limits[j] - value[:, quantity]) / scale)
        kinds.append(np.full(n, j))
    if not rows:
        return np.zeros((0, 2 * n)), np.zeros(0), np.zeros(0, dtype=np.int64)
    return np.vstack(rows), np.concatenate(rhs), np.concatenate(kinds)
