"""The compiled environment step shared by the single and the vector environments.

One call maps the action to controls, integrates one control interval, reads the reference,
updates the episode metrics, checks termination and writes the observation.

Action map: :mod:`lucontrol_env.sim.action` (``a`` in [-1, 1], clipped first).

Reward per step (terms also returned separately):

    r_h = exp(-|e_h| / 200 ft),  r_theta = exp(-|e_theta| / 5 deg),  r_V = exp(-|e_V| / 20 ft/s)
    r_smooth = -0.1 * mean((a_k - a_{k-1})^2)
    r = 0.6 r_h + 0.2 r_theta + 0.2 r_V + r_smooth  (+ TERMINAL_PENALTY on crash or departure)

Every tracking term lies in (0, 1], so surviving always pays and crashing early never does.

Metrics array layout (``METRIC_*``): E_max (ft), integral of |e_h| dt (ft s), the largest Mach error,
time flown (s), previous |e_h| (for the trapezoid rule), clipped-action count.

:func:`env_step` is the one per-aircraft step. Its drivers (:func:`single_env_step` here for
:class:`~lucontrol_env.envs.LuFlightEnv`, the batched ones in :mod:`lucontrol_env.envs.vector_env`) only
decide which arrays it reads and writes, so every environment flies the same code and produces the
same numbers. They read
the shared arrays (tables, reference, limits) through an :class:`ArrayTable` and work on views
without reference counts (:func:`borrow`), which keeps the Python call cheap and lets several
threads share the tables without contending for their reference counts.
"""

from __future__ import annotations

import types as pytypes
from typing import Any

import numpy as np
from numba import njit

from lucontrol_env.model import airframe as _airframe
from lucontrol_env.model import atmosphere as _atmosphere
from lucontrol_env.model import dynamics as _dynamics
from lucontrol_env.model import integrate as _integrate
from lucontrol_env.model import interp as _interp
from lucontrol_env.model import wind as _wind
from lucontrol_env.model.airframe import ModelArrays
from lucontrol_env.model.array_table import ArrayTable, borrow, view1, view2, view3
from lucontrol_env.model.state import IH, ITHETA, IV, STATE_LOWER, STATE_UPPER
from lucontrol_env.sim import observation as _observation
from lucontrol_env.sim.action import clip_and_map
from lucontrol_env.tasks import references as _references

# ------------------------------------------------------------------------------------------------
# The integrator compiled flat. Each physics function is its own compiled function, and a call
# between compiled functions passes the model's dozen arrays and counts their references; the
# look-ups are small, so calling costs about as much as computing. Here the same Python source of
# the integrator, dynamics, tables, atmosphere and wind is compiled once more with the small
# functions inlined (Numba ``inline="always"``) into each right-hand-side evaluation and those
# into the Runge-Kutta step; the reference look-up and the observation encoder are inlined into
# env_step. Same code, same operations in the same order: the numbers are bit-identical to
# :func:`lucontrol_env.model.integrate.advance` (a test checks), about twice as fast.


def recompiled(function: Any, inline: str, **callees: Any) -> Any:
    """``function``'s own Python source compiled again, calling ``callees`` instead.

    Args:
        function: A Numba-compiled function (its ``py_func`` is recompiled).
        inline: Numba's ``inline`` option, ``"always"`` or ``"never"``.
        **callees: Global names the source calls, mapped to the compiled functions to call instead
            (names the source does not use are ignored, so the result is always correct; the
            tests check that every name is used).
    """
    f = function.py_func
    names = {k: v for k, v in callees.items() if k in f.__code__.co_names}
    g = dict(f.__globals__)
    g.update(names)
    fn = pytypes.FunctionType(f.__code__, g, f.__name__, f.__defaults__, f.__closure__)
    fn.__qualname__ = f"{f.__qualname__}__recompiled"
    fn.__doc__ = f.__doc__
    return njit(inline=inline)(fn)  # type: ignore[call-overload]


def _flat_integrator() -> tuple[Any, dict[str, tuple[Any, dict[str, Any]]]]:
    plan: dict[str, tuple[Any, dict[str, Any]]] = {}
    done: dict[str, Any] = {}

    def make(name: str, function: Any, inline: str, *uses: str) -> Any:
        callees = {u: done[u] for u in uses}
        plan[name] = (function, callees)
        done[name] = recompiled(function, inline, **callees)
        return done[name]

    a = "always"
    make("locate", _interp.locate, a)
    make("interp3_weights", _interp.interp3_weights, a)
    make("blend3", _interp.blend3, a)
    make("interp1", _interp.interp1, a, "locate")
    make("geopotential_altitude_ft", _atmosphere.geopotential_altitude_ft, a)
    make("temperature_r", _atmosphere.temperature_r, a, "geopotential_altitude_ft")
    make("pressure_psf", _atmosphere.pressure_psf, a, "geopotential_altitude_ft")
    make("density_slug_ft3", _atmosphere.density_slug_ft3, a, "pressure_psf", "temperature_r")
    make("speed_of_sound_fps", _atmosphere.speed_of_sound_fps, a, "temperature_r")
    make("aero_coefficients", _airframe.aero_coefficients, a, "locate", "interp3_weights", "blend3")
    make("pitch_damping_per_rad", _airframe.pitch_damping_per_rad, a, "interp1")
    make("thrust_lbf", _airframe.thrust_lbf, a, "locate", "interp3_weights", "blend3")
    make("wind_at", _wind.wind_at, a, "locate")
    make(
        "state_derivative_into", _dynamics.state_derivative_into, a, "density_slug_ft3",
        "speed_of_sound_fps", "aero_coefficients", "pitch_damping_per_rad", "thrust_lbf",
    )  # fmt: skip
    # Not inlined into rk4_step: four inlined copies of the right-hand side took three quarters
    # of the first run's compile time; LLVM still optimises across the call.
    make("_deriv", _integrate._deriv, "never", "wind_at", "state_derivative_into")
    make("rk4_step", _integrate.rk4_step, "never", "_deriv")
    make("advance", _integrate.advance, "never", "rk4_step")
    make("_cell", _references._cell, a)
    make("reference_at", _references.reference_at, a, "_cell")
    make("encode_into", _observation.encode_into, a)
    return done, plan


_FLAT, FLAT_PLAN = _flat_integrator()
#: :func:`lucontrol_env.model.integrate.advance`, compiled flat (same arguments, same numbers).
advance = _FLAT["advance"]
#: :func:`lucontrol_env.model.integrate.rk4_step`, compiled flat (one RK4 step of the nominal dynamics).
FLAT_RK4_STEP = _FLAT["rk4_step"]
speed_of_sound_fps = _FLAT["speed_of_sound_fps"]
reference_at = _FLAT["reference_at"]
encode_into = _FLAT["encode_into"]

METRIC_EMAX, METRIC_EINT, METRIC_MACH, METRIC_TIME, METRIC_PREV, METRIC_CLIPPED = range(6)
N_METRICS = 6

STATUS_OK, STATUS_CRASH, STATUS_DEPARTURE, STATUS_MACH, STATUS_NONFINITE = range(5)
#: The default ground, in the altitude datum of the paper's Eq. 21: h = 0 is the 35 ft takeoff screen
#: height (14 CFR 25.113) at which the climb starts, so the runway lies 35 ft below it. The untrimmed
#: Eq. 21 state sinks 0.7 ft before the climb takes hold, which a ground at h = 0 would call a crash.
#: Envs take another ground, or none, through ``ground_altitude_ft`` (``PARAM_GROUND``; no ground
#: is stored as -inf, and the flight then ends only on leaving the state envelope).
GROUND_ALTITUDE_FT = -35.0
#: Returned by the drivers (never by :func:`env_step`) when an action is NaN or infinite.
STATUS_BAD_ACTION = -1
STATUS_REASONS = {
    STATUS_OK: "",
    STATUS_CRASH: "crash: altitude below the ground",
    STATUS_DEPARTURE: "departure: state outside the model's envelope",
    STATUS_MACH: "departure: Mach beyond the aerodynamic tables",
    STATUS_NONFINITE: "departure: non-finite state",
}
TERMINAL_PENALTY = -50.0
W_H, W_THETA, W_V, W_SMOOTH = 0.6, 0.2, 0.2, 0.1
SCALE_H_FT, SCALE_THETA_RAD, SCALE_V_FPS = 200.0, 5.0 * np.pi / 180.0, 20.0

_LOWER = np.ascontiguousarray(STATE_LOWER, dtype=np.float64)
_UPPER = np.ascontiguousarray(STATE_UPPER, dtype=np.float64)


@njit(cache=True, inline="always")
def flight_status(m: ModelArrays, x: np.ndarray, ground_ft: float) -> int:
    """Termination status of a state: crash (``h < ground_ft``), envelope departure, Mach beyond
    tables, or OK. ``ground_ft = -inf``: no ground."""
    for i in range(6):
        if not np.isfinite(x[i]):
            return STATUS_NONFINITE
    if x[IH] < ground_ft:
        return STATUS_CRASH
    for i in range(6):
        if x[i] < _LOWER[i] or x[i] > _UPPER[i]:
            return STATUS_DEPARTURE
    if x[IV] / speed_of_sound_fps(x[IH]) > m.mach[m.mach.shape[0] - 1]:
        return STATUS_MACH
    return STATUS_OK


@njit(cache=True, inline="always")
def update_metrics(
    x: np.ndarray, s: np.ndarray, mask: np.ndarray, t_s: float, dt_s: float, metrics: np.ndarray
) -> tuple[float, float, float]:
    """Update the episode metrics with the state at time ``t_s``; return ``(e_h, e_theta, e_V)``."""
    e_h = (x[IH] - s[IH]) * mask[IH]
    e_th = (x[ITHETA] - s[ITHETA]) * mask[ITHETA]
    e_v = (x[IV] - s[IV]) * mask[IV]
    a = abs(e_h)
    if a > metrics[METRIC_EMAX]:
        metrics[METRIC_EMAX] = a
    metrics[METRIC_EINT] += 0.5 * (metrics[METRIC_PREV] + a) * dt_s
    metrics[METRIC_PREV] = a
    metrics[METRIC_TIME] = t_s
    if mask[IV] > 0.0:
        mach_err = abs(x[IV] / speed_of_sound_fps(x[IH]) - s[IV] / speed_of_sound_fps(s[IH]))
        if mach_err > metrics[METRIC_MACH]:
            metrics[METRIC_MACH] = mach_err
    return e_h, e_th, e_v


@njit(cache=True)
def env_step(
    m: ModelArrays,
    x: np.ndarray,
    actuator: np.ndarray,
    previous_action: np.ndarray,
    action: np.ndarray,
    t_s: float,
    dt_s: float,
    n_substeps: int,
    lower: np.ndarray,
    upper: np.ndarray,
    wind_kind: int,
    wind_altitude_ft: np.ndarray,
    wind_fps: np.ndarray,
    aero_scale: np.ndarray,
    rate_limit_rad_s: float,
    engine_lag_s: float,
    ref_dt_s: float,
    ref_state: np.ndarray,
    ref_dot: np.ndarray,
    ref_ddot: np.ndarray,
    mask: np.ndarray,
    duration_s: float,
    ground_ft: float,
    metrics: np.ndarray,
    terms: np.ndarray,
    obs: np.ndarray,
    work: np.ndarray,
) -> int:
    """One environment step, in place. Returns the termination status (``STATUS_*``).

    On return ``x``, ``actuator``, ``previous_action`` (the clipped action), ``metrics``, ``obs``
    hold the new values and ``terms`` = ``(reward, r_h, r_theta, r_V, r_smooth, r_terminal)``.
    Nothing is allocated: until the end ``terms`` holds the command (0:2) and the clipped action
    (2:4), and ``work`` (shape (5, 6)) is the integrator's scratch.
    """
    n_clip = clip_and_map(action, lower, upper, terms[0:2], terms[2:4])
    metrics[METRIC_CLIPPED] += n_clip
    advance(
        m, x, actuator, terms[0:2], dt_s, n_substeps, wind_kind, wind_altitude_ft, wind_fps,
        aero_scale, rate_limit_rad_s, engine_lag_s, work,
    )  # fmt: skip
    t_new = t_s + dt_s
    status = flight_status(m, x, ground_ft)
    if status == STATUS_NONFINITE:
        for i in range(6):
            if not np.isfinite(x[i]):
                x[i] = 0.0
    s, sd, sdd = work[0], work[1], work[2]
    reference_at(ref_dt_s, ref_state, ref_dot, ref_ddot, t_new, s, sd, sdd)
    e_h, e_th, e_v = update_metrics(x, s, mask, t_new, dt_s, metrics)
    r_h = np.exp(-abs(e_h) / SCALE_H_FT)
    r_th = np.exp(-abs(e_th) / SCALE_THETA_RAD)
    r_v = np.exp(-abs(e_v) / SCALE_V_FPS)
    c0, c1 = terms[2], terms[3]
    d0, d1 = c0 - previous_action[0], c1 - previous_action[1]
    r_smooth = -W_SMOOTH * 0.5 * (d0 * d0 + d1 * d1)
    r_term = TERMINAL_PENALTY if status != STATUS_OK else 0.0
    terms[1], terms[2], terms[3], terms[4], terms[5] = r_h, r_th, r_v, r_smooth, r_term
    terms[0] = W_H * r_h + W_THETA * r_th + W_V * r_v + r_smooth + r_term
    previous_action[0], previous_action[1] = c0, c1
    encode_into(x, s, sd, sdd, mask, previous_action, t_new, duration_s, obs)
    return status


# ------------------------------------------------------------------------------------------------
# Shared arrays, read through an ArrayTable (one per environment or vector environment).
(
    SLOT_ALPHA, SLOT_MACH, SLOT_STABILATOR, SLOT_CL, SLOT_CD, SLOT_CM, SLOT_CMQ_MACH, SLOT_CMQ,
    SLOT_THROTTLE, SLOT_THRUST_ALTITUDE, SLOT_THRUST_MACH, SLOT_THRUST, SLOT_MODEL_SCALARS,
    SLOT_REF_STATE, SLOT_REF_DOT, SLOT_REF_DDOT, SLOT_MASK, SLOT_LOWER, SLOT_UPPER,
    SLOT_WIND_ALTITUDE, SLOT_WIND_FPS,
) = range(21)  # fmt: skip
N_SLOTS = 21

# Per-environment row of float64 (the single env's buffer starts with the same row).
ROW_X, ROW_ACTUATOR, ROW_PREVIOUS, ROW_METRICS, ROW_SCALE, ROW_TERMS = 0, 6, 8, 10, 16, 19
ROW_LEN = 25

# Parameters shared by every environment of a vector env (float64 array of PARAM_LEN).
(
    PARAM_DT, PARAM_SUBSTEPS, PARAM_RATE, PARAM_LAG, PARAM_REF_DT, PARAM_DURATION, PARAM_MAX_STEPS,
    PARAM_GROUND,
) = range(8)  # fmt: skip
PARAM_LEN = 8

# The single env's buffer: the row, its step count and wind kind, the action, the scratch, and the
# parameters.
SINGLE_STEPS, SINGLE_WIND_KIND, SINGLE_ACTION, SINGLE_WORK, SINGLE_PARAMS = 25, 26, 27, 29, 59
SINGLE_LEN = SINGLE_PARAMS + PARAM_LEN


def shared_table(
    m: ModelArrays,
    ref_state: np.ndarray,
    ref_dot: np.ndarray,
    ref_ddot: np.ndarray,
    mask: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> ArrayTable:
    """The :class:`ArrayTable` of the tables, the reference and the control limits.

    Args:
        m: Model arrays.
        ref_state, ref_dot, ref_ddot: The reference's s, s_dot, s_ddot samples (K, 6), read in place.
        mask: The reference's mask (6,).
        lower: Lower control limits ``(stabilator_rad, throttle_deg)``.
        upper: Upper control limits.

    The wind slots start as "no wind"; point them at the episode's profile before stepping.
    """
    table = ArrayTable(N_SLOTS)
    for slot, arr in enumerate(m[:12]):
        table.set(slot, arr)
    scalars = np.array([m.mass_slug, m.wing_area_ft2, m.mac_ft, m.inertia_yy_slug_ft2])
    table.set(SLOT_MODEL_SCALARS, scalars)
    for slot, arr in (
        (SLOT_REF_STATE, ref_state),
        (SLOT_REF_DOT, ref_dot),
        (SLOT_REF_DDOT, ref_ddot),
        (SLOT_MASK, mask),
        (SLOT_LOWER, lower),
        (SLOT_UPPER, upper),
    ):
        table.set(slot, arr)
    table.set(SLOT_WIND_ALTITUDE, np.array([0.0, 1.0]))
    table.set(SLOT_WIND_FPS, np.zeros(2))
    return table


@njit(cache=True)
def model_from_table(t: np.ndarray) -> ModelArrays:
    """The :class:`ModelArrays` whose arrays are the table's (reference-count-free) views."""
    sc = view1(t, SLOT_MODEL_SCALARS)
    return ModelArrays(
        view1(t, SLOT_ALPHA), view1(t, SLOT_MACH), view1(t, SLOT_STABILATOR),
        view3(t, SLOT_CL), view3(t, SLOT_CD), view3(t, SLOT_CM),
        view1(t, SLOT_CMQ_MACH), view1(t, SLOT_CMQ), view1(t, SLOT_THROTTLE),
        view1(t, SLOT_THRUST_ALTITUDE), view1(t, SLOT_THRUST_MACH), view3(t, SLOT_THRUST),
        sc[0], sc[1], sc[2], sc[3],
    )  # fmt: skip


@njit(cache=True)
def single_env_step(t: np.ndarray, buf: np.ndarray, obs: np.ndarray, action: np.ndarray) -> int:
    """Step a single environment whose state lives in ``buf`` (layout ``SINGLE_*``, ``ROW_*``).

    Args:
        t: The environment's :class:`ArrayTable` (``.table``), wind slots set for the episode.
        buf: The environment's float64 buffer (state row, step count, wind kind, scratch, params).
        obs: Observation output (float32, ``OBS_DIM``).
        action: The raw action (2,), float32 or float64; copied to float64 before use.

    Returns:
        The status of :func:`env_step`, or ``STATUS_BAD_ACTION`` (nothing changed) if the action
        is NaN or infinite.
    """
    if not (np.isfinite(action[0]) and np.isfinite(action[1])):
        return STATUS_BAD_ACTION
    b = borrow(buf)
    a = b[SINGLE_ACTION : SINGLE_ACTION + 2]
    a[0] = action[0]
    a[1] = action[1]
    p = b[SINGLE_PARAMS:]
    dt = p[PARAM_DT]
    status = env_step(
        model_from_table(t), b[ROW_X:ROW_X + 6], b[ROW_ACTUATOR:ROW_ACTUATOR + 2],
        b[ROW_PREVIOUS:ROW_PREVIOUS + 2], a, b[SINGLE_STEPS] * dt, dt, int(p[PARAM_SUBSTEPS]),
        view1(t, SLOT_LOWER), view1(t, SLOT_UPPER), int(b[SINGLE_WIND_KIND]),
        view1(t, SLOT_WIND_ALTITUDE), view1(t, SLOT_WIND_FPS), b[ROW_SCALE:ROW_SCALE + 3],
        p[PARAM_RATE], p[PARAM_LAG], p[PARAM_REF_DT], view2(t, SLOT_REF_STATE),
        view2(t, SLOT_REF_DOT), view2(t, SLOT_REF_DDOT), view1(t, SLOT_MASK), p[PARAM_DURATION],
        p[PARAM_GROUND], b[ROW_METRICS:ROW_METRICS + 6], b[ROW_TERMS:ROW_TERMS + 6], borrow(obs),
        b[SINGLE_WORK:SINGLE_WORK + 30].reshape((5, 6)),
    )  # fmt: skip
    b[SINGLE_STEPS] += 1.0
    return status
