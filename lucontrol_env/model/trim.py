"""Trimmed level flight, the level-flight envelope and linearisation about trim.

Level trim at altitude ``h`` and Mach ``M`` (``V = M a(h)``) holds ``gamma = theta - alpha = 0``
and ``q = 0`` and makes the dynamic state derivatives vanish (Eqs. 15, 16, 18):

    V_dot = 0      ->  T cos(alpha) = D                      (thrust along the body x-axis)
    alpha_dot = 0  ->  L + T sin(alpha) = W, i.e.  L + D tan(alpha) = W
    q_dot = 0      ->  Cm(alpha, M, delta_H) = 0              (thrust through the CG)

The stabilator comes from the moment balance at each alpha, alpha from the lift balance (Brent's
method, ``scipy.optimize.brentq``, on the runtime aero tables) and the throttle from inverting the
runtime thrust table for ``T = D / cos(alpha)``; the point is then checked on the runtime dynamics.
When no trim exists within the limits the limit that prevents it is named: ``"throttle_max"``
(drag above full-afterburner thrust), ``"throttle_min"``, ``"stabilator_min"`` /
``"stabilator_max"`` (moment cannot be balanced), ``"alpha_attached"`` (the lift peak of the
tables at that Mach is below the weight).

The level-flight envelope built on it is in ``lucontrol_env.model.envelope``. Linearisation takes central differences of the runtime dynamics
(``lucontrol_env.model.dynamics.state_derivative``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from lucontrol_env.model.airframe import G_FPS2, Airframe, aero_coefficients, thrust_lbf
from lucontrol_env.model.atmosphere import density_slug_ft3, speed_of_sound_fps
from lucontrol_env.model.dynamics import NOMINAL_AERO_SCALE, state_derivative
from lucontrol_env.model.state import CONTROL_NAMES, IALPHA, IQ, STATE_NAMES

_DEG = np.pi / 180.0
ALPHA_MIN_DEG = -10.0
"""Lowest angle of attack the trim search considers, deg."""
RESIDUAL_TOL = 1e-7
"""Largest scaled residual (V_dot / g, alpha_dot in rad/s, q_dot in rad/s^2) of a feasible trim."""


@dataclass(frozen=True)
class TrimResult:
    """A level-flight trim point (degrees at this edge; see ``state`` for model units).

    Attributes:
        alpha_deg: Angle of attack.
        theta_deg: Pitch angle (equal to alpha in level flight).
        stabilator_deg: Symmetric stabilator, trailing edge down positive.
        throttle_deg: Power-lever angle.
        thrust_lbf: Total thrust of both engines at the trim throttle.
        feasible: Whether level flight is possible within the limits.
        binding_limit: The limit that prevents trim (None when feasible).
        message: Human-readable summary.
        altitude_ft: Altitude of the trim point.
        mach: Mach number.
        velocity_fps: True airspeed.
        residual: Largest scaled residual left by the solver.
    """

    alpha_deg: float
    theta_deg: float
    stabilator_deg: float
    throttle_deg: float
    thrust_lbf: float
    feasible: bool
    binding_limit: str | None
    message: str
    altitude_ft: float = 0.0
    mach: float = 0.0
    velocity_fps: float = 0.0
    residual: float = 0.0

    def state(self) -> np.ndarray:
        """State ``(V_fps, alpha_rad, theta_rad, q_rad_s, h_ft, d_ft)`` at the trim point."""
        return np.array(
            [
                self.velocity_fps,
                self.alpha_deg * _DEG,
                self.theta_deg * _DEG,
                0.0,
                self.altitude_ft,
                0.0,
            ]
        )

    def control(self) -> np.ndarray:
        """Control ``(stabilator_rad, throttle_deg)`` at the trim point."""
        return np.array([self.stabilator_deg * _DEG, self.throttle_deg])


@dataclass(frozen=True)
class LinearModel:
    """``x_dot ~ A (x - x0) + B (u - u0)`` about a trim point (model units, see lucontrol_env.model.state).

    Attributes:
        a: State matrix (6, 6).
        b: Control matrix (6, 2), columns ``(stabilator_rad, throttle_deg)``.
        x0: Trim state.
        u0: Trim control.
        trim: The trim point.
        state_names: Names of the state components.
        control_names: Names of the control components.
    """

    a: np.ndarray
    b: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    trim: TrimResult
    state_names: tuple[str, ...] = STATE_NAMES
    control_names: tuple[str, ...] = CONTROL_NAMES


@dataclass(frozen=True)
class ShortPeriod:
    """Short-period mode (an eigenvalue pair ``sigma +- i omega_d``, or two real roots).

    Attributes:
        natural_frequency_rad_s: Undamped natural frequency.
        damping_ratio: Damping ratio.
        eigenvalues_real_per_s: Real parts of the mode's two eigenvalues.
        eigenvalues_imag_rad_s: Imaginary parts of the mode's two eigenvalues.
    """

    natural_frequency_rad_s: float
    damping_ratio: float
    eigenvalues_real_per_s: tuple[float, float]
    eigenvalues_imag_rad_s: tuple[float, float]

    @property
    def eigenvalues(self) -> np.ndarray:
        """The two eigenvalues as a complex array (1/s)."""
        return np.array(self.eigenvalues_real_per_s) + 1j * np.array(self.eigenvalues_imag_rad_s)

    @classmethod
    def from_eigenvalues(cls, wn: float, zeta: float, eig: np.ndarray) -> ShortPeriod:
        """Build from the frequency, damping ratio and the two (complex) eigenvalues."""
        eig = np.asarray(eig, dtype=complex)
        return cls(
            float(wn),
            float(zeta),
            (float(eig[0].real), float(eig[1].real)),
            (float(eig[0].imag), float(eig[1].imag)),
        )


def attached_alpha_limit_deg(airframe: Airframe, mach: float) -> float:
    """Angle of attack of the lift peak (stall) at ``mach`` and zero stabilator, deg.

    Args:
        airframe: The airframe.
        mach: Mach number.
    """
    grid = airframe.arrays.alpha_rad
    cl = np.array([aero_coefficients(airframe.arrays, a, mach, 0.0)[0] for a in grid])
    return float(grid[int(np.argmax(cl))] / _DEG)


def _moment_trim_stabilator(
    airframe: Airframe, alpha_rad: float, mach: float
) -> tuple[float, str | None]:
    """Stabilator (rad) zeroing Cm at ``alpha_rad`` (q = 0), or the limit it saturates on."""
    m = airframe.arrays
    lo, hi = airframe.stabilator_min_deg * _DEG, airframe.stabilator_max_deg * _DEG

    def cm(delta: float) -> float:
        return aero_coefficients(m, alpha_rad, mach, delta)[2]

    cm_lo, cm_hi = cm(lo), cm(hi)
    if cm_lo < 0.0:  # even full nose-up stabilator leaves a nose-down moment
        return lo, "stabilator_min"
    if cm_hi > 0.0:
        return hi, "stabilator_max"
    return brentq(cm, lo, hi, xtol=1e-13, rtol=1e-13), None


def _stabilator_alpha_limit(
    airframe: Airframe, mach: float, alpha_lo: float, alpha_hi: float
) -> float:
    """Lowest alpha in [alpha_lo, alpha_hi] (rad) beyond which full nose-up stabilator cannot
    hold Cm = 0 (``alpha_hi`` when it always can)."""
    m = airframe.arrays
    lim = airframe.stabilator_min_deg * _DEG

    def cm(a: float) -> float:
        return aero_coefficients(m, a, mach, lim)[2]

    nodes = m.alpha_rad[(m.alpha_rad > alpha_lo) & (m.alpha_rad < alpha_hi)]
    nodes = np.concatenate([[alpha_lo], nodes, [alpha_hi]])
    prev = nodes[0]
    if cm(prev) < 0.0:
        return alpha_lo
    for a in nodes[1:]:
        if cm(a) < 0.0:
            return brentq(cm, prev, a, xtol=1e-13)
        prev = a
    return alpha_hi


def _lift_balance(airframe: Airframe, alpha_rad: float, mach: float, qbar_s_lbf: float) -> float:
    """``(L + D tan(alpha) - W) / W`` with the moment-trim stabilator (level flight, T = D / cos)."""
    delta, _ = _moment_trim_stabilator(airframe, alpha_rad, mach)
    cl, cd, _ = aero_coefficients(airframe.arrays, alpha_rad, mach, delta)
    return (qbar_s_lbf * (cl + cd * np.tan(alpha_rad)) - airframe.weight_lbf) / airframe.weight_lbf


def solve_trim(
    airframe: Airframe, altitude_ft: float, mach: float, throttle_max_deg: float | None = None
) -> TrimResult:
    """Level-flight trim (gamma = 0, q = 0, V_dot = alpha_dot = q_dot = 0).

    With thrust along the body x-axis, ``V_dot = 0`` gives ``T = D / cos(alpha)`` and then
    ``alpha_dot = 0`` gives ``L + D tan(alpha) = W``; ``q_dot = 0`` is ``Cm(alpha, M, delta_H) = 0``.
    The stabilator is found from the moment balance at each alpha, alpha from the lift balance
    (both by Brent's method on the runtime aero tables), the throttle by inverting the runtime
    thrust table. The result is checked on the runtime dynamics
    (``lucontrol_env.model.dynamics.state_derivative``).

    Args:
        airframe: The airframe (tables and limits).
        altitude_ft: Altitude, ft.
        mach: Mach number.
        throttle_max_deg: Highest power-lever angle allowed (default the airframe's full
            afterburner; ``airframe.throttle_military_deg`` for military power).

    Returns:
        The trim point. When no level flight is possible within the limits, ``feasible`` is False,
        ``binding_limit`` names the limit (``"alpha_attached"``, ``"stabilator_min"``,
        ``"stabilator_max"``, ``"throttle_max"``, ``"throttle_min"``) and the other fields hold the
        closest point (the controls on their limits).

    Raises:
        ValueError: If ``mach`` is not positive or an argument is not finite.
    """
    if not (np.isfinite(mach) and mach > 0.0) or not np.isfinite(altitude_ft):
        raise ValueError(
            f"trim needs a positive Mach number and a finite altitude; got Mach {mach!r}, "
            f"altitude {altitude_ft!r} ft"
        )
    v_fps = float(mach * speed_of_sound_fps(altitude_ft))
    qbar_s = 0.5 * density_slug_ft3(altitude_ft) * v_fps**2 * airframe.wing_area_ft2
    alpha_lo = ALPHA_MIN_DEG * _DEG
    alpha_stall = attached_alpha_limit_deg(airframe, mach) * _DEG
    alpha_stab = _stabilator_alpha_limit(airframe, mach, alpha_lo, alpha_stall)
    alpha_hi = min(alpha_stall, alpha_stab)
    binding: str | None = None
    if _lift_balance(airframe, alpha_lo, mach, qbar_s) > 0.0:
        alpha, binding = alpha_lo, "alpha_min"
    elif _lift_balance(airframe, alpha_hi, mach, qbar_s) < 0.0:
        alpha = alpha_hi
        binding = "stabilator_min" if alpha_stab < alpha_stall else "alpha_attached"
    else:
        alpha = brentq(
            lambda a: _lift_balance(airframe, a, mach, qbar_s), alpha_lo, alpha_hi, xtol=1e-13
        )
    delta, stab_limit = _moment_trim_stabilator(airframe, alpha, mach)
    if binding is None and stab_limit is not None:
        binding = stab_limit
    cd = aero_coefficients(airframe.arrays, alpha, mach, delta)[1]
    thrust_needed = qbar_s * cd / np.cos(alpha)
    throttle, throttle_limit = _throttle_for(
        airframe, thrust_needed, altitude_ft, mach, throttle_max_deg
    )
    if binding is None:
        binding = throttle_limit
    thrust = float(thrust_lbf(airframe.arrays, throttle, altitude_ft, mach))
    x = np.array([v_fps, alpha, alpha, 0.0, altitude_ft, 0.0])
    u = np.array([delta, throttle])
    xd = state_derivative(airframe.arrays, x, u, 0.0, 0.0, NOMINAL_AERO_SCALE)
    residual = float(max(abs(xd[0]) / G_FPS2, abs(xd[IALPHA]), abs(xd[IQ])))
    feasible = binding is None and residual < RESIDUAL_TOL
    if binding is None and not feasible:
        binding = "no_solution"
    where = f"{altitude_ft:,.0f} ft, Mach {mach:.2f}"
    if feasible:
        message = (
            f"level trim at {where}: alpha {alpha / _DEG:.2f} deg, stabilator "
            f"{delta / _DEG:.2f} deg, throttle {throttle:.1f} deg ({thrust:,.0f} lbf)"
        )
    else:
        message = f"no level trim at {where}: {_explain(binding, thrust_needed, thrust)}"
    return TrimResult(
        alpha_deg=float(alpha / _DEG),
        theta_deg=float(alpha / _DEG),
        stabilator_deg=float(delta / _DEG),
        throttle_deg=float(throttle),
        thrust_lbf=thrust,
        feasible=bool(feasible),
        binding_limit=binding,
        message=message,
        altitude_ft=float(altitude_ft),
        mach=float(mach),
        velocity_fps=v_fps,
        residual=residual,
    )


def _throttle_for(
    airframe: Airframe,
    thrust_needed_lbf: float,
    altitude_ft: float,
    mach: float,
    throttle_max_deg: float | None = None,
) -> tuple[float, str | None]:
    """Power-lever angle giving ``thrust_needed_lbf`` (thrust rises monotonically with it)."""
    m = airframe.arrays
    lo = airframe.throttle_min_deg
    hi = airframe.throttle_max_deg if throttle_max_deg is None else throttle_max_deg
    t_lo, t_hi = thrust_lbf(m, lo, altitude_ft, mach), thrust_lbf(m, hi, altitude_ft, mach)
    if thrust_needed_lbf > t_hi:
        return hi, "throttle_max"
    if thrust_needed_lbf < t_lo:
        return lo, "throttle_min"
    return (
        brentq(
            lambda t: thrust_lbf(m, t, altitude_ft, mach) - thrust_needed_lbf, lo, hi, xtol=1e-12
        ),
        None,
    )


def _explain(binding: str | None, thrust_needed_lbf: float, thrust_lbf_: float) -> str:
    texts = {
        "throttle_max": (
            f"drag needs {thrust_needed_lbf:,.0f} lbf, the throttle limit gives {thrust_lbf_:,.0f} lbf"
        ),
        "throttle_min": (
            f"idle thrust {thrust_lbf_:,.0f} lbf exceeds the {thrust_needed_lbf:,.0f} lbf drag"
        ),
        "stabilator_min": "full nose-up stabilator cannot balance the pitching moment",
        "stabilator_max": "full nose-down stabilator cannot balance the pitching moment",
        "alpha_attached": "lift at the attached-flow limit (lift peak) is below the weight",
        "alpha_min": "lift exceeds the weight even at the lowest angle of attack",
    }
    return texts.get(binding or "", "the solver found no consistent trim")


def linearise(
    airframe: Airframe, altitude_ft: float, mach: float, trim: TrimResult | None = None
) -> LinearModel:
    """Jacobians ``A = df/dx``, ``B = df/du`` of the runtime dynamics about level trim.

    Central differences with steps 0.1 ft/s (V), 1e-4 rad (angles), 1e-4 rad/s (q), 1 ft (h, d),
    1e-4 rad (stabilator) and 0.01 deg (throttle). The tables are piecewise linear, so at a grid
    line the result is the average of the two neighbouring cells' slopes.

    Args:
        airframe: The airframe.
        altitude_ft: Altitude, ft.
        mach: Mach number.
        trim: A trim already solved at this point (solved here when None).

    Raises:
        ValueError: If no feasible level trim exists at the point.
    """
    trim = trim or solve_trim(airframe, altitude_ft, mach)
    if not trim.feasible:
        raise ValueError(f"cannot linearise: {trim.message}")
    x0, u0 = trim.state(), trim.control()

    def f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return state_derivative(airframe.arrays, x, u, 0.0, 0.0, NOMINAL_AERO_SCALE)

    dx = np.array([0.1, 1e-4, 1e-4, 1e-4, 1.0, 1.0])
    du = np.array([1e-4, 1e-2])
    a = np.empty((6, 6))
    b = np.empty((6, 2))
    for j in range(6):
        e = np.zeros(6)
        e[j] = dx[j]
        a[:, j] = (f(x0 + e, u0) - f(x0 - e, u0)) / (2.0 * dx[j])
    for j in range(2):
        e = np.zeros(2)
        e[j] = du[j]
        b[:, j] = (f(x0, u0 + e) - f(x0, u0 - e)) / (2.0 * du[j])
    return LinearModel(a=a, b=b, x0=x0, u0=u0, trim=trim)


def short_period(
    airframe: Airframe, altitude_ft: float, mach: float, method: str = "full"
) -> ShortPeriod:
    """Short-period natural frequency and damping ratio about level trim.

    ``method="full"``: the complex pair of largest modulus among the eigenvalues of the
    (V, alpha, theta, q, h) block of ``A`` (downrange d does not feed back). ``method="block"``:
    the (alpha, q) block, ``omega_n^2 = det``, ``zeta = -trace / (2 omega_n)`` (valid also when
    the mode is overdamped).

    Args:
        airframe: The airframe.
        altitude_ft: Altitude, ft.
        mach: Mach number.
        method: ``"full"`` or ``"block"``.
    """
    lin = linearise(airframe, altitude_ft, mach)
    if method == "block":
        blk = lin.a[np.ix_([IALPHA, IQ], [IALPHA, IQ])]
        wn = float(np.sqrt(np.linalg.det(blk)))
        zeta = float(-np.trace(blk) / (2.0 * wn))
        return ShortPeriod.from_eigenvalues(wn, zeta, np.linalg.eigvals(blk))
    if method != "full":
        raise ValueError(f"method must be 'full' or 'block', not {method!r}")
    eig = np.linalg.eigvals(lin.a[:5, :5])
    pairs = eig[np.abs(eig.imag) > 1e-9]
    if pairs.size == 0:
        return short_period(airframe, altitude_ft, mach, method="block")
    lam = pairs[np.argmax(np.abs(pairs))]
    wn = float(abs(lam))
    return ShortPeriod.from_eigenvalues(wn, -lam.real / wn, np.array([lam, np.conj(lam)]))
