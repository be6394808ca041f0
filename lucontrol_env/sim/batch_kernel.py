"""The compiled drivers of the flight core: start and step one aircraft or N.

Every driver reads the core's shared arrays through its ``ArrayTable`` (``t``, slots
``SLOT_NAMES``) and works on the flight records (``flights``, one
row of layout ``FLIGHT`` per aircraft) and observations (``obs``);
each aircraft takes ``env_step``, so one aircraft or N fly the same
code and the same numbers.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from lucontrol_env.model.array_table import borrow, view1, view2
from lucontrol_env.model.state import IH, IV
from lucontrol_env.model.wind import wind_at
from lucontrol_env.sim.kernel import (
    INITIAL_ACTUATOR,
    INITIAL_PREVIOUS,
    INITIAL_X,
    SLOT_ACTION,
    SLOT_INITIAL,
    SLOT_MASK,
    SLOT_PARAMS,
    SLOT_REF_DDOT,
    SLOT_REF_DOT,
    SLOT_REF_STATE,
    SLOT_WORK,
    STATUS_BAD_ACTION,
    STATUS_OK,
    env_step_on_table,
    flight_status,
    model_from_table,
    wind_row,
    winds_from_table,
    write_step_outputs,
)
from lucontrol_env.sim.layout import (
    FLIGHT_ACTUATOR,
    FLIGHT_ENDED,
    FLIGHT_METRICS,
    FLIGHT_OUT,
    FLIGHT_PREVIOUS,
    FLIGHT_REWARD,
    FLIGHT_SCALE,
    FLIGHT_STATUS,
    FLIGHT_TERMINATED,
    FLIGHT_TRUNCATED,
    FLIGHT_WIND,
    FLIGHT_X,
    METRIC_EMAX,
    METRIC_PREV,
    N_STEP_FLAGS,
    N_STEP_VALUES,
    PARAM_DT,
    PARAM_DURATION,
    PARAM_GROUND,
    PARAM_REF_DT,
)
from lucontrol_env.sim.observation import encode_into
from lucontrol_env.sim.reference_lookup import reference_at


@njit(cache=True)
def step_one(t: np.ndarray, flights: np.ndarray, obs: np.ndarray, action: np.ndarray) -> int:
    """Step aircraft 0 with ``action`` (2,), float64 or float32 (converted exactly).

    Returns:
        The status of ``env_step``, or ``STATUS_BAD_ACTION`` (nothing changed) if the action
        is NaN or infinite.
    """
    if not (np.isfinite(action[0]) and np.isfinite(action[1])):
        return STATUS_BAD_ACTION
    row = borrow(flights)[0]
    a = view1(t, SLOT_ACTION)  # the scratch is held by the core's table
    a[0] = action[0]
    a[1] = action[1]
    return env_step_on_table(t, row, a, borrow(obs)[0], view2(t, SLOT_WORK))


@njit(cache=True)
def _step_range(t, flights, obs, actions, values, flags, lo, hi):  # fmt: skip
    params = view1(t, SLOT_PARAMS)
    f, o = borrow(flights), borrow(obs)
    # The scratch is reached through reference-count-free views; ``owned_*`` own it and are read
    # after the loop, so they outlive them.
    owned_work, owned_action = np.zeros((5, 6)), np.zeros(2)
    work, a = borrow(owned_work), borrow(owned_action)
    n_done = 0
    for i in range(lo, hi):
        row = f[i]
        if row[FLIGHT_ENDED] != 0.0:  # reset before this call (next-step autoreset): ignored
            row[FLIGHT_REWARD] = 0.0
            row[FLIGHT_TERMINATED] = 0.0
            row[FLIGHT_TRUNCATED] = 0.0
            row[FLIGHT_ENDED] = 0.0
            row[FLIGHT_STATUS] = STATUS_OK
            write_step_outputs(row, params[PARAM_DT], False)
            _report(row, i, values, flags)
            continue
        a[0] = actions[i, 0]
        a[1] = actions[i, 1]
        env_step_on_table(t, row, a, o[i], work)
        _report(row, i, values, flags)
        if row[FLIGHT_ENDED] != 0.0:
            n_done += 1
    return n_done + 0 * (owned_work.size + owned_action.size)  # keeps the scratch alive to here


@njit(cache=True, inline="always")
def _report(row: np.ndarray, i: int, values: np.ndarray, flags: np.ndarray) -> None:
    """Copy aircraft ``i``'s step outputs (layout ``STEP_OUT``) into column ``i`` of ``values``
    (``N_STEP_VALUES``, N) and ``flags`` (``N_STEP_FLAGS``, N), one row per output."""
    for k in range(N_STEP_VALUES):
        values[k, i] = row[FLIGHT_OUT + k]
    for k in range(N_STEP_FLAGS):
        flags[k, i] = row[FLIGHT_OUT + N_STEP_VALUES + k] != 0.0


@njit(cache=True)
def _all_finite(actions: np.ndarray) -> bool:
    for i in range(actions.shape[0]):
        if not (np.isfinite(actions[i, 0]) and np.isfinite(actions[i, 1])):
            return False
    return True


@njit(cache=True)
def step_flights(t, flights, obs, actions, values, flags):  # fmt: skip
    """Step every aircraft (serially); see ``step_flights_parallel``."""
    if not _all_finite(actions):
        return STATUS_BAD_ACTION
    return _step_range(t, flights, obs, actions, values, flags, 0, flights.shape[0])


@njit(cache=True, parallel=True)
def step_flights_parallel(t, flights, obs, actions, values, flags, n_chunks):  # fmt: skip
    """Step every aircraft, ``n_chunks`` contiguous chunks spread over the threads.

    Aircraft whose record has ``ended`` set were reset before the call (next-step autoreset): they
    get reward 0, their end flags are cleared and they are not stepped. Every other aircraft takes
    one ``env_step`` with its row of ``actions``. Each aircraft's step outputs (layout
    ``STEP_OUT``) are also copied into its column of ``values`` and ``flags``, so the caller turns
    them into the step's arrays (one row each) with two copies.

    Returns:
        The number of aircraft that ended, or ``STATUS_BAD_ACTION`` (nothing changed) if an action
        is NaN or infinite.
    """
    if not _all_finite(actions):
        return STATUS_BAD_ACTION
    n = flights.shape[0]
    per = (n + n_chunks - 1) // n_chunks
    done = np.zeros(n_chunks, dtype=np.int64)
    for c in prange(n_chunks):
        lo = c * per
        hi = min(n, lo + per)
        if lo < hi:
            done[c] = _step_range(t, flights, obs, actions, values, flags, lo, hi)
    return done.sum()


@njit(cache=True)
def start_flights(t, flights, obs, indices, offsets, wind_rows, scales, status_out):  # fmt: skip
    """Start new flights for the aircraft ``indices``.

    For aircraft ``i = indices[j]`` the state is the reference's initial state plus ``offsets[j]``
    with the airspeed lowered by the wind (profile ``wind_rows[j]``) at the initial altitude;
    actuator positions, previous action, metrics, step count, aero scale ``scales[j]`` and wind
    are set and the observation is written. ``status_out[j]`` is the ``flight_status`` of the
    initial state; an aircraft whose status is not OK is left unchanged.

    Returns:
        The number of aircraft whose initial state is not flyable.
    """
    m = model_from_table(t)
    mask = view1(t, SLOT_MASK)
    params = view1(t, SLOT_PARAMS)
    initial = view1(t, SLOT_INITIAL)
    f, o = borrow(flights), borrow(obs)
    s, sd, sdd, x = np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    reference_at(
        params[PARAM_REF_DT], view2(t, SLOT_REF_STATE), view2(t, SLOT_REF_DOT),
        view2(t, SLOT_REF_DDOT), 0.0, s, sd, sdd,
    )  # fmt: skip
    previous = initial[INITIAL_PREVIOUS : INITIAL_PREVIOUS + 2]
    winds = winds_from_table(t)
    bad = 0
    for j in range(indices.shape[0]):
        i = indices[j]
        for q in range(6):
            x[q] = initial[INITIAL_X + q] + offsets[j, q]
        k = wind_rows[j]
        wind = wind_row(winds, k)
        w0, _ = wind_at(wind.kind, wind.altitude_ft, wind.wind_fps, x[IH])
        x[IV] -= w0
        st = flight_status(m, x, params[PARAM_GROUND])
        status_out[j] = st
        if st != STATUS_OK:
            bad += 1
            continue
        row = f[i]
        # element by element: a slice assignment compiles its size check's error message
        for q in range(row.shape[0]):
            row[q] = 0.0
        for q in range(6):
            row[FLIGHT_X + q] = x[q]
        for q in range(2):
            row[FLIGHT_ACTUATOR + q] = initial[INITIAL_ACTUATOR + q]
            row[FLIGHT_PREVIOUS + q] = previous[q]
        e0 = abs((x[IH] - s[IH]) * mask[IH])
        row[FLIGHT_METRICS + METRIC_PREV] = e0
        row[FLIGHT_METRICS + METRIC_EMAX] = e0
        for q in range(3):
            row[FLIGHT_SCALE + q] = scales[j, q]
        row[FLIGHT_WIND] = k
        encode_into(x, s, sd, sdd, mask, previous, 0.0, params[PARAM_DURATION], o[i])
    return bad
