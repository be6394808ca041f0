"""The compiled environment step shared by the single and the vector environments.

One call maps the action to controls, integrates one control interval, reads the reference,
updates the episode metrics, checks termination and writes the observation.

Action map: ``lucontrol_env.sim.action`` (``a`` in [-1, 1], clipped first).

Reward per step (terms also returned separately):

    r_h = exp(-|e_h| / 200 ft),  r_theta = exp(-|e_theta| / 5 deg),  r_V = exp(-|e_V| / 20 ft/s)
    r_smooth = -0.1 * mean((a_k - a_{k-1})^2)
    r = 0.6 r_h + 0.2 r_theta + 0.2 r_V + r_smooth  (+ TERMINAL_PENALTY on crash or departure)

Every tracking term lies in (0, 1], so surviving always pays and crashing early never does.

Metrics: ``lucontrol_env.sim.layout.METRICS`` (E_max, the integral of |e_h| dt, the largest Mach
error, time flown, the previous |e_h| for the trapezoid rule, the clipped-action count).

``env_step`` is the one per-aircraft step, on a few records: the model's tables, the reference
(``ReferenceArrays``), the wind (``WindArrays``), the shared parameters and the aircraft's
flight record (named layouts in ``lucontrol_env.sim.layout``). Its drivers in
``lucontrol_env.sim.batch_kernel`` step one aircraft or N; they read the shared arrays through
an ``ArrayTable`` (named slots, ``SLOT_NAMES``) and work on
views without reference counts, which keeps the Python call cheap and lets several threads share
the tables without contending for their reference counts.
"""

from __future__ import annotations

import types as pytypes
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from lucontrol_env.model import airframe as _airframe
from lucontrol_env.model import atmosphere as _atmosphere
from lucontrol_env.model import dynamics as _dynamics
from lucontrol_env.model import integrate as _integrate
from lucontrol_env.model import interp as _interp
from lucontrol_env.model import wind as _wind
from lucontrol_env.model.airframe import ModelArrays
from lucontrol_env.model.array_table import view1, view2, view3
from lucontrol_env.model.state import IH, ITHETA, IV, STATE_LOWER, STATE_UPPER
from lucontrol_env.sim import observation as _observation
from lucontrol_env.sim import reference_lookup as _references
from lucontrol_env.sim.action import clip_and_map
from lucontrol_env.sim.layout import (
    FLIGHT_ACTUATOR,
    FLIGHT_CRASHED,
    FLIGHT_DEPARTED,
    FLIGHT_ENDED,
    FLIGHT_METRICS,
    FLIGHT_OUT_CLIPPED,
    FLIGHT_OUT_EBAR,
    FLIGHT_OUT_EMAX,
    FLIGHT_OUT_TIME,
    FLIGHT_PREVIOUS,
    FLIGHT_SCALE,
    FLIGHT_STATUS,
    FLIGHT_STEPPED,
    FLIGHT_STEPS,
    FLIGHT_TERMINATED,
    FLIGHT_TERMS,
    FLIGHT_TRUNCATED,
    FLIGHT_WIND,
    FLIGHT_X,
    METRIC_CLIPPED,
    METRIC_EINT,
    METRIC_EMAX,
    METRIC_MACH,
    METRIC_PREV,
    METRIC_TIME,
    N_METRICS,
    N_TERMS,
    PARAM_DT,
    PARAM_DURATION,
    PARAM_GROUND,
    PARAM_LAG,
    PARAM_MAX_STEPS,
    PARAM_RATE,
    PARAM_REF_DT,
    PARAM_SUBSTEPS,
)

# ------------------------------------------------------------------------------------------------
# The integrator compiled flat. Each physics function is its own compiled function, and a call
# between compiled functions passes the model's dozen arrays and counts their references; the
# look-ups are small, so calling costs about as much as computing. Here the same Python source of
# the integrator, dynamics, tables, atmosphere and wind is compiled once more with the small
# functions inlined (Numba ``inline="always"``) into each right-hand-side evaluation and those
# into the Runge-Kutta step; the reference look-up and the observation encoder are inlined into
# env_step. Same code, same operations in the same order: the numbers are bit-identical to
# ``lucontrol_env.model.integrate.advance`` (a test checks), about twice as fast.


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
#: ``lucontrol_env.model.integrate.advance``, compiled flat (same arguments, same numbers).
advance = _FLAT["advance"]
#: ``lucontrol_env.model.integrate.rk4_step``, compiled flat (one RK4 step of the nominal dynamics).
FLAT_RK4_STEP = _FLAT["rk4_step"]
speed_of_sound_fps = _FLAT["speed_of_sound_fps"]
reference_at = _FLAT["reference_at"]
encode_into = _FLAT["encode_into"]


STATUS_OK, STATUS_CRASH, STATUS_DEPARTURE, STATUS_MACH, STATUS_NONFINITE = range(5)
#: The default ground, in the altitude datum of the paper's Eq. 21: h = 0 is the 35 ft takeoff screen
#: height (14 CFR 25.113) at which the climb starts, so the runway lies 35 ft below it. The untrimmed
#: Eq. 21 state sinks 0.7 ft before the climb takes hold, which a ground at h = 0 would call a crash.
#: Envs take another ground, or none, through ``ground_altitude_ft`` (``PARAM_GROUND``; no ground
#: is stored as -inf, and the flight then ends only on leaving the state envelope).
GROUND_ALTITUDE_FT = -35.0
#: Returned by the drivers (never by ``env_step``) when an action is NaN or infinite.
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


class ReferenceArrays(NamedTuple):
    """A sampled reference as the compiled step reads it: ``s``, ``s_dot``, ``s_ddot`` (K, 6)
    every ``PARAM_REF_DT`` seconds, and the mask (6,) of the entries it defines."""

    state: np.ndarray
    dot: np.ndarray
    ddot: np.ndarray
    mask: np.ndarray


class WindArrays(NamedTuple):
    """One wind profile as the compiled step reads it (see ``lucontrol_env.model.wind``)."""

    kind: int
    altitude_ft: np.ndarray
    wind_fps: np.ndarray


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
    """Update the episode metrics (layout ``METRICS``) with the
    state at time ``t_s``; return ``(e_h, e_theta, e_V)``."""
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


@njit(cache=True, inline="always")
def env_step(
    m: ModelArrays,
    ref: ReferenceArrays,
    wind: WindArrays,
    lower: np.ndarray,
    upper: np.ndarray,
    params: np.ndarray,
    flight: np.ndarray,
    action: np.ndarray,
    obs: np.ndarray,
    work: np.ndarray,
) -> int:
    """One environment step of one aircraft, in place. Returns the termination status (``STATUS_*``).

    Args:
        m: The model's tables.
        ref: The reference.
        wind: The flight's wind profile.
        lower, upper: Actuator limits (``lucontrol_env.sim.action``).
        params: The shared parameters (layout ``PARAMS``).
        flight: The aircraft's record (layout ``FLIGHT``).
        action: The raw action (2,), float64.
        obs: Observation output (float32, ``OBS_DIM``).
        work: Scratch (5, 6).

    On return the record holds the new state, actuator positions, previous (clipped) action,
    metrics, reward terms ``(reward, r_h, r_theta, r_V, r_smooth, r_terminal)``, step count, status,
    reward and the end flags (terminated; truncated at ``PARAM_MAX_STEPS``; ended = either), and
    ``obs`` the new observation. Nothing is allocated: until the end the terms hold the command
    (0:2) and the clipped action (2:4).
    """
    x = flight[FLIGHT_X : FLIGHT_X + 6]
    actuator = flight[FLIGHT_ACTUATOR : FLIGHT_ACTUATOR + 2]
    previous_action = flight[FLIGHT_PREVIOUS : FLIGHT_PREVIOUS + 2]
    metrics = flight[FLIGHT_METRICS : FLIGHT_METRICS + N_METRICS]
    terms = flight[FLIGHT_TERMS : FLIGHT_TERMS + N_TERMS]
    dt_s = params[PARAM_DT]
    t_s = flight[FLIGHT_STEPS] * dt_s
    n_clip = clip_and_map(action, lower, upper, terms[0:2], terms[2:4])
    metrics[METRIC_CLIPPED] += n_clip
    advance(
        m, x, actuator, terms[0:2], dt_s, int(params[PARAM_SUBSTEPS]), wind.kind,
        wind.altitude_ft, wind.wind_fps, flight[FLIGHT_SCALE : FLIGHT_SCALE + 3],
        params[PARAM_RATE], params[PARAM_LAG], work,
    )  # fmt: skip
    t_new = t_s + dt_s
    status = flight_status(m, x, params[PARAM_GROUND])
    if status == STATUS_NONFINITE:
        for i in range(6):
            if not np.isfinite(x[i]):
                x[i] = 0.0
    s, sd, sdd = work[0], work[1], work[2]
    reference_at(params[PARAM_REF_DT], ref.state, ref.dot, ref.ddot, t_new, s, sd, sdd)
    e_h, e_th, e_v = update_metrics(x, s, ref.mask, t_new, dt_s, metrics)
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
    encode_into(x, s, sd, sdd, ref.mask, previous_action, t_new, params[PARAM_DURATION], obs)
    flight[FLIGHT_STEPS] += 1.0
    terminated = status != STATUS_OK
    truncated = (not terminated) and flight[FLIGHT_STEPS] >= params[PARAM_MAX_STEPS]
    flight[FLIGHT_STATUS] = status
    flight[FLIGHT_TERMINATED] = 1.0 if terminated else 0.0
    flight[FLIGHT_TRUNCATED] = 1.0 if truncated else 0.0
    flight[FLIGHT_ENDED] = 1.0 if (terminated or truncated) else 0.0
    write_step_outputs(flight, dt_s, True)
    return status


@njit(cache=True, inline="always")
def write_step_outputs(flight: np.ndarray, dt_s: float, stepped: bool) -> None:
    """Fill the record's step outputs after the reward terms and end flags (layout
    ``STEP_OUT``): the episode time ``steps * dt_s``, E_max,
    ``E_bar = integral |e_h| dt / t_flown`` (0 before the first step), the clipped-action count and
    the flags stepped, crashed and departed, from the metrics and the status."""
    metrics = flight[FLIGHT_METRICS : FLIGHT_METRICS + N_METRICS]
    flight[FLIGHT_OUT_TIME] = flight[FLIGHT_STEPS] * dt_s
    flight[FLIGHT_OUT_EMAX] = metrics[METRIC_EMAX]
    flown = metrics[METRIC_TIME]
    flight[FLIGHT_OUT_EBAR] = metrics[METRIC_EINT] / flown if flown > 0.0 else 0.0
    flight[FLIGHT_OUT_CLIPPED] = metrics[METRIC_CLIPPED]
    status = flight[FLIGHT_STATUS]
    flight[FLIGHT_STEPPED] = 1.0 if stepped else 0.0
    flight[FLIGHT_CRASHED] = 1.0 if status == STATUS_CRASH else 0.0
    flight[FLIGHT_DEPARTED] = 1.0 if (status != STATUS_OK and status != STATUS_CRASH) else 0.0


# ------------------------------------------------------------------------------------------------
# Shared arrays of one flight core, read through an ArrayTable (named slots).
SLOT_NAMES: tuple[str, ...] = (
    "alpha", "mach", "stabilator", "cl", "cd", "cm", "cmq_mach", "cmq", "throttle",
    "thrust_altitude", "thrust_mach", "thrust", "model_scalars", "ref_state", "ref_dot",
    "ref_ddot", "mask", "lower", "upper", "params", "initial", "wind_kind", "wind_altitude",
    "wind_fps", "wind_length", "work", "action",
)  # fmt: skip
SLOT = {name: k for k, name in enumerate(SLOT_NAMES)}
N_MODEL_SLOTS = 12  # the ModelArrays' arrays, in their order
SLOT_MODEL_SCALARS = SLOT["model_scalars"]
SLOT_REF_STATE, SLOT_REF_DOT, SLOT_REF_DDOT = SLOT["ref_state"], SLOT["ref_dot"], SLOT["ref_ddot"]
SLOT_MASK, SLOT_LOWER, SLOT_UPPER = SLOT["mask"], SLOT["lower"], SLOT["upper"]
SLOT_PARAMS, SLOT_INITIAL = SLOT["params"], SLOT["initial"]
SLOT_WIND_KIND, SLOT_WIND_ALTITUDE = SLOT["wind_kind"], SLOT["wind_altitude"]
SLOT_WIND_FPS, SLOT_WIND_LENGTH = SLOT["wind_fps"], SLOT["wind_length"]
#: One aircraft's scratch, for the one-aircraft step (the batched steps keep one per chunk of
#: aircraft): the integrator's (5, 6) and the action (2,).
SLOT_WORK, SLOT_ACTION = SLOT["work"], SLOT["action"]
N_SLOTS = len(SLOT_NAMES)
#: The ``initial`` slot: the reference's initial state (6), actuator positions (2), action (2).
INITIAL_X, INITIAL_ACTUATOR, INITIAL_PREVIOUS, INITIAL_LEN = 0, 6, 8, 10


@njit(cache=True)
def model_from_table(t: np.ndarray) -> ModelArrays:
    """The ``ModelArrays`` whose arrays are the table's (reference-count-free) views."""
    sc = view1(t, SLOT_MODEL_SCALARS)
    return ModelArrays(
        view1(t, 0), view1(t, 1), view1(t, 2), view3(t, 3), view3(t, 4), view3(t, 5),
        view1(t, 6), view1(t, 7), view1(t, 8), view1(t, 9), view1(t, 10), view3(t, 11),
        sc[0], sc[1], sc[2], sc[3],
    )  # fmt: skip


@njit(cache=True)
def reference_from_table(t: np.ndarray) -> ReferenceArrays:
    """The table's reference."""
    return ReferenceArrays(
        view2(t, SLOT_REF_STATE), view2(t, SLOT_REF_DOT), view2(t, SLOT_REF_DDOT),
        view1(t, SLOT_MASK),
    )  # fmt: skip


class WindTableArrays(NamedTuple):
    """The table's wind profiles (padded rows): kind, length, altitudes, winds."""

    kind: np.ndarray
    length: np.ndarray
    altitude_ft: np.ndarray
    wind_fps: np.ndarray


@njit(cache=True, inline="always")
def winds_from_table(t: np.ndarray) -> WindTableArrays:
    """The table's wind profiles."""
    return WindTableArrays(
        view1(t, SLOT_WIND_KIND), view1(t, SLOT_WIND_LENGTH), view2(t, SLOT_WIND_ALTITUDE),
        view2(t, SLOT_WIND_FPS),
    )  # fmt: skip


@njit(cache=True, inline="always")
def wind_row(w: WindTableArrays, k: int) -> WindArrays:
    """Row ``k`` of the wind profiles."""
    n = int(w.length[k])
    return WindArrays(int(w.kind[k]), w.altitude_ft[k, :n], w.wind_fps[k, :n])


@njit(cache=True)
def env_step_on_table(t, flight, action, obs, work):  # fmt: skip
    """``env_step`` of one aircraft on the arrays of a flight core's table ``t`` (its model,
    reference, wind profile ``flight[FLIGHT_WIND]``, limits and parameters), with scratch ``work``.

    The drivers call this, not ``env_step`` itself: it is compiled once with the step inlined,
    and its few arguments keep each aircraft's call cheap.
    """
    return env_step(
        model_from_table(t), reference_from_table(t),
        wind_row(winds_from_table(t), int(flight[FLIGHT_WIND])), view1(t, SLOT_LOWER),
        view1(t, SLOT_UPPER), view1(t, SLOT_PARAMS), flight, action, obs, work,
    )  # fmt: skip
