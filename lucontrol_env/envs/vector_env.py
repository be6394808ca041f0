"""The natively batched vector environment: N aircraft held as arrays, stepped in one compiled call.

:class:`LuVectorEnv` is a :class:`gymnasium.vector.VectorEnv` over N copies of one
:class:`~lucontrol_env.envs.LuFlightEnv` configuration (its *template*). Each step is one call of
:func:`batch_step_parallel`, which runs :func:`lucontrol_env.sim.kernel.env_step` for every aircraft on
all threads; that is the single environment's step, so with the same seeds and actions the N
trajectories are bit for bit those of N single environments. Tables and reference are shared; each
environment owns a few hundred bytes (:meth:`LuVectorEnv.memory_per_env_bytes`).

Autoreset follows Gymnasium 1.x (``metadata["autoreset_mode"]``):

* ``NEXT_STEP`` (default): an environment that ends at step t returns its final observation; at
  step t + 1 it is reset instead of stepped (its action is ignored) and returns the first
  observation of the new episode with reward 0, neither terminated nor truncated.
* ``SAME_STEP``: the ended environment is reset in the same call; ``info["final_obs"]`` and
  ``info["final_info"]`` hold what it ended with.
* ``DISABLED``: ended environments must be reset with ``reset(options={"reset_mask": mask})``.

Infos follow Gymnasium's vector convention (a key holds an array over environments, ``_key`` its
mask): at episode end ``episode_metrics`` (the single env's metrics: E_max, E_bar, Mach error,
Challenge limits, crash, ...) and ``termination_reason``; at a reset ``perturbation``, ``wind`` and
``aero_scale``; with ``step_info=True`` (the default) also the reward terms, time and
clipped-action counts of every step, as a ``SyncVectorEnv`` of single envs gives them.

``max_episode_steps`` (as ``gym.make_vec(..., max_episode_steps=N)`` passes it) truncates episodes
after N steps, with the metrics of the flight so far in ``info["episode_metrics"]``
(``reason`` "max_episode_steps reached"). With ``render_mode="rgb_array"`` ``render()`` draws
environment 0 as the single env draws itself.

Create one with ``gym.make_vec(ENV_ID, num_envs=N, vectorization_mode="vector_entry_point")`` or
directly, ``LuVectorEnv(LuFlightEnv(reference, ...), num_envs=N)``.
"""

from __future__ import annotations

import time
from typing import Any

import numba
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from lucontrol_env.envs.flight_env import LuFlightEnv, episode_summary, ground_param
from lucontrol_env.envs.vector_infos import (
    GeneratorStates,
    WindTable,
    episode_infos,
    reset_infos,
    step_infos,
)
from lucontrol_env.envs.wrappers import TIME_LIMIT_REASON
from lucontrol_env.model.state import IH, IV
from lucontrol_env.model.wind import make_wind
from lucontrol_env.sim.batch_kernel import batch_reset, batch_step, batch_step_parallel
from lucontrol_env.sim.kernel import (
    METRIC_CLIPPED,
    METRIC_EINT,
    METRIC_EMAX,
    METRIC_TIME,
    PARAM_DT,
    PARAM_DURATION,
    PARAM_GROUND,
    PARAM_LAG,
    PARAM_LEN,
    PARAM_MAX_STEPS,
    PARAM_RATE,
    PARAM_REF_DT,
    PARAM_SUBSTEPS,
    ROW_ACTUATOR,
    ROW_LEN,
    ROW_METRICS,
    ROW_TERMS,
    ROW_X,
    STATUS_BAD_ACTION,
    STATUS_CRASH,
    STATUS_OK,
    STATUS_REASONS,
    shared_table,
)
from lucontrol_env.sim.observation import OBS_DIM
from lucontrol_env.tasks.scenarios import Perturbation, parse_aero_scale, parse_perturbation

#: Below this many environments a step runs on one thread (thread start-up costs more than it saves).
PARALLEL_MIN_ENVS = 128
#: Chunks per thread of a parallel step (load balance: ended environments cost nothing).
CHUNKS_PER_THREAD = 4
#: Every this many steps the slower of serial and parallel stepping is timed again.
PROBE_EVERY = 100
_OPTION_KEYS = ("perturbation", "wind", "aero_scale", "reset_mask")
_MAX_THREADS: int = getattr(numba.config, "NUMBA_NUM_THREADS", 1)


class LuVectorEnv(VectorEnv):
    """N aircraft flying one :class:`LuFlightEnv` configuration, stepped in one compiled call.

    Args:
        template: The single environment whose configuration every copy flies (reference,
            perturbation, wind, aero scale, control interval, randomisation, actuator options). It
            is never stepped.
        num_envs: Number of environments N.
        autoreset_mode: Gymnasium's ``AutoresetMode`` (or its value string); default ``NEXT_STEP``.
        step_info: Also put every step's reward terms, time and clipped-action count in ``info``.
        n_threads: Threads of a parallel step (default Numba's current number of threads).
        max_episode_steps: Truncate every episode after this many steps (default: at the end of
            the reference, ``template.max_episode_steps``).

    Raises:
        ValueError: On a bad argument (the message says what is allowed).
    """

    metadata = {"render_modes": ["rgb_array"], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        template: LuFlightEnv,
        num_envs: int,
        *,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        step_info: bool = True,
        n_threads: int | None = None,
        max_episode_steps: int | None = None,
    ) -> None:
        if not isinstance(template, LuFlightEnv):
            raise ValueError(f"template must be a LuFlightEnv; got {type(template).__name__}")
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
            raise ValueError(f"num_envs must be a positive integer; got {num_envs!r}")
        if num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer; got {num_envs!r}")
        mode = _autoreset_mode(autoreset_mode)
        threads = numba.get_num_threads() if n_threads is None else int(n_threads)
        if not 1 <= threads <= _MAX_THREADS:
            raise ValueError(f"n_threads must be within [1, {_MAX_THREADS}]; got {n_threads!r}")
        n = int(num_envs)
        self.template = template
        self.num_envs = n
        self.autoreset_mode = mode
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.render_mode = template.render_mode
        self.step_info = bool(step_info)
        self.n_threads = threads
        self.single_observation_space = template.observation_space
        self.single_action_space = template.action_space
        self.observation_space = batch_space(template.observation_space, n)
        self.action_space = batch_space(template.action_space, n)
        self.reference = template.reference
        self.reference_steps = template.max_episode_steps
        self.max_episode_steps = _episode_steps(max_episode_steps, template.max_episode_steps)

        t = template
        self._table = shared_table(
            t.airframe.arrays, t._ref_state, t._ref_dot, t._ref_ddot, t._mask, t._lower, t._upper
        )
        self._params = np.zeros(PARAM_LEN)
        p = self._params
        p[PARAM_DT], p[PARAM_SUBSTEPS] = t.control_dt_s, t.n_substeps
        p[PARAM_RATE], p[PARAM_LAG] = t.rate_limit_rad_s, t.engine_lag_s
        p[PARAM_REF_DT], p[PARAM_DURATION] = t.reference.dt_s, t.reference.duration_s
        p[PARAM_MAX_STEPS] = self.max_episode_steps
        p[PARAM_GROUND] = ground_param(t.ground_altitude_ft)
        u0 = np.clip(t.reference.initial_control, t._lower, t._upper)
        self._initial_actuator = np.ascontiguousarray(u0, dtype=np.float64)
        self._initial_previous = 2.0 * (u0 - t._lower) / (t._upper - t._lower) - 1.0
        self._initial_state = np.ascontiguousarray(t.reference.initial_state, dtype=np.float64)
        self._winds = WindTable()
        self._default_wind = self._winds.index(t.wind)

        # Per-environment state (memory_per_env_bytes counts these arrays).
        self._rows = np.zeros((n, ROW_LEN))
        self._obs = np.zeros((n, OBS_DIM), dtype=np.float32)
        self._steps = np.zeros(n, dtype=np.int64)
        self._wind = np.zeros(n, dtype=np.int32)
        self._rewards = np.zeros(n)
        self._terminated = np.zeros(n, dtype=bool)
        self._truncated = np.zeros(n, dtype=bool)
        self._autoreset = np.zeros(n, dtype=bool)
        self._status = np.zeros(n, dtype=np.int8)
        self._generators = GeneratorStates(n)
        self._pending = 0
        self._started = False
        self._history: list[tuple[float, ...]] = []  # environment 0's, with render_mode
        self._cost = np.zeros(2)  # moving average of a step's wall time: serial, parallel
        self._samples = np.zeros(2, dtype=np.int64)
        #: Metrics of the environments that ended at the last step (env index -> the single env's
        #: ``info["episode_metrics"]`` dict).
        self.episode_summaries: dict[int, dict[str, Any]] = {}

    # ------------------------------------------------------------------ Gymnasium API
    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every environment, or those of ``options["reset_mask"]``.

        Args:
            seed: ``None``, an int (environment i gets ``seed + i``, as Gymnasium's vector envs do)
                or one seed (or ``None``) per environment.
            options: ``perturbation``, ``wind``, ``aero_scale`` (as for the single env, for every
                environment reset) and ``reset_mask`` (bool array over the environments).

        Returns:
            The batched observations (a copy) and the reset infos.
        """
        options = dict(options or {})
        unknown = sorted(set(options) - set(_OPTION_KEYS))
        if unknown:
            raise ValueError(f"unknown reset options {unknown}; allowed: {list(_OPTION_KEYS)}")
        n = self.num_envs
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            super().reset(seed=int(seed))
            seeds: list[int | None] = [int(seed) + i for i in range(n)]
        elif seed is None:
            seeds = [None] * n
        else:
            seeds = list(seed)  # type: ignore[arg-type]
            if len(seeds) != n:
                raise ValueError(f"seed must be None, an int or {n} seeds; got {len(seeds)} seeds")
        mask = options.pop("reset_mask", None)
        if mask is None:
            index = np.arange(n)
        else:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(
                    f"reset_mask must be a bool array of shape ({n},) with at least one True"
                )
            index = np.flatnonzero(mask)
        infos = self._reset_envs(index, [seeds[i] for i in index], options)
        self._terminated[index] = False
        self._truncated[index] = False
        self._autoreset[index] = False
        self._pending = int(self._autoreset.sum())
        self._started = True
        self.episode_summaries = {}
        return self._obs.copy(), infos

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every environment with its row of ``actions`` (shape (N, 2), values in [-1, 1]).

        Raises:
            ValueError: If ``actions`` has the wrong shape or holds NaN or infinity.
            RuntimeError: Before the first reset, or (``DISABLED`` mode) when an ended environment
                was not reset.
        """
        if not self._started:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(actions)
        if a.shape != (self.num_envs, 2):
            raise ValueError(
                f"actions must have shape ({self.num_envs}, 2) (stabilator, throttle in [-1, 1] "
                f"per environment); got {a.shape}"
            )
        # float64 only (one compiled specialisation; float32 converts exactly), native byte order
        if a.dtype.char != "d" or not a.dtype.isnative:
            a = a.astype(np.float64)
        if self._pending and not np.isfinite(a).all():  # before the autoresets change anything
            _raise_bad_actions(a)
        infos: dict[str, Any] = {}
        mode = self.autoreset_mode
        if self._pending:
            if mode is AutoresetMode.DISABLED:
                ended = np.flatnonzero(self._autoreset)[:10].tolist()
                raise RuntimeError(
                    f"environments {ended} ended; with autoreset_mode DISABLED reset them with "
                    "reset(options={'reset_mask': mask}) before stepping"
                )
            # NEXT_STEP: reset the environments that ended at the last step.
            index = np.flatnonzero(self._autoreset)
            infos = self._reset_envs(index, [None] * index.size, {})
        stepped = ~self._autoreset if self.step_info else None
        stepped0 = not self._autoreset[0]
        n_done = self._run_step(a)
        if n_done == STATUS_BAD_ACTION:  # the kernel checked before changing anything
            _raise_bad_actions(a)
        self.episode_summaries = {}
        if n_done:
            ended = np.flatnonzero(self._autoreset)
            self.episode_summaries = {int(i): self._summary(int(i)) for i in ended}
            end_info = episode_infos(
                self.num_envs, ended, [self.episode_summaries[int(i)] for i in ended]
            )
            if mode is AutoresetMode.SAME_STEP:
                infos["final_obs"] = np.zeros_like(self._obs)
                infos["final_obs"][ended] = self._obs[ended]
                infos["_final_obs"] = self._autoreset.copy()
                infos["final_info"] = end_info
                infos["_final_info"] = self._autoreset.copy()
            else:
                infos.update(end_info)
        if stepped is not None:
            infos.update(
                step_infos(
                    self._rows[:, ROW_TERMS : ROW_TERMS + 6], stepped, self.time_s,
                    self._rows[:, ROW_METRICS + METRIC_CLIPPED],
                )
            )  # fmt: skip
            infos.update(self._running_metrics(stepped))
        obs = self._obs.copy()
        rewards = self._rewards.copy()
        terminated = self._terminated.copy()
        truncated = self._truncated.copy()
        if self.render_mode is not None and stepped0:
            self._history.append(self._history_row())
        if n_done and mode is AutoresetMode.SAME_STEP:
            infos.update(self._reset_envs(ended, [None] * ended.size, {}))
            obs[ended] = self._obs[ended]
            self._autoreset[ended] = False
            n_done = 0
        self._pending = n_done
        return obs, rewards, terminated, truncated, infos

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """With ``render_mode="rgb_array"``: environment 0's frame (its current episode, drawn as
        :meth:`LuFlightEnv.render` draws it), an RGB array (320, 480, 3); else ``None``."""
        if self.render_mode != "rgb_array" or not self._started:
            return None
        from lucontrol_env.envs.render import draw_frame

        t = self.template
        actuator = self._rows[0, ROW_ACTUATOR : ROW_ACTUATOR + 2]
        return draw_frame(
            np.asarray(self._history), t.reference.duration_s, actuator, t._lower, t._upper
        )

    def _running_metrics(self, stepped: np.ndarray) -> dict[str, Any]:
        """E_max, E_bar (ft) of every flight so far and its crash/departure flags (the single
        env's :func:`~lucontrol_env.envs.flight_env.running_metrics`), vector convention."""
        m = self._rows[:, ROW_METRICS : ROW_METRICS + 6]
        flown = m[:, METRIC_TIME]
        status = self._status
        values = {
            "E_max_ft": m[:, METRIC_EMAX].copy(),
            "E_bar_ft": np.divide(
                m[:, METRIC_EINT], flown, out=np.zeros(self.num_envs), where=flown > 0
            ),
            "crashed": status == STATUS_CRASH,
            "departed": (status != STATUS_OK) & (status != STATUS_CRASH),
        }
        infos: dict[str, Any] = {}
        for key, value in values.items():
            infos[key] = value
            infos[f"_{key}"] = stepped
        return infos

    def _history_row(self) -> tuple[float, ...]:
        """Environment 0's row of the render history (the single env's layout)."""
        x = self._rows[0, ROW_X : ROW_X + 6]
        u = self._rows[0, ROW_ACTUATOR : ROW_ACTUATOR + 2]
        t = float(self._steps[0]) * self.template.control_dt_s
        h_ref = self.template.reference.at(t)[0][IH]
        return (t, x[IH], h_ref, x[2], x[1], u[0], u[1])

    # ------------------------------------------------------------------ inspection
    @property
    def state(self) -> np.ndarray:
        """A copy of the physical states, shape (N, 6), internal units."""
        return self._rows[:, ROW_X : ROW_X + 6].copy()

    @property
    def time_s(self) -> np.ndarray:
        """Time since the start of each environment's episode, shape (N,)."""
        return self._steps * self.template.control_dt_s

    def episode_metrics(self, index: int) -> dict[str, Any]:
        """Metrics of environment ``index``'s flight so far (complete at episode end)."""
        return self._summary(int(index))

    def memory_per_env_bytes(self) -> float:
        """Bytes of per-environment arrays divided by N (shared tables and reference excluded)."""
        arrays: tuple[np.ndarray, ...] = (
            self._rows, self._obs, self._steps, self._wind, self._rewards, self._terminated,
            self._truncated, self._autoreset, self._status, *self._generators.arrays,
        )  # fmt: skip
        return sum(a.nbytes for a in arrays) / self.num_envs

    # ------------------------------------------------------------------ internals
    def _run_step(self, actions: np.ndarray) -> int:
        """One compiled step of every environment, on one thread or on ``n_threads``.

        Both give the same numbers (each aircraft runs the same code); which is faster depends on
        N and on how busy the machine is, so the cost of each is tracked (a moving average of the
        call's wall time) and the cheaper one used, the other tried again every ``PROBE_EVERY``
        calls.
        """
        w = self._winds
        args: tuple[Any, ...] = (
            self._table.table, self._params, w.kind, w.altitude_ft, w.wind_fps, w.length,
            self._rows, self._obs, self._steps, self._wind, actions, self._rewards,
            self._terminated, self._truncated, self._autoreset, self._status,
        )  # fmt: skip
        if self.num_envs < PARALLEL_MIN_ENVS or self.n_threads == 1:
            return int(batch_step(*args))
        cost, samples = self._cost, self._samples
        if samples.min() < 2:  # the first two calls of each are warm-up and first estimate
            parallel = bool(samples[1] <= samples[0])
        else:
            parallel = bool(cost[1] <= cost[0])
            if samples.sum() % PROBE_EVERY == 0:
                parallel = not parallel
        start = time.perf_counter()
        n_done = self._parallel_step(args) if parallel else int(batch_step(*args))
        elapsed = time.perf_counter() - start
        k = int(parallel)
        cost[k] = elapsed if samples[k] < 2 else 0.8 * cost[k] + 0.2 * elapsed
        samples[k] += 1
        return n_done

    def _parallel_step(self, args: tuple[Any, ...]) -> int:
        previous = numba.get_num_threads()
        if previous != self.n_threads:
            numba.set_num_threads(self.n_threads)
        try:
            # chunks are handed out one at a time, so a thread slowed by other work takes fewer
            with numba.parallel_chunksize(1):
                kernel: Any = batch_step_parallel
                return int(kernel(*args, self.n_threads * CHUNKS_PER_THREAD))
        finally:
            if previous != self.n_threads:
                numba.set_num_threads(previous)

    @property
    def parallel_fraction(self) -> float:
        """Fraction of the steps so far that ran on several threads."""
        total = self._samples.sum()
        return float(self._samples[1] / total) if total else 0.0

    def _reset_envs(
        self, index: np.ndarray, seeds: list[int | None], options: dict[str, Any]
    ) -> dict[str, Any]:
        """Start new episodes for ``index``; returns their reset infos (vector convention)."""
        t = self.template
        k = index.size
        offsets = np.empty((k, 6))
        winds = np.empty(k, dtype=np.int32)
        scales = np.empty((k, 3))
        perts: list[Perturbation] | None = None
        spec = t.randomisation
        if spec is not None:
            perts = []
            for j, i in enumerate(index):
                gen = self._generators.load(int(i), seeds[j])
                pert, wind_on, scale = spec.sample(gen)
                self._generators.store(int(i))
                perts.append(pert)
                offsets[j] = pert.offset_vector()
                winds[j] = 1 if wind_on else 0
                scales[j] = scale
        else:  # nothing random: the generators are never drawn from, so seeds change nothing
            offsets[:] = t.perturbation.offset_vector()
            winds[:] = self._default_wind
            scales[:] = t.aero_scale
        if "perturbation" in options:
            pert = parse_perturbation(options["perturbation"])
            perts = None
            offsets[:] = pert.offset_vector()
        else:
            pert = t.perturbation
        if "wind" in options:
            winds[:] = self._winds.index(make_wind(options["wind"]))
        if "aero_scale" in options:
            scales[:] = parse_aero_scale(options["aero_scale"])
        status = np.zeros(k, dtype=np.int8)
        w = self._winds
        bad = batch_reset(
            self._table.table, self._params, w.kind, w.altitude_ft, w.wind_fps, w.length,
            self._initial_state, self._initial_actuator, self._initial_previous,
            index.astype(np.int64), offsets, winds, scales, self._rows, self._obs, self._steps,
            self._wind, status,
        )  # fmt: skip
        if bad:
            j = int(np.flatnonzero(status != STATUS_OK)[0])
            shown = (perts[j] if perts is not None else pert).as_dict()
            raise ValueError(
                f"the perturbed initial state of environment {int(index[j])} is not flyable "
                f"({STATUS_REASONS[int(status[j])]}); perturbation {shown}"
            )
        if self.render_mode is not None and index[0] == 0:
            self._history = [self._history_row()]
        names = [w.name(int(k)) for k in winds]
        return reset_infos(
            self.num_envs, index, perts if perts is not None else pert, names, scales
        )

    def _summary(self, i: int) -> dict[str, Any]:
        metrics = self._rows[i, ROW_METRICS : ROW_METRICS + 6]
        summary = episode_summary(
            metrics,
            int(self._status[i]),
            self.template.reference.duration_s,
            bool(self.template._mask[IV]),
        )
        if self._status[i] == STATUS_OK and self._steps[i] < self.reference_steps:
            summary.update(reason=TIME_LIMIT_REASON, finished=False, within_challenge_limits=False)
        return summary


def _autoreset_mode(value: Any) -> AutoresetMode:
    """An ``AutoresetMode`` from itself, its value (``"SameStep"``) or its name (``"SAME_STEP"``,
    ``"same_step"``). TorchRL's ``GymWrapper`` takes ``SAME_STEP`` or ``DISABLED`` (preferred)."""
    if isinstance(value, AutoresetMode):
        return value
    for mode in AutoresetMode:
        if isinstance(value, str) and value.replace("_", "").lower() == mode.value.lower():
            return mode
    allowed = [m.value for m in AutoresetMode]
    raise ValueError(
        f"autoreset_mode must be one of {allowed} (or AutoresetMode.NEXT_STEP, ...); got {value!r}"
    )


def _episode_steps(max_episode_steps: Any, reference_steps: int) -> int:
    """The truncation step count: ``max_episode_steps`` (a positive int), at most the reference's."""
    if max_episode_steps is None:
        return int(reference_steps)
    if isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, (int, np.integer)):
        raise ValueError(f"max_episode_steps must be a positive integer; got {max_episode_steps!r}")
    if max_episode_steps < 1:
        raise ValueError(f"max_episode_steps must be a positive integer; got {max_episode_steps!r}")
    return int(min(max_episode_steps, reference_steps))


def _raise_bad_actions(actions: np.ndarray) -> None:
    bad = np.flatnonzero(~np.isfinite(actions).all(axis=1))
    raise ValueError(f"actions contain NaN or infinity (environments {bad[:10].tolist()})")


# ---------------------------------------------------------------------- construction by env id
_VECTOR_KEYS = ("autoreset_mode", "step_info", "n_threads", "max_episode_steps")
_POINT_TO_POINT_KEYS = (
    "h0_ft", "mach0", "hf_ft", "machf", "tau_h_s", "tau_v_s", "tau_theta_s", "duration_s",
)  # fmt: skip
#: The vector entry point of every registered id (``gym.register(vector_entry_point=...)``).
VECTOR_ENTRY_POINTS: dict[str, str] = {
    "LuClimb-v0": "lucontrol_env.envs.vector_env:make_climb_vector_env",
    "LuPointToPoint-v0": "lucontrol_env.envs.vector_env:make_point_to_point_vector_env",
    "LuChallenge1-v0": "lucontrol_env.envs.vector_env:make_challenge_vector_env",
    "LuChallenge2-v0": "lucontrol_env.envs.vector_env:make_challenge_vector_env",
    "LuChallenge3-v0": "lucontrol_env.envs.vector_env:make_challenge_vector_env",
}


def make_vector_env(num_envs: int = 1, *, env_id: str | None = None, **kwargs: Any) -> LuVectorEnv:
    """A :class:`LuVectorEnv` of ``num_envs`` copies of a registered Lu environment.

    Args:
        num_envs: Number of environments N.
        env_id: A registered id (``lucontrol_env.ENV_IDS``). Without it the id is read from the
            arguments: ``task`` names a Challenge, point-to-point arguments a point-to-point task.
        **kwargs: The single environment's arguments (as for ``gym.make(env_id, ...)``), and
            ``autoreset_mode``, ``step_info``, ``n_threads``, ``max_episode_steps`` of
            :class:`LuVectorEnv`.

    Raises:
        ValueError: On an unknown id or argument, or when the id cannot be told from the arguments.
    """
    import gymnasium as gym
    from gymnasium.envs.registration import load_env_creator

    from lucontrol_env.envs.registration import ENV_IDS

    vector_kwargs = {k: kwargs.pop(k) for k in _VECTOR_KEYS if k in kwargs}
    if env_id is None:
        if "task" in kwargs:
            env_id = f"LuChallenge{kwargs['task']}-v0"
        elif any(k in kwargs for k in _POINT_TO_POINT_KEYS):
            env_id = "LuPointToPoint-v0"
        else:
            raise ValueError(
                "make_vector_env needs env_id= (one of " + ", ".join(ENV_IDS) + "); "
                "gym.make_vec finds it when the id is registered with its own entry point from "
                "lucontrol_env.envs.vector_env.VECTOR_ENTRY_POINTS"
            )
    if env_id not in ENV_IDS:
        raise ValueError(f"unknown env id {env_id!r}; allowed: {', '.join(ENV_IDS)}")
    spec = gym.spec(env_id)
    entry = spec.entry_point
    creator: Any = load_env_creator(entry) if isinstance(entry, str) else entry
    template = creator(**{**spec.kwargs, **kwargs})
    if not isinstance(template, LuFlightEnv):
        raise ValueError(f"{env_id} is not registered with a LuFlightEnv entry point")
    return LuVectorEnv(template, num_envs, **vector_kwargs)


def make_climb_vector_env(num_envs: int = 1, **kwargs: Any) -> LuVectorEnv:
    """Vector entry point of ``LuClimb-v0`` (see :func:`make_vector_env`)."""
    return make_vector_env(num_envs, env_id="LuClimb-v0", **kwargs)


def make_point_to_point_vector_env(num_envs: int = 1, **kwargs: Any) -> LuVectorEnv:
    """Vector entry point of ``LuPointToPoint-v0`` (see :func:`make_vector_env`)."""
    return make_vector_env(num_envs, env_id="LuPointToPoint-v0", **kwargs)


def make_challenge_vector_env(num_envs: int = 1, task: int = 1, **kwargs: Any) -> LuVectorEnv:
    """Vector entry point of ``LuChallenge1-v0`` .. ``LuChallenge3-v0`` (see :func:`make_vector_env`)."""
    if task not in (1, 2, 3):
        raise ValueError(f"task must be one of [1, 2, 3]; got {task!r}")
    return make_vector_env(num_envs, env_id=f"LuChallenge{task}-v0", task=task, **kwargs)
