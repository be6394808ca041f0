"""Training callbacks: episode metrics to TensorBoard, atomic, resumable checkpoints, and
evaluations at the same global steps whether or not a run was resumed."""

from __future__ import annotations

import io
import json
import os
import pickle
import time
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from baselines.rl.wrappers import METRIC_KEYS
from lucontrol_env.io import atomic_write_bytes, atomic_write_text

LATEST = "latest.json"


class EpisodeMetricsCallback(BaseCallback):
    """Log the paper's metrics of finished training episodes: ``episode/E_bar_ft`` (Eq. 23),
    ``episode/E_max_ft``, ``episode/crash_rate`` and ``episode/departure_rate``, averaged over the
    episodes that ended since the last log (read from ``info["episode_metrics"]``)."""

    def __init__(self, verbose: int = 0) -> None:
        super().__init__(verbose)
        self._rows: list[dict[str, Any]] = []

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", []):
            metrics = info.get("episode_metrics")
            if metrics is not None:
                self._rows.append(metrics)
        return True

    def _on_rollout_end(self) -> None:
        if not self._rows:
            return
        for key in METRIC_KEYS:
            values = np.array([float(r[key]) for r in self._rows])
            name = {"crashed": "crash_rate", "departed": "departure_rate"}.get(key, key)
            self.logger.record(f"episode/{name}", float(values.mean()))
        self._rows = []


class ResumableEvalCallback(EvalCallback):
    """SB3's ``EvalCallback`` counted in the run's global steps.

    SB3's callback evaluates every ``eval_freq`` of its own calls, counted from the start of
    ``learn``, and writes ``evaluations.npz`` from what it evaluated since then. A resumed run
    would evaluate at other steps than an uninterrupted one (or never, if less than ``eval_freq``
    calls are left) and overwrite the earlier evaluations. This one starts its call count at the
    model's ``num_timesteps // n_envs`` (the calls an uninterrupted run had made by then), and
    carries on the ``evaluations.npz`` (and best mean reward) of the evaluations up to the
    resumed checkpoint, dropping any a killed run made after it (they are evaluated again).
    ``evaluations.npz`` is written through a temporary file and a rename, so a kill never leaves
    it cut short.
    """

    #: The episode metrics recorded per evaluation episode in ``metrics.npz`` beside
    #: ``evaluations.npz`` (arrays (evaluations, episodes), with ``timesteps``).
    EPISODE_METRICS: tuple[str, ...] = (
        "E_max_ft", "E_bar_ft", "max_mach_error", "crashed", "departed",
    )  # fmt: skip

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._episode_rows: list[dict[str, float]] = []
        self.evaluations_metrics: list[dict[str, list[float]]] = []

    def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
        super()._log_success_callback(locals_, globals_)
        if locals_.get("done"):
            metrics = locals_["info"].get("episode_metrics")
            if metrics is not None:
                self._episode_rows.append(
                    {k: float(metrics.get(k, np.nan)) for k in self.EPISODE_METRICS}
                )

    def _on_step(self) -> bool:
        evaluated = len(self.evaluations_timesteps)
        self._episode_rows = []
        going_on = self._evaluate_and_save()
        if len(self.evaluations_timesteps) > evaluated and self._episode_rows:
            self.evaluations_metrics.append(
                {k: [r[k] for r in self._episode_rows] for k in self.EPISODE_METRICS}
            )
            self._save_metrics()
        return going_on

    def _save_metrics(self) -> None:
        """``metrics.npz``: the paper's metrics of every evaluation episode, written atomically."""
        if self.log_path is None:
            return
        n = len(self.evaluations_metrics)
        arrays: dict[str, Any] = {
            k: np.array([row[k] for row in self.evaluations_metrics]) for k in self.EPISODE_METRICS
        }
        arrays["timesteps"] = np.array(self.evaluations_timesteps[-n:])
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        atomic_write_bytes(Path(self.log_path).with_name("metrics.npz"), buf.getvalue())

    def _evaluate_and_save(self) -> bool:
        if self.log_path is None:
            return super()._on_step()
        final = Path(self.log_path + ".npz")
        tmp = final.with_name(f".{final.stem}.tmp")
        self.log_path = str(tmp)  # np.savez adds ".npz"
        try:
            going_on = super()._on_step()
        finally:
            self.log_path = str(final.with_suffix(""))
        written = tmp.with_name(tmp.name + ".npz")
        if written.exists():
            os.replace(written, final)
        return going_on

    def _init_callback(self) -> None:
        super()._init_callback()
        start = int(self.model.num_timesteps)
        self.n_calls = start // self.training_env.num_envs
        if start > 0 and self.log_path is not None:
            self._carry_on(Path(self.log_path + ".npz"), start)

    def _carry_on(self, path: Path, start: int) -> None:
        """Read the evaluations made up to ``start`` from ``path`` (none if unreadable)."""
        try:
            with np.load(path) as saved:
                steps = saved["timesteps"].tolist()
                results, lengths = saved["results"].tolist(), saved["ep_lengths"].tolist()
                successes = saved["successes"].tolist() if "successes" in saved else []
        except (OSError, KeyError, ValueError, EOFError):
            return  # none yet, or a file a kill cut short: the evaluations start again here
        keep = [i for i, t in enumerate(steps) if t <= start]
        self.evaluations_timesteps = [int(steps[i]) for i in keep]
        self.evaluations_results = [results[i] for i in keep]
        self.evaluations_length = [lengths[i] for i in keep]
        self.evaluations_successes = [successes[i] for i in keep if i < len(successes)]
        if self.evaluations_results:
            self.best_mean_reward = max(float(np.mean(r)) for r in self.evaluations_results)
        try:
            with np.load(path.with_name("metrics.npz")) as saved:
                keep_m = [i for i, t in enumerate(saved["timesteps"].tolist()) if t <= start]
                self.evaluations_metrics = [
                    {k: saved[k][i].tolist() for k in self.EPISODE_METRICS} for i in keep_m
                ]
        except (OSError, KeyError, ValueError, EOFError):
            self.evaluations_metrics = []


def _model_bytes(model: Any) -> bytes:
    buf = io.BytesIO()
    model.save(buf)
    return buf.getvalue()


class AtomicCheckpointCallback(BaseCallback):
    """Every ``save_freq`` environment steps write ``ckpt_<steps>.zip`` (model), its replay buffer
    (off-policy algorithms) and VecNormalize statistics, each through a temporary file and a rename,
    and last ``latest.json`` naming them. An interruption mid-write therefore never leaves
    ``latest.json`` pointing at a partial file; ``latest_checkpoint`` reads it on resume.
    Older checkpoints beyond ``keep`` are deleted (replay buffers are large)."""

    def __init__(
        self,
        save_freq: int,
        save_dir: str | Path,
        keep: int = 2,
        wall_time_offset_s: float = 0.0,
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose)
        self.save_freq = int(save_freq)
        self.save_dir = Path(save_dir)
        self.keep = int(keep)
        self.wall_time_offset_s = float(wall_time_offset_s)
        self._start = time.perf_counter()
        self._last_saved = -1

    def _on_training_start(self) -> None:
        self._last_saved = self.model.num_timesteps
        self._start = time.perf_counter()

    @property
    def wall_time_s(self) -> float:
        """Training wall time so far, including the runs this one resumed (s)."""
        return self.wall_time_offset_s + time.perf_counter() - self._start

    def _on_step(self) -> bool:
        if self.save_freq > 0 and self.model.num_timesteps - self._last_saved >= self.save_freq:
            self.save()
        return True

    def save(self) -> Path:
        """Write a checkpoint now; returns the model path."""
        steps = int(self.model.num_timesteps)
        self._last_saved = steps
        return save_checkpoint(
            self.model, self.save_dir, steps, keep=self.keep, wall_time_s=self.wall_time_s
        )


def save_checkpoint(
    model: Any, save_dir: Path, steps: int, keep: int = 2, wall_time_s: float = 0.0
) -> Path:
    """Write model, replay buffer and VecNormalize stats for ``steps`` and point ``latest.json``
    at them (see ``AtomicCheckpointCallback``)."""
    save_dir.mkdir(parents=True, exist_ok=True)
    entry: dict[str, Any] = {
        "timesteps": steps,
        "wall_time_s": round(float(wall_time_s), 3),
        "model": f"ckpt_{steps}.zip",
    }
    atomic_write_bytes(save_dir / entry["model"], _model_bytes(model))
    # The statistics (small) before the replay buffer (large): a run killed while the buffer is
    # written leaves a model and its statistics that salvage_checkpoint can resume from.
    vecnorm = model.get_vec_normalize_env()
    if vecnorm is not None:
        entry["vecnormalize"] = f"ckpt_{steps}_vecnormalize.pkl"
        atomic_write_bytes(save_dir / entry["vecnormalize"], pickle.dumps(vecnorm))
    if getattr(model, "replay_buffer", None) is not None:
        entry["replay_buffer"] = f"ckpt_{steps}_replay_buffer.pkl"
        tmp = save_dir / f".{entry['replay_buffer']}.tmp"
        try:
            model.save_replay_buffer(tmp)
            os.replace(tmp, save_dir / entry["replay_buffer"])
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    atomic_write_text(save_dir / LATEST, json.dumps(entry, indent=2))
    for stale in save_dir.glob(".*.tmp"):  # left by a run killed while writing
        stale.unlink(missing_ok=True)
    _prune(save_dir, keep)
    return save_dir / entry["model"]


def _prune(save_dir: Path, keep: int) -> None:
    steps = sorted(
        {int(p.stem.split("_")[1]) for p in save_dir.glob("ckpt_*.zip") if p.stem[5:].isdigit()}
    )
    for s in steps[:-keep] if keep > 0 else []:
        for p in save_dir.glob(f"ckpt_{s}*"):
            p.unlink(missing_ok=True)


def latest_checkpoint(save_dir: str | Path) -> dict[str, Any] | None:
    """The newest complete checkpoint in ``save_dir`` as ``{"timesteps", "model", ...}`` with
    absolute paths, or ``None`` if there is none."""
    save_dir = Path(save_dir)
    path = save_dir / LATEST
    if not path.is_file():
        return None
    entry = json.loads(path.read_text())
    out: dict[str, Any] = {
        "timesteps": int(entry["timesteps"]),
        "wall_time_s": float(entry.get("wall_time_s", 0.0)),
    }
    for key in ("model", "replay_buffer", "vecnormalize"):
        if key in entry:
            p = save_dir / entry[key]
            if not p.is_file():
                raise FileNotFoundError(f"checkpoint file {p} named in {path} is missing")
            out[key] = p
    return out


def salvage_checkpoint(save_dir: str | Path, needs_vecnormalize: bool) -> dict[str, Any] | None:
    """What a run killed during its first checkpoint left: the newest ``ckpt_N.zip`` (written
    atomically, so complete) with its VecNormalize statistics if the run needs them, and its
    replay buffer if that was finished; ``None`` if nothing usable is there. The entry says
    ``"salvaged": True`` and lists what is missing under ``"missing"``.
    """
    save_dir = Path(save_dir)
    steps = sorted(
        (int(p.stem[5:]) for p in save_dir.glob("ckpt_*.zip") if p.stem[5:].isdigit()),
        reverse=True,
    )
    for n in steps:
        vecnorm = save_dir / f"ckpt_{n}_vecnormalize.pkl"
        if needs_vecnormalize and not vecnorm.is_file():
            continue
        out: dict[str, Any] = {
            "timesteps": n,
            "wall_time_s": 0.0,
            "model": save_dir / f"ckpt_{n}.zip",
            "salvaged": True,
            "missing": [],
        }
        if vecnorm.is_file():
            out["vecnormalize"] = vecnorm
        buffer = save_dir / f"ckpt_{n}_replay_buffer.pkl"
        if buffer.is_file():
            out["replay_buffer"] = buffer
        elif (save_dir / f".{buffer.name}.tmp").exists():
            out["missing"].append("replay buffer (its write was cut short)")
        return out
    return None
