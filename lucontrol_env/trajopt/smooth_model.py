"""The project's longitudinal model (Eqs. 15-20) as one smooth CasADi function, for optimisers.

State ``x = (V_fps, alpha_rad, theta_rad, q_rad_s, h_ft, d_ft)``, control
``u = (stabilator_rad, throttle_deg)``; with ``gamma = theta - alpha``, ``qbar = rho(h) V^2 / 2``,
``M = V / a(h)``:

    V'     = [T cos(alpha) - D - m g sin(gamma)] / m
    alpha' = [-T sin(alpha) - L + m g cos(gamma)] / (m V) + q
    theta' = q,   q' = qbar S c [Cm(alpha, M, dH) + Cmq(M) q c / (2V)] / I_y
    h'     = V sin(gamma),   d' = V cos(gamma),

``L = qbar S CL``, ``D = qbar S CD``, ``T = T(dT, h, M)``: exactly ``lucontrol_env.model.dynamics``
without wind and with aerodynamic scale 1 (the nominal model), the tables replaced by the smooth
surrogates of ``lucontrol_env.trajopt.climb.build_climb_surrogates`` (same grids) and the
atmosphere by ``.smooth_atmosphere``. Also a fixed-step RK4 integrator over it, the form the
environments integrate (zero-order-hold control over ``n`` sub-steps).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from lucontrol_env.model.airframe import G_FPS2, Airframe
from lucontrol_env.trajopt._casadi import require_casadi
from lucontrol_env.trajopt.climb import build_climb_surrogates
from lucontrol_env.trajopt.smooth_atmosphere import smooth_atmosphere
from lucontrol_env.trajopt.surrogates import SurrogateKind


@dataclass(frozen=True)
class SmoothModel:
    """CasADi functions of the nominal model.

    Attributes:
        dynamics: ``f(x[6], u[2]) -> x_dot[6]``.
        mach: ``M(x[6]) -> Mach`` (smooth atmosphere).
        speed_of_sound_fps: ``a(h_ft)``.
        load_factor: ``n(x, u) = L / W``.
        tables_sha256: Hash of the tables the surrogates were built on.
        surrogate: Surrogate kind.
    """

    dynamics: Any
    mach: Any
    speed_of_sound_fps: Any
    load_factor: Any
    tables_sha256: str
    surrogate: str


def build_smooth_model(
    airframe: Airframe, surrogate: SurrogateKind = "smooth_linear"
) -> SmoothModel:
    """The nominal model of ``airframe`` as CasADi functions (see the module docstring)."""
    ca = require_casadi()

    tables = build_climb_surrogates(airframe, surrogate)
    mass, s, c = airframe.mass_slug, airframe.wing_area_ft2, airframe.mac_ft
    inertia = airframe.inertia_yy_slug_ft2
    weight = mass * G_FPS2
    x = ca.SX.sym("x", 6)
    u = ca.SX.sym("u", 2)
    h_sym = ca.SX.sym("h")
    v, alpha, theta, q, h = x[0], x[1], x[2], x[3], x[4]
    stab, throttle = u[0], u[1]
    _, _, rho, a_sound = smooth_atmosphere(h)
    mach = v / a_sound
    qbar_s = 0.5 * rho * v**2 * s
    lift = qbar_s * tables.cl(alpha, mach, stab)
    drag = qbar_s * tables.cd(alpha, mach, stab)
    moment = (
        qbar_s * c * (tables.cm(alpha, mach, stab) + tables.cmq_per_rad(mach) * q * c / (2 * v))
    )
    thrust = tables.thrust_lbf(throttle, h, mach)
    gamma = theta - alpha
    x_dot = ca.vertcat(
        (thrust * ca.cos(alpha) - drag - weight * ca.sin(gamma)) / mass,
        (-thrust * ca.sin(alpha) - lift + weight * ca.cos(gamma)) / (mass * v) + q,
        q,
        moment / inertia,
        v * ca.sin(gamma),
        v * ca.cos(gamma),
    )
    return SmoothModel(
        dynamics=ca.Function("f", [x, u], [x_dot]),
        mach=ca.Function("mach", [x], [mach]),
        speed_of_sound_fps=ca.Function("a", [h_sym], [smooth_atmosphere(h_sym)[3]]),
        load_factor=ca.Function("n", [x, u], [lift / weight]),
        tables_sha256=airframe.tables_sha256,
        surrogate=surrogate,
    )


def rk4_integrator(model: SmoothModel, n_substeps: int) -> Any:
    """``F(x, u, h_s) -> x(t + h_s)``: ``n_substeps`` classical RK4 steps of ``h_s / n_substeps``
    under constant ``u`` (the environments' integration, ``lucontrol_env.model.integrate``)."""
    ca = require_casadi()
    x = ca.SX.sym("x", 6)
    u = ca.SX.sym("u", 2)
    h = ca.SX.sym("h")
    f = model.dynamics
    step = h / n_substeps
    xk = x
    for _ in range(n_substeps):
        k1 = f(xk, u)
        k2 = f(xk + 0.5 * step * k1, u)
        k3 = f(xk + 0.5 * step * k2, u)
        k4 = f(xk + step * k3, u)
        xk = xk + step / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function(f"rk4_{n_substeps}", [x, u, h], [xk])
