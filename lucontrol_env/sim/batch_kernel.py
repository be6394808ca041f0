"""Compiled drivers of the vector environment: one call steps (or resets) N aircraft.

Every aircraft goes through :func:`lucontrol_env.sim.kernel.env_step`, the single environment's step,
so the numbers are the same. Per-environment arrays have a leading axis of N: rows
(N, ``ROW_LEN``) float64 (state, actuator, previous action, metrics, aero scale, reward terms; see
:mod:`lucontrol_env.sim.kernel`), obs (N, ``OBS_DIM``) float32, steps (N,) int64, wind_index (N,)
int32, actions (N, 2), rewards (N,), terminated / truncated / autoreset (N,) bool, status (N,) int8.
Wind profiles are padded rows: kind (P,), altitude and wind (P, L), length (P,). Shared arrays
(tables, reference, limits) come through an :class:`~lucontrol_env.model.array_table.ArrayTable` and
per-environment arrays are used without reference counts (:func:`~lucontrol_env.model.array_table.borrow`),
so threads never contend for a count.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from lucontrol_env.model.state import IH, IV
from lucontrol_env.model.wind import wind_at
from lucontrol_env.sim.kernel import (
    METRIC_EMAX,
    METRIC_PREV,
    PARAM_DT,
    PARAM_DURATION,
    PARAM_GROUND,
    PARAM_LAG,
    PARAM_MAX_STEPS,
    PARAM_RATE,
    PARAM_REF_DT,
    PARAM_SUBSTEPS,
    ROW_ACTUATOR,
    ROW_METRICS,
    ROW_PREVIOUS,
    ROW_SCALE,
    ROW_TERMS,
    ROW_X,
    SLOT_LOWER,
    SLOT_MASK,
    SLOT_REF_DDOT,
    SLOT_REF_DOT,
    SLOT_REF_STATE,
    SLOT_UPPER,
    STATUS_BAD_ACTION,
    STATUS_OK,
    borrow,
    env_step,
    flight_status,
    model_from_table,
    view1,
    view2,
)
from lucontrol_env.sim.observation import encode_into
from lucontrol_env.tasks.references import reference_at


@njit(cache=True)
def _batch_range(
    t, params, wind_kind, wind_alt, wind_fps, wind_len, rows, obs, steps, wind_index, actions,
    rewards, terminated, truncated, autoreset, status, lo, hi,
):  # fmt: skip
    m = model_from_table(t)
    lower, upper, mask = view1(t, SLOT_LOWER), view1(t, SLOT_UPPER), view1(t, SLOT_MASK)
    rs, rd, rdd = view2(t, SLOT_REF_STATE), view2(t, SLOT_REF_DOT), view2(t, SLOT_REF_DDOT)
    dt, ns = params[PARAM_DT], int(params[PARAM_SUBSTEPS])
    rate, lag, ref_dt = params[PARAM_RATE], params[PARAM_LAG], params[PARAM_REF_DT]
    duration, max_steps = params[PARAM_DURATION], int(params[PARAM_MAX_STEPS])
    ground = params[PARAM_GROUND]
    r, o, wa, wf = borrow(rows), borrow(obs), borrow(wind_alt), borrow(wind_fps)
    # The scratch is reached through reference-count-free views; ``scratch`` owns it and is read
    # after the loop, so it outlives them.
    scratch = np.zeros(32)
    s = borrow(scratch)
    work = s[:30].reshape((5, 6))
    a = s[30:32]
    n_done = 0
    for i in range(lo, hi):
        if autoreset[i]:  # reset before this call (next-step autoreset): the action is ignored
            rewards[i] = 0.0
            terminated[i] = False
            truncated[i] = False
            autoreset[i] = False
            status[i] = STATUS_OK
            continue
        a[0] = actions[i, 0]
        a[1] = actions[i, 1]
        row = r[i]
        k = wind_index[i]
        n = wind_len[k]
        st = env_step(
            m, row[ROW_X:ROW_X + 6], row[ROW_ACTUATOR:ROW_ACTUATOR + 2],
            row[ROW_PREVIOUS:ROW_PREVIOUS + 2], a, steps[i] * dt, dt, ns, lower, upper,
            wind_kind[k], wa[k, :n], wf[k, :n], row[ROW_SCALE:ROW_SCALE + 3], rate, lag, ref_dt,
            rs, rd, rdd, mask, duration, ground, row[ROW_METRICS:ROW_METRICS + 6],
            row[ROW_TERMS:ROW_TERMS + 6], o[i], work,
        )  # fmt: skip
        steps[i] += 1
        status[i] = st
        rewards[i] = row[ROW_TERMS]
        term = st != STATUS_OK
        trunc = (not term) and steps[i] >= max_steps
        terminated[i] = term
        truncated[i] = trunc
        autoreset[i] = term or trunc
        if term or trunc:
            n_done += 1
    return n_done + 0 * scratch.size  # keeps ``scratch`` alive to here


@njit(cache=True)
def _all_finite(actions: np.ndarray) -> bool:
    for i in range(actions.shape[0]):
        if not (np.isfinite(actions[i, 0]) and np.isfinite(actions[i, 1])):
            return False
    return True


@njit(cache=True)
def batch_step(
    t, params, wind_kind, wind_alt, wind_fps, wind_len, rows, obs, steps, wind_index, actions,
    rewards, terminated, truncated, autoreset, status,
):  # fmt: skip
    """Step every environment (serially); see :func:`batch_step_parallel`."""
    if not _all_finite(actions):
        return STATUS_BAD_ACTION
    return _batch_range(
        t, params, wind_kind, wind_alt, wind_fps, wind_len, rows, obs, steps, wind_index, actions,
        rewards, terminated, truncated, autoreset, status, 0, rows.shape[0],
    )  # fmt: skip


@njit(cache=True, parallel=True)
def batch_step_parallel(
    t, params, wind_kind, wind_alt, wind_fps, wind_len, rows, obs, steps, wind_index, actions,
    rewards, terminated, truncated, autoreset, status, n_chunks,
):  # fmt: skip
    """Step every environment, ``n_chunks`` contiguous chunks spread over the threads.

    Environments flagged in ``autoreset`` were reset before the call (next-step autoreset): they
    get reward 0, are neither terminated nor truncated, and their flag is cleared. Every other
    environment takes one :func:`env_step` with its row of ``actions``; ``autoreset`` then flags
    the ones that ended (terminated, or truncated at ``PARAM_MAX_STEPS``).

    Returns:
        The number of environments that ended, or ``STATUS_BAD_ACTION`` (nothing changed) if an
        action is NaN or infinite.
    """
    if not _all_finite(actions):
        return STATUS_BAD_ACTION
    n = rows.shape[0]
    per = (n + n_chunks - 1) // n_chunks
    done = np.zeros(n_chunks, dtype=np.int64)
    for c in prange(n_chunks):
        lo = c * per
        hi = min(n, lo + per)
        if lo < hi:
            done[c] = _batch_range(
                t, params, wind_kind, wind_alt, wind_fps, wind_len, rows, obs, steps, wind_index,
                actions, rewards, terminated, truncated, autoreset, status, lo, hi,
            )  # fmt: skip
    return done.sum()


@njit(cache=True)
def batch_reset(
    t, params, wind_kind, wind_alt, wind_fps, wind_len, initial_state, initial_actuator,
    initial_previous, indices, offsets, new_wind_index, new_scale, rows, obs, steps, wind_index,
    status_out,
):  # fmt: skip
    """Start new flights for the environments ``indices`` (as ``LuFlightEnv.reset`` does).

    For environment ``i = indices[j]`` the state is ``initial_state + offsets[j]`` with the
    airspeed lowered by the wind at the initial altitude; controls, previous action, metrics, step
    count, aero scale and wind are set and the observation is written. ``status_out[j]`` is the
    :func:`flight_status` of the initial state; an environment whose status is not OK is left
    unchanged.

    Returns:
        The number of environments whose initial state is not flyable.
    """
    m = model_from_table(t)
    mask = view1(t, SLOT_MASK)
    r, o, wa, wf = borrow(rows), borrow(obs), borrow(wind_alt), borrow(wind_fps)
    s, sd, sdd, x = np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    reference_at(
        params[PARAM_REF_DT], view2(t, SLOT_REF_STATE), view2(t, SLOT_REF_DOT),
        view2(t, SLOT_REF_DDOT), 0.0, s, sd, sdd,
    )  # fmt: skip
    bad = 0
    for j in range(indices.shape[0]):
        i = indices[j]
        for q in range(6):
            x[q] = initial_state[q] + offsets[j, q]
        k = new_wind_index[j]
        n = wind_len[k]
        w0, _ = wind_at(wind_kind[k], wa[k, :n], wf[k, :n], x[IH])
        x[IV] -= w0
        st = flight_status(m, x, params[PARAM_GROUND])
        status_out[j] = st
        if st != STATUS_OK:
            bad += 1
            continue
        row = r[i]
        row[:] = 0.0
        row[ROW_X : ROW_X + 6] = x
        row[ROW_ACTUATOR : ROW_ACTUATOR + 2] = initial_actuator
        row[ROW_PREVIOUS : ROW_PREVIOUS + 2] = initial_previous
        e0 = abs((x[IH] - s[IH]) * mask[IH])
        row[ROW_METRICS + METRIC_PREV] = e0
        row[ROW_METRICS + METRIC_EMAX] = e0
        row[ROW_SCALE : ROW_SCALE + 3] = new_scale[j]
        steps[i] = 0
        wind_index[i] = k
        encode_into(x, s, sd, sdd, mask, initial_previous, 0.0, params[PARAM_DURATION], o[i])
    return bad
