"""The natively batched vector environment: N aircraft held as arrays, stepped in one compiled call.

``LuVectorEnv`` is a ``gymnasium.vector.VectorEnv`` over N aircraft flying one
``FlightConfig``. Each step is one compiled call of the flight core,
which runs ``lucontrol_env.sim.kernel.env_step`` for every aircraft (on several threads when
that is faster); that is the single environment's step, so with the same seeds and actions the N
trajectories are bit for bit those of N single environments. Tables and reference are shared; each
environment owns a few hundred bytes (``LuVectorEnv.memory_per_env_bytes``).

Autoreset follows Gymnasium 1.x (``metadata["autoreset_mode"]``):

* ``NEXT_STEP`` (default): an environment that ends at step t returns its final observation; at
  step t + 1 it is reset instead of stepped (its action is ignored) and returns the first
  observation of the new episode with reward 0, neither terminated nor truncated.
* ``SAME_STEP``: the ended environment is reset in the same call; ``info["final_obs"]`` and
  ``info["final_info"]`` hold what it ended with.
* ``DISABLED``: ended environments must be reset with ``reset(options={"reset_mask": mask})``.

Infos follow Gymnasium's vector convention (a key holds an array over environments, ``_key`` its
mask): at episode end ``episode_metrics`` (the single env's metrics: E_max, E_bar, Mach error,
Challenge limits, crash, ...) and ``termination_reason``, however the episode ends; at a reset
``perturbation``, ``wind`` and ``aero_scale``. With ``step_info=True`` also every step's reward
terms, time, clipped-action count and the metrics of the flight so far, the keys a
``SyncVectorEnv`` of single envs gives. They are off by default: a step's arrays are computed in
the compiled step, but a dozen more small arrays per call would cost a step at small N about
half again its time, for values only a reward study reads.

``max_episode_steps`` (as ``gym.make_vec(..., max_episode_steps=N)`` passes it) truncates episodes
after N steps, with the metrics of the flight so far in ``info["episode_metrics"]``
(``reason`` "max_episode_steps reached"). With ``render_mode="rgb_array"`` ``render()`` draws
environment 0 as the single env draws itself.

Create one with ``gym.make_vec(ENV_ID, num_envs=N, vectorization_mode="vector_entry_point")`` or
directly, ``LuVectorEnv(FlightConfig.build(reference, ...), num_envs=N)``. The aircraft fly in a
``FlightCore`` of N (``venv.core``), the single env's core with N lanes.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numba
import numpy as np
from gymnasium.envs.registration import load_env_creator
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from lucontrol_env.envs.config import (
    EPISODE_OPTION_KEYS,
    FlightConfig,
    check_options,
    single_spaces,
    vector_reset_seeds,
)
from lucontrol_env.envs.flight_env import LuFlightEnv
from lucontrol_env.envs.render import draw_frame, history_row
from lucontrol_env.envs.vector_infos import (
    GeneratorStates,
    autoreset_mode_of,
    episode_infos,
    episode_step_count,
    reset_infos,
)
from lucontrol_env.model.state import IV
from lucontrol_env.sim.core import MAX_THREADS, FlightCore
from lucontrol_env.sim.kernel import STATUS_BAD_ACTION, STATUS_OK, STATUS_REASONS
from lucontrol_env.sim.layout import (
    FLIGHT,
    FLIGHT_ENDED,
    FLIGHT_STATUS,
    FLIGHT_STEPS,
    FLIGHT_TERMINATED,
    FLIGHT_TRUNCATED,
    N_STEP_VALUES,
    STEP_OUT,
)
from lucontrol_env.sim.metrics import TIME_LIMIT_REASON, episode_summary
from lucontrol_env.tasks.catalog import (
    CLIMB_ID,
    ENV_IDS,
    POINT_TO_POINT_ID,
    challenge_env_id,
)
from lucontrol_env.tasks.scenarios import Perturbation

_OPTION_KEYS = (*EPISODE_OPTION_KEYS, "reset_mask")
#: The row of the core's step flags that says an aircraft was stepped (not reset instead).
STEPPED_ROW = STEP_OUT.offset("stepped") - N_STEP_VALUES


class LuVectorEnv(VectorEnv):
    """N aircraft flying one ``FlightConfig``, stepped in one
    compiled call.

    Args:
        config: The configuration every aircraft flies (reference, perturbation, wind, aero
            scale, control interval, randomisation, actuator options); a single env's ``config``.
        num_envs: Number of environments N.
        autoreset_mode: Gymnasium's ``AutoresetMode`` (or its value string); default ``NEXT_STEP``.
        step_info: Also put every step's reward terms, time, clipped-action count and running
            metrics in ``info`` (default off).
        n_threads: Threads of a parallel step (default Numba's current number of threads).
        max_episode_steps: Truncate every episode after this many steps (default: at the end of
            the reference, ``config.max_episode_steps``).

    Raises:
        ValueError: On a bad argument (the message says what is allowed).
    """

    metadata = {"render_modes": ["rgb_array"], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        config: FlightConfig,
        num_envs: int,
        *,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        step_info: bool = False,
        n_threads: int | None = None,
        max_episode_steps: int | None = None,
    ) -> None:
        if not isinstance(config, FlightConfig):
            raise ValueError(
                f"config must be a FlightConfig (a single env's .config); got {type(config).__name__}"
            )
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
            raise ValueError(f"num_envs must be a positive integer; got {num_envs!r}")
        if num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer; got {num_envs!r}")
        mode = autoreset_mode_of(autoreset_mode)
        threads = numba.get_num_threads() if n_threads is None else int(n_threads)
        if not 1 <= threads <= MAX_THREADS:
            raise ValueError(f"n_threads must be within [1, {MAX_THREADS}]; got {n_threads!r}")
        n = int(num_envs)
        self.config = config
        self.num_envs = n
        self.autoreset_mode = mode
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.render_mode = config.render_mode
        self.step_info = bool(step_info)
        self.n_threads = threads
        self.single_observation_space, self.single_action_space = single_spaces()
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self.reference = config.reference
        self.airframe = config.airframe
        self.reference_steps = config.max_episode_steps
        self.max_episode_steps = episode_step_count(max_episode_steps, config.max_episode_steps)
        self.control_dt_s = config.control_dt_s
        self.core = FlightCore(
            config.airframe, config.reference, config.flight_setup(self.max_episode_steps), n
        )
        self._default_wind = self.core.wind_row(config.wind)
        # Per-environment state (memory_per_env_bytes counts these arrays): the core's.
        self._table = self.core.table
        self._flights = self.core.flights
        self._obs = self.core.obs
        self._action_shape = (n, 2)
        self._values, self._step_flags = self.core.values, self.core.flags  # the step's outputs
        self._generators = GeneratorStates(n)
        # (perturbation, its state offsets, wind row, aero scale) of an unrandomised reset
        self._fixed_draw: tuple[Perturbation, np.ndarray, int, np.ndarray] | None = None
        self._pending = 0
        self._started = False
        self._history: list[tuple[float, ...]] = []  # environment 0's, with render_mode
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
        options = check_options(options, _OPTION_KEYS)
        n = self.num_envs
        seeds = vector_reset_seeds(seed, n)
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
        if isinstance(seed, (int, np.integer)):  # checked: not a bool
            super().reset(seed=int(seed))
        infos = self._reset_envs(index, [seeds[i] for i in index], options)
        self._flights[index, FLIGHT_TERMINATED] = 0.0
        self._flights[index, FLIGHT_TRUNCATED] = 0.0
        self._flights[index, FLIGHT_ENDED] = 0.0
        self._pending = int(np.count_nonzero(self._flights[:, FLIGHT_ENDED]))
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
        a = actions
        if not (
            # float64 and float32 (converted exactly in the step) have compiled specialisations
            type(a) is np.ndarray and a.shape == self._action_shape and a.dtype.char in "fd"
            and a.flags.c_contiguous and a.dtype.isnative
        ):  # fmt: skip
            a = self._as_actions(actions)
        if self._pending and not np.isfinite(a).all():  # before the autoresets change anything
            _raise_bad_actions(a)
        mode = self.autoreset_mode
        flights = self._flights
        infos: dict[str, Any] = {}
        if self._pending:
            if mode is AutoresetMode.DISABLED:
                ended = np.flatnonzero(flights[:, FLIGHT_ENDED])[:10].tolist()
                raise RuntimeError(
                    f"environments {ended} ended; with autoreset_mode DISABLED reset them with "
                    "reset(options={'reset_mask': mask}) before stepping"
                )
            # NEXT_STEP: reset the environments that ended at the last step.
            index = np.flatnonzero(flights[:, FLIGHT_ENDED])
            infos = self._reset_envs(index, [None] * index.size, {})
            flights[index, FLIGHT_ENDED] = 1.0  # not stepped this call: reward 0, flags cleared
        n_done = self.core.step(a, self.n_threads)
        if n_done == STATUS_BAD_ACTION:  # the kernel checked before changing anything
            _raise_bad_actions(a)
        if self.episode_summaries:
            self.episode_summaries = {}
        # What the step reported (layout STEP_OUT), one row per output over the environments.
        values, flags = self._values.copy(), self._step_flags.copy()
        obs = self._obs.copy()
        ended = self._end_infos(infos, obs) if n_done else None
        if self.step_info:  # the single env's step info, in the vector convention
            reward, r_h, r_theta, r_v, r_smooth, r_terminal, time_s, e_max, e_bar, clipped = values
            terminated, truncated, stepped, crashed, departed = flags
            step = {
                "reward_altitude": r_h, "_reward_altitude": stepped,
                "reward_pitch": r_theta, "_reward_pitch": stepped,
                "reward_velocity": r_v, "_reward_velocity": stepped,
                "reward_smoothness": r_smooth, "_reward_smoothness": stepped,
                "reward_terminal": r_terminal, "_reward_terminal": stepped,
                "time_s": time_s, "_time_s": stepped,
                "clipped_actions": clipped.astype(np.int64), "_clipped_actions": stepped,
                "E_max_ft": e_max, "_E_max_ft": stepped,
                "E_bar_ft": e_bar, "_E_bar_ft": stepped,
                "crashed": crashed, "_crashed": stepped,
                "departed": departed, "_departed": stepped,
            }  # fmt: skip
            if infos:
                infos.update(step)
            else:
                infos = step
        else:
            reward, terminated, truncated = values[0], flags[0], flags[1]
        if self.render_mode is not None and flags[STEPPED_ROW, 0]:
            self._history.append(self._history_row())
        if ended is not None and mode is AutoresetMode.SAME_STEP:
            infos.update(self._reset_envs(ended, [None] * ended.size, {}))
            obs[ended] = self._obs[ended]
            flights[ended, FLIGHT_ENDED] = 0.0
            n_done = 0
        self._pending = n_done
        return obs, reward, terminated, truncated, infos

    def _as_actions(self, actions: Any) -> np.ndarray:
        """``actions`` as a C-contiguous native float64 (N, 2) array; ValueError naming the problem."""
        a = np.asarray(actions)
        if a.shape != self._action_shape:
            raise ValueError(
                f"actions must have shape ({self.num_envs}, 2) (stabilator, throttle in [-1, 1] "
                f"per environment); got {a.shape}"
            )
        if a.dtype.kind not in "biuf":
            raise ValueError(
                f"actions must be real numbers (stabilator, throttle in [-1, 1]); got dtype {a.dtype}"
            )
        return np.ascontiguousarray(a, dtype=np.float64)

    def _end_infos(self, infos: dict[str, Any], obs: np.ndarray) -> np.ndarray:
        """Put the end infos of the environments that ended at this step into ``infos`` (under
        ``final_info`` with ``final_obs`` from ``obs`` in ``SAME_STEP`` mode); their indices."""
        ended_now = self._flights[:, FLIGHT_ENDED] != 0.0
        ended = np.flatnonzero(ended_now)
        self.episode_summaries = {int(i): self.episode_metrics(int(i)) for i in ended}
        end_info = episode_infos(self.num_envs, ended, list(self.episode_summaries.values()))
        if self.autoreset_mode is AutoresetMode.SAME_STEP:
            infos["final_obs"] = np.zeros_like(obs)
            infos["final_obs"][ended] = obs[ended]
            infos["_final_obs"] = ended_now
            infos["final_info"] = end_info
            infos["_final_info"] = ended_now.copy()
        else:
            infos.update(end_info)
        return ended

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """With ``render_mode="rgb_array"``: environment 0's frame (its current episode, drawn as
        ``LuFlightEnv.render`` draws it), an RGB array (320, 480, 3); else ``None``."""
        if self.render_mode != "rgb_array" or not self._started:
            return None
        m = self.core.action_map
        return draw_frame(
            np.asarray(self._history), self.reference.duration_s,
            self._flights[0, FLIGHT.actuator], m.lower, m.upper,
        )  # fmt: skip

    def _history_row(self) -> tuple[float, ...]:
        """Environment 0's row of the render history (the single env's layout)."""
        return history_row(self.core, 0, float(self._flights[0, FLIGHT_STEPS]) * self.control_dt_s)

    # ------------------------------------------------------------------ inspection
    @property
    def state(self) -> np.ndarray:
        """A copy of the physical states, shape (N, 6), internal units."""
        return self._flights[:, FLIGHT.x].copy()

    @property
    def time_s(self) -> np.ndarray:
        """Time since the start of each environment's episode, shape (N,)."""
        return self._flights[:, FLIGHT_STEPS] * self.control_dt_s

    def episode_metrics(self, index: int) -> dict[str, Any]:
        """Metrics of environment ``index``'s flight so far (complete at episode end; a flight
        cut short by ``max_episode_steps`` says so)."""
        row = self._flights[int(index)]
        status = int(row[FLIGHT_STATUS])
        summary = episode_summary(
            row[FLIGHT.metrics], status, self.reference.duration_s, bool(self.reference.mask[IV])
        )
        if status == STATUS_OK and row[FLIGHT_STEPS] < self.reference_steps:
            summary.update(reason=TIME_LIMIT_REASON, finished=False, within_challenge_limits=False)
        return summary

    def memory_per_env_bytes(self) -> float:
        """Bytes of per-environment arrays divided by N (shared tables and reference excluded)."""
        arrays: tuple[np.ndarray, ...] = (self._flights, self._obs, *self._generators.arrays)
        return sum(a.nbytes for a in arrays) / self.num_envs

    @property
    def parallel_fraction(self) -> float:
        """Fraction of the steps so far that ran on several threads."""
        return self.core.parallel_fraction

    # ------------------------------------------------------------------ internals
    def _reset_envs(
        self, index: np.ndarray, seeds: list[int | None], options: dict[str, Any]
    ) -> dict[str, Any]:
        """Start new episodes for ``index``; returns their reset infos (vector convention)."""
        cfg, core = self.config, self.core
        k = index.size
        offsets = np.empty((k, 6))
        winds = np.empty(k, dtype=np.int64)
        scales = np.empty((k, 3))
        perts: list[Perturbation] | Perturbation
        if cfg.randomisation is None:
            # nothing random: one draw for all, the generators are never drawn from (so seeds
            # change nothing); without options it is the same draw every time
            if options or self._fixed_draw is None:
                perts, wind, scale = cfg.draw_episode(None, options)
                draw = (perts, perts.offset_vector(), core.wind_row(wind), np.asarray(scale))
                if not options:
                    self._fixed_draw = draw
            else:
                draw = self._fixed_draw
            perts = draw[0]
            offsets[:], winds[:], scales[:] = draw[1], draw[2], draw[3]
        else:
            perts = []
            for j, i in enumerate(index):
                gen = self._generators.load(int(i), seeds[j])
                pert, wind, scale = cfg.draw_episode(gen, options)
                self._generators.store(int(i))
                perts.append(pert)
                offsets[j] = pert.offset_vector()
                winds[j] = core.wind_row(wind)
                scales[j] = scale
        status = core.start(index, offsets, winds, scales)
        if (status != STATUS_OK).any():
            j = int(np.flatnonzero(status != STATUS_OK)[0])
            pert = perts if isinstance(perts, Perturbation) else perts[j]
            raise ValueError(
                f"the perturbed initial state of environment {int(index[j])} is not flyable "
                f"({STATUS_REASONS[int(status[j])]}); perturbation {pert.as_dict()}"
            )
        if self.render_mode is not None and index[0] == 0:
            self._history = [self._history_row()]
        if isinstance(perts, Perturbation):
            names = [core.winds.name(int(winds[0]))] * k
        else:
            names = [core.winds.name(int(w)) for w in winds]
        return reset_infos(self.num_envs, index, perts, names, scales)


def _raise_bad_actions(actions: np.ndarray) -> None:
    bad = np.flatnonzero(~np.isfinite(actions).all(axis=1))
    raise ValueError(f"actions contain NaN or infinity (environments {bad[:10].tolist()})")


# ---------------------------------------------------------------------- construction by env id
_VECTOR_KEYS = ("autoreset_mode", "step_info", "n_threads", "max_episode_steps")
_POINT_TO_POINT_KEYS = (
    "h0_ft", "mach0", "hf_ft", "machf", "tau_h_s", "tau_v_s", "tau_theta_s", "duration_s",
)  # fmt: skip


def make_vector_env(num_envs: int = 1, *, env_id: str | None = None, **kwargs: Any) -> LuVectorEnv:
    """A ``LuVectorEnv`` of ``num_envs`` copies of a registered Lu environment.

    Args:
        num_envs: Number of environments N.
        env_id: A registered id (``lucontrol_env.ENV_IDS``). Without it the id is read from the
            arguments: ``task`` names a Challenge, point-to-point arguments a point-to-point task.
        **kwargs: The single environment's arguments (as for ``gym.make(env_id, ...)``), and
            ``autoreset_mode``, ``step_info``, ``n_threads``, ``max_episode_steps`` of
            ``LuVectorEnv``.

    Raises:
        ValueError: On an unknown id or argument, or when the id cannot be told from the arguments.
    """
    vector_kwargs = {k: kwargs.pop(k) for k in _VECTOR_KEYS if k in kwargs}
    if env_id is None:
        if "task" in kwargs:
            env_id = challenge_env_id(kwargs["task"])
        elif any(k in kwargs for k in _POINT_TO_POINT_KEYS):
            env_id = POINT_TO_POINT_ID
        else:
            raise ValueError(
                "make_vector_env needs env_id= (one of " + ", ".join(ENV_IDS) + "); "
                "gym.make_vec finds it through the id's registered vector entry point"
            )
    if env_id not in ENV_IDS:
        raise ValueError(f"unknown env id {env_id!r}; allowed: {', '.join(ENV_IDS)}")
    spec = gym.spec(env_id)
    entry = spec.entry_point
    creator: Any = load_env_creator(entry) if isinstance(entry, str) else entry
    single = creator(**{**spec.kwargs, **kwargs})  # checks the arguments, builds the reference
    if not isinstance(single, LuFlightEnv):
        raise ValueError(f"{env_id} is not registered with a LuFlightEnv entry point")
    return LuVectorEnv(single.config, num_envs, **vector_kwargs)


def make_climb_vector_env(num_envs: int = 1, **kwargs: Any) -> LuVectorEnv:
    """Vector entry point of ``LuClimb-v0`` (see ``make_vector_env``)."""
    return make_vector_env(num_envs, env_id=CLIMB_ID, **kwargs)


def make_point_to_point_vector_env(num_envs: int = 1, **kwargs: Any) -> LuVectorEnv:
    """Vector entry point of ``LuPointToPoint-v0`` (see ``make_vector_env``)."""
    return make_vector_env(num_envs, env_id=POINT_TO_POINT_ID, **kwargs)


def make_challenge_vector_env(num_envs: int = 1, task: int = 1, **kwargs: Any) -> LuVectorEnv:
    """Vector entry point of ``LuChallenge1-v0`` .. ``LuChallenge3-v0`` (see ``make_vector_env``)."""
    return make_vector_env(num_envs, env_id=challenge_env_id(task), task=task, **kwargs)
