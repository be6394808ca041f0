"""Train a Stable-Baselines3 agent (PPO, SAC or TD3) on a LuControl env.

The wrapper stack, from the inside out (each env copy):

1. ``gym.make(env_id, **env_kwargs)`` - the env with the Zoo entry's kwargs: ``control_dt_s``
   (0.1 s for learning), ``randomisation="paper"`` (a new perturbation, wind on/off and aero scale
   at every reset); the env truncates itself at the end of the reference;
2. the Zoo entry's ``env_wrapper`` list: ``baselines.rl.wrappers.IncrementalAction`` (the
   agent's action changes the controls, starting from trim), ``baselines.rl.wrappers.
   TrainingReward`` (the training reward, sharper near zero error than the env's) and
   ``baselines.rl.wrappers.EpisodeMetricsInfo`` (E_bar, E_max, crash flags into ``info``);
3. SB3 ``Monitor`` - episode return and length (and the metrics) in ``monitor.csv``;
4. ``DummyVecEnv`` of ``n_envs`` copies; or, when ``vectorization`` allows (``auto``,
   ``native``) and there is one env id, LuControl's batched vector env through its SB3 adapter
   (``lucontrol_env.envs.sb3_vec``; one compiled step for all copies) with the batched wrappers of
   ``baselines.rl.vec_wrappers`` in place of 2 and ``VecMonitor`` in place of 3 (no
   ``monitor.csv``);
5. ``VecNormalize`` when the entry says ``normalize`` (see the YAML files for why), whose statistics
   are saved beside the model as ``model_vecnormalize.pkl``.

A run directory ``<out>/<env>__<algo>__<seed>__<time>/`` holds ``config.json``, ``tb/``
(TensorBoard), ``monitor/``, ``checkpoints/`` (atomic, with ``latest.json``), ``eval/``
(EvalCallback's ``evaluations.npz`` and ``best_model.zip``) and, at the end, ``model.zip``,
``model_vecnormalize.pkl`` and ``model.json`` (the metadata), and ``hyperparams.json`` (what each
part of the run trained with). The folder is the run's own (``baselines.rl.runs``: created
exclusively, locked while it trains). ``resume=True`` continues the newest such run from its last
complete checkpoint (model, replay buffer, VecNormalize statistics), applying the hyperparameters
a checkpoint can take and refusing the others (``baselines.rl.resume``); its evaluations fall
on the same global steps as an uninterrupted run's.
"""

from __future__ import annotations

import json
import pickle
import shutil
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym

from baselines.rl.callbacks import (
    AtomicCheckpointCallback,
    EpisodeMetricsCallback,
    ResumableEvalCallback,
    latest_checkpoint,
    save_checkpoint,
)
from baselines.rl.config import TrainConfig
from baselines.rl.hp_checks import check_algo_kwargs, constructor_defaults
from baselines.rl.metadata import run_metadata
from baselines.rl.resume import (
    changes,
    check_resume_changes,
    entry_hyperparams,
    read_parts,
    record_part,
    recorded_hyperparams,
)
from baselines.rl.runs import claim_run_dir, hold_run_lock, resume_point
from baselines.rl.vec_wrappers import VEC_EQUIVALENTS
from baselines.rl.warm_start import (
    WARM_START_MODEL,
    WarmStartSpec,
    anchor_for,
    read_record,
    start_from_expert,
)
from baselines.rl.wrappers import (
    EpisodeMetricsInfo,
    IncrementalAction,
    TrainingReward,
    TrainingRewardWide,
)
from baselines.rl.zoo import ZooEntry, import_object, read_entry, split_entry
from lucontrol_env.envs.sb3_vec import make_sb3_vec_env
from lucontrol_env.io import atomic_write_bytes, atomic_write_text, to_jsonable

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

MODEL_FILE = "model.zip"
VECNORM_SUFFIX = "_vecnormalize.pkl"

#: The project's wrappers and callbacks under the dotted names the hyperparameter files give them.
PROJECT_OBJECTS: dict[str, Any] = {
    "baselines.rl.wrappers.IncrementalAction": IncrementalAction,
    "baselines.rl.wrappers.TrainingReward": TrainingReward,
    "baselines.rl.wrappers.TrainingRewardWide": TrainingRewardWide,
    "baselines.rl.wrappers.EpisodeMetricsInfo": EpisodeMetricsInfo,
    "baselines.rl.callbacks.EpisodeMetricsCallback": EpisodeMetricsCallback,
    "baselines.rl.callbacks.AtomicCheckpointCallback": AtomicCheckpointCallback,
}


def resolve_object(dotted: str) -> Any:
    """A wrapper or callback named in a hyperparameter file: the project's own from
    ``PROJECT_OBJECTS``, any other (the user's) imported by name."""
    found = PROJECT_OBJECTS.get(dotted)
    return found if found is not None else import_object(dotted)


@dataclass
class TrainResult:
    """Where a run wrote its model and what it cost.

    Attributes:
        run_dir: The run directory.
        model_path: ``model.zip``.
        timesteps: Environment steps trained (total, including resumed parts).
        wall_time_s: Training wall time (s), summed over resumed parts.
        metadata: The metadata written to ``model.json``.
    """

    run_dir: Path
    model_path: Path
    timesteps: int
    wall_time_s: float
    metadata: dict[str, Any]


def algo_class(algo: str) -> type[BaseAlgorithm]:
    """The SB3 class of ``ppo``, ``sac`` or ``td3``."""
    from stable_baselines3 import PPO, SAC, TD3

    classes: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC, "td3": TD3}
    return classes[algo]


def load_entry(cfg: TrainConfig) -> ZooEntry:
    """The Zoo entry of ``cfg``'s (first) env id with ``cfg``'s overrides applied, checked
    (``baselines.rl.hp_checks``) before any work.

    Raises:
        ValueError: a broken file or entry, an unknown hyperparameter, a value of the wrong type or
            out of range, or no training budget (neither ``n_timesteps`` nor ``total_timesteps``).
    """
    entry = read_entry(cfg.hyperparams_path, cfg.env_ids[0])
    entry.update(cfg.extra_hyperparams)
    if cfg.n_envs is not None:
        entry["n_envs"] = int(cfg.n_envs)
    env_kwargs = entry.get("env_kwargs") or {}
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"env_kwargs must be a mapping of env arguments; got {env_kwargs!r}")
    if cfg.control_dt_s is not None:
        entry["env_kwargs"] = {**env_kwargs, "control_dt_s": cfg.control_dt_s}
    zoo = split_entry(entry)
    if zoo.n_timesteps <= 0 and not cfg.total_timesteps:
        raise ValueError(
            f"{cfg.hyperparams_path} gives no n_timesteps for {cfg.env_ids[0]}; add it or give the "
            "budget with --timesteps N"
        )
    zoo.algo_kwargs = check_algo_kwargs(cfg.algo, algo_class(cfg.algo), zoo.algo_kwargs)
    if zoo.warm_start is not None:
        if cfg.algo not in ("ppo", "sac"):
            raise ValueError(f"warm_start is for PPO and SAC; not {cfg.algo}")
        WarmStartSpec.parse(zoo.warm_start)
    return zoo


def _make_env(env_id: str, entry: ZooEntry, monitor_file: str | None) -> Any:
    """One env copy: the env, the entry's wrappers, SB3's ``Monitor``. A module-level function, so
    a subprocess that unpickles the thunk imports this module (and with it the registered ids)."""
    from stable_baselines3.common.monitor import Monitor

    env = gym.make(env_id, **entry.env_kwargs)
    for wrapper in entry.env_wrappers:
        env = resolve_object(wrapper)(env)
    return Monitor(env, filename=monitor_file, **entry.monitor_kwargs)


def _env_thunk(env_id: str, entry: ZooEntry, monitor_file: str | None) -> Any:
    return partial(_make_env, env_id, entry, monitor_file)


def _native_vec_env(env_ids: list[str], entry: ZooEntry, n_envs: int, seed: int) -> Any | None:
    """LuControl's batched vector env behind its SB3 adapter with the batched equivalents of the
    entry's wrappers, or ``None`` if unavailable (several env ids, an adapter that is not
    installed, or a wrapper without a batched equivalent)."""
    if len(env_ids) != 1:
        return None
    wrappers = []
    for name in entry.env_wrappers:
        short = name.rsplit(".", 1)[-1]
        if short not in VEC_EQUIVALENTS:
            return None
        batched = VEC_EQUIVALENTS[short]
        if batched is not None:
            wrappers.append(batched)
    from stable_baselines3.common.vec_env import VecEnv, VecMonitor

    venv: VecEnv = make_sb3_vec_env(
        env_ids[0], n_envs, seed=seed, monitor=False, n_threads=1, **entry.env_kwargs
    )
    for wrapper in wrappers:
        venv = wrapper(venv)
    return VecMonitor(venv)


def make_vec_env(
    cfg: TrainConfig,
    entry: ZooEntry,
    n_envs: int,
    seed: int,
    monitor_dir: Path | None,
    vectorization: str | None = None,
) -> Any:
    """The vectorised (not yet normalised) env: copies of the env ids assigned round-robin."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    mode = vectorization or cfg.vectorization
    if mode in ("auto", "native"):
        venv = _native_vec_env(cfg.env_ids, entry, n_envs, seed)
        if venv is not None:
            return venv
        if mode == "native":
            raise ValueError(
                "vectorization='native' needs lucontrol_env.envs.sb3_vec and a single env id; "
                "use --vectorization dummy"
            )
    if monitor_dir is not None:
        monitor_dir.mkdir(parents=True, exist_ok=True)
    thunks = []
    for i in range(n_envs):
        env_id = cfg.env_ids[i % len(cfg.env_ids)]
        mfile = str(monitor_dir / f"{i}") if monitor_dir is not None else None
        thunks.append(_env_thunk(env_id, entry, mfile))
    venv = DummyVecEnv(thunks)
    venv.seed(seed)
    return venv


def _normalized(venv: Any, entry: ZooEntry, stats_path: Path | None, training: bool) -> Any:
    from stable_baselines3.common.vec_env import VecNormalize

    if entry.normalize is None:
        return venv
    if stats_path is not None:
        env = VecNormalize.load(str(stats_path), venv)
    else:
        kwargs = dict(entry.normalize)
        kwargs.setdefault("gamma", entry.algo_kwargs.get("gamma", 0.99))
        env = VecNormalize(venv, **kwargs)
    env.training = training
    if not training:
        env.norm_reward = False
    return env


def _resume_kwargs(cfg: TrainConfig, entry: ZooEntry, apply: list[str]) -> dict[str, Any]:
    """The arguments SB3's ``load`` sets on the checkpoint's model: the action noise, and the
    hyperparameters a resume changes (``apply``, by their names in the entry), with the
    constructor's default for one the entry no longer gives."""
    defaults = constructor_defaults(algo_class(cfg.algo))
    kwargs = {k: v for k, v in entry.algo_kwargs.items() if k == "action_noise"}
    for key in apply:
        if key in ("noise_type", "noise_std"):
            kwargs["action_noise"] = entry.algo_kwargs.get("action_noise")
        else:
            kwargs[key] = entry.algo_kwargs.get(key, defaults.get(key))
    return kwargs


def _build_model(
    cfg: TrainConfig,
    entry: ZooEntry,
    venv: Any,
    run_dir: Path,
    ckpt: dict | None,
    apply: list[str],
) -> Any:
    """A new model, or the checkpoint's with the hyperparameters ``apply`` names changed."""
    cls = algo_class(cfg.algo)
    tb = str(run_dir / "tb") if cfg.tensorboard else None
    if ckpt is None:
        return cls(
            env=venv,
            seed=cfg.seed,
            device=cfg.device,
            tensorboard_log=tb,
            verbose=cfg.verbose,
            **entry.algo_kwargs,
        )
    kwargs = _resume_kwargs(cfg, entry, apply)
    model = cls.load(str(ckpt["model"]), env=venv, device=cfg.device, tensorboard_log=tb, **kwargs)
    if "replay_buffer" in ckpt and hasattr(model, "load_replay_buffer"):
        model.load_replay_buffer(str(ckpt["replay_buffer"]))
    return model


def _callbacks(cfg: TrainConfig, entry: ZooEntry, run_dir: Path, n_envs: int, wall_s: float):
    ckpt = AtomicCheckpointCallback(
        cfg.checkpoint_freq, run_dir / "checkpoints", wall_time_offset_s=wall_s
    )
    callbacks: list[Any] = [EpisodeMetricsCallback()]
    for name in entry.callbacks:
        if name.endswith("EpisodeMetricsCallback"):
            continue
        callbacks.append(resolve_object(name)())
    if cfg.eval_freq > 0:
        n_eval = len(cfg.env_ids)
        # The same stack as training, so EvalCallback can copy the VecNormalize statistics.
        eval_venv = make_vec_env(
            cfg, entry, n_eval, cfg.seed + 10_000, run_dir / "eval" / "monitor"
        )
        eval_env = _normalized(eval_venv, entry, None, training=False)
        callbacks.append(
            ResumableEvalCallback(
                eval_env,
                n_eval_episodes=max(cfg.n_eval_episodes, n_eval),
                eval_freq=max(cfg.eval_freq // n_envs, 1),
                log_path=str(run_dir / "eval"),
                best_model_save_path=str(run_dir / "eval"),
                deterministic=True,
                verbose=cfg.verbose,
            )
        )
    # Last: a checkpoint at a step that is also an evaluation step follows that evaluation, so
    # a run resumed from it has every evaluation an uninterrupted run made by then.
    callbacks.append(ckpt)
    return ckpt, callbacks


def _plan_resume(
    cfg: TrainConfig, entry: ZooEntry, run_dir: Path
) -> tuple[list[dict[str, Any]], dict[str, list[Any]]]:
    """The run's recorded parts and what this resume changes (refused if it cannot)."""
    parts = read_parts(run_dir)
    before = recorded_hyperparams(
        run_dir, parts, lambda saved: entry_hyperparams(load_entry(saved))
    )
    changed = changes(before, entry_hyperparams(entry))
    check_resume_changes(cfg.algo, run_dir.name, changed)
    return parts, changed


def train(cfg: TrainConfig) -> TrainResult:
    """Train (or resume) one run; write the model, its statistics and metadata.

    A fresh run trains in a folder of its own (``baselines.rl.runs.claim_run_dir``); a
    resume applies the hyperparameters it may change and refuses the others
    (``baselines.rl.resume``); either holds the run's lock while it trains.

    Args:
        cfg: The run's configuration.

    Returns:
        The ``TrainResult``.

    Raises:
        FileNotFoundError: ``resume`` without a run to resume, or a missing hyperparameter file.
        ValueError: A bad configuration or hyperparameter entry, a resume that changes what the
            checkpoint cannot take, or a run folder another process trains in.
    """
    import torch

    torch.set_num_threads(cfg.torch_threads)
    entry = load_entry(cfg)
    if cfg.resume:
        run_dir, ckpt = resume_point(cfg, needs_vecnormalize=entry.normalize is not None)
        with hold_run_lock(run_dir):
            parts, changed = _plan_resume(cfg, entry, run_dir)
            return _train_in(cfg, entry, run_dir, ckpt, False, (parts, changed))
    run_dir, fresh = claim_run_dir(cfg)
    with hold_run_lock(run_dir):
        return _train_in(cfg, entry, run_dir, None, fresh, ([], {}))


def _train_in(
    cfg: TrainConfig,
    entry: ZooEntry,
    run_dir: Path,
    ckpt: dict[str, Any] | None,
    fresh: bool,
    plan: tuple[list[dict[str, Any]], dict[str, list[Any]]],
) -> TrainResult:
    """Train in ``run_dir`` (its lock held): from scratch, or on from ``ckpt`` with the changes
    of ``plan`` (the run's recorded parts, the changed hyperparameters)."""
    from stable_baselines3.common.callbacks import CallbackList

    total = int(cfg.total_timesteps or entry.n_timesteps)
    n_envs = entry.n_envs
    start = int(ckpt["timesteps"]) if ckpt else 0
    try:
        atomic_write_text(run_dir / "config.json", json.dumps(to_jsonable(cfg.to_dict()), indent=2))
        venv = make_vec_env(cfg, entry, n_envs, cfg.seed, run_dir / "monitor")
        venv = _normalized(venv, entry, ckpt.get("vecnormalize") if ckpt else None, training=True)
        model = _build_model(cfg, entry, venv, run_dir, ckpt, list(plan[1]))
        parts = record_part(run_dir, plan[0], start, entry_hyperparams(entry), plan[1])
        if ckpt is None and entry.warm_start is not None:
            _warm_start(cfg, entry, model, run_dir)
    except Exception as exc:
        if fresh:  # a run that never started leaves no folder behind
            shutil.rmtree(run_dir, ignore_errors=True)
        if isinstance(exc, (TypeError, AssertionError)):  # SB3's own checks of its arguments
            raise ValueError(f"{cfg.algo} refused its hyperparameters: {exc}") from exc
        raise
    wall_before = float(ckpt["wall_time_s"]) if ckpt else 0.0
    ckpt_cb, callbacks = _callbacks(cfg, entry, run_dir, n_envs, wall_before)
    anchor = anchor_for(entry.warm_start, run_dir, cfg.seed)
    if anchor is not None:
        callbacks.insert(0, anchor)

    remaining = total - int(model.num_timesteps)
    try:
        if remaining > 0:
            model.learn(
                total_timesteps=total if ckpt is None else remaining,
                callback=CallbackList(callbacks),
                progress_bar=cfg.progress_bar,
                tb_log_name="run",
                reset_num_timesteps=ckpt is None,
            )
    except KeyboardInterrupt:
        save_checkpoint(
            model,
            run_dir / "checkpoints",
            int(model.num_timesteps),
            wall_time_s=ckpt_cb.wall_time_s,
        )
        raise
    except Exception:
        if fresh and latest_checkpoint(run_dir / "checkpoints") is None:
            shutil.rmtree(run_dir, ignore_errors=True)  # nothing of the run worth keeping
        raise
    wall = ckpt_cb.wall_time_s if remaining > 0 else wall_before
    save_checkpoint(model, run_dir / "checkpoints", int(model.num_timesteps), wall_time_s=wall)
    return finish_run(cfg, entry, model, run_dir, wall, parts)


def _warm_start(cfg: TrainConfig, entry: ZooEntry, model: Any, run_dir: Path) -> None:
    """The entry's warm start (``baselines.rl.warm_start``) on copies of the training stack;
    the policy it left in ``warm_start_model.zip`` with its metadata."""
    if not any(w.endswith("IncrementalAction") for w in entry.env_wrappers):
        raise ValueError("warm_start labels incremental actions: the entry needs IncrementalAction")

    def make_venv(n_envs: int, seed: int) -> Any:
        return make_vec_env(cfg, entry, n_envs, seed, None)

    spec = WarmStartSpec.parse(entry.warm_start)
    log = print if cfg.verbose else None
    record = start_from_expert(model, make_venv, cfg.env_ids[0], spec, cfg.seed, run_dir, log)
    path = save_model_files(model, run_dir / WARM_START_MODEL)
    meta = run_metadata(cfg, entry, 0, 0.0, [], record)
    atomic_write_text(path.with_suffix(".json"), json.dumps(to_jsonable(meta), indent=2))


def save_model_files(model: Any, path: Path) -> Path:
    """Write ``path`` (the SB3 zip) and, if the model trains on VecNormalize, its statistics as
    ``<stem>_vecnormalize.pkl``, both atomically."""
    import io

    buf = io.BytesIO()
    model.save(buf)
    atomic_write_bytes(path, buf.getvalue())
    vecnorm = model.get_vec_normalize_env()
    if vecnorm is not None:
        atomic_write_bytes(path.with_name(path.stem + VECNORM_SUFFIX), pickle.dumps(vecnorm))
    return path


def finish_run(
    cfg: TrainConfig,
    entry: ZooEntry,
    model: Any,
    run_dir: Path,
    wall_time_s: float,
    parts: list[dict[str, Any]] | None = None,
) -> TrainResult:
    """Save ``model.zip`` (+ statistics) and ``model.json`` with the run's metadata: what it
    trained with (``hyperparams``: the last part's; ``training_parts``: each start and resume,
    from which timestep, with what it changed) and the model stamp (package version, tables'
    SHA-256)."""
    path = save_model_files(model, run_dir / MODEL_FILE)
    steps = int(model.num_timesteps)
    meta = run_metadata(cfg, entry, steps, wall_time_s, parts, read_record(run_dir))
    atomic_write_text(run_dir / "model.json", json.dumps(to_jsonable(meta), indent=2))
    return TrainResult(run_dir, path, steps, wall_time_s, meta)
