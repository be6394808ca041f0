"""Load a saved Stable-Baselines3 model as a policy that flies on raw LuControl observations.

A model ``NAME.zip`` has beside it ``NAME.json`` (the metadata ``baselines.rl.train`` writes:
algorithm, control interval, action map, env kwargs, ...; required and checked, see
``baselines.agent_metadata``) and, if it was trained with VecNormalize,
``NAME_vecnormalize.pkl`` (its statistics). ``load_sb3_policy`` checks the file, the library
version, the spaces, the metadata and the statistics (refusing each in one line), warns when the
metadata names other airframe tables, and returns an ``SB3Policy`` whose ``predict``
standardises the observation with the shipped statistics,

    o_n = clip((o - mean) / sqrt(var + eps), -clip_obs, clip_obs),

before the network sees it, so callers pass the env's observation unchanged. If the metadata
records ``action_transform: {"kind": "incremental", "gain": g}`` (the model was trained behind
``baselines.rl.wrappers.IncrementalAction``), the network's output is mapped back to the env's
action, ``a_env = clip(a_prev + g * a, -1, 1)`` with ``a_prev`` read from the observation.
"""

from __future__ import annotations

import json
import pickle
import warnings
import zipfile
from dataclasses import dataclass
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any

import numpy as np

from baselines.agent_metadata import check_agent_metadata, metadata_control_dt_s
from lucontrol_env.envs.config import DEFAULT_CONTROL_DT_S
from lucontrol_env.envs.wrappers import incremental_to_env_action
from lucontrol_env.model.provenance import warn_if_other_model
from lucontrol_env.sim.observation import OBS_DIM, as_observation_batch

VECNORM_SUFFIX = "_vecnormalize.pkl"
_MODULE_ALGO = {"sac": "SAC", "td3": "TD3", "ddpg": "DDPG", "ppo": "PPO", "a2c": "A2C"}


@dataclass(frozen=True)
class ObsNormalization:
    """VecNormalize's observation statistics.

    Attributes:
        mean: Running mean per observation entry.
        var: Running variance per entry.
        clip_obs: Clip of the standardised observation.
        epsilon: Added to the variance.
    """

    mean: np.ndarray
    var: np.ndarray
    clip_obs: float
    epsilon: float

    def apply(self, obs: np.ndarray) -> np.ndarray:
        """Standardise and clip (float32)."""
        out = (obs - self.mean) / np.sqrt(self.var + self.epsilon)
        return np.clip(out, -self.clip_obs, self.clip_obs).astype(np.float32)


class SB3Policy:
    """A loaded SB3 model with LuControl's ``predict`` interface.

    Attributes:
        model: The SB3 algorithm object.
        algo: ``"PPO"``, ``"SAC"``, ``"TD3"``, ...
        path: The zip it came from.
        normalization: The observation statistics applied in ``predict`` (or ``None``).
        control_dt_s: The control interval (s) it was trained at, or ``None`` if unknown.
        metadata: The agent's checked metadata (the JSON beside the model).
    """

    def __init__(
        self,
        model: Any,
        algo: str,
        path: Path,
        normalization: ObsNormalization | None,
        metadata: dict[str, Any],
    ) -> None:
        self.model = model
        self.algo = algo
        self.path = path
        self.normalization = normalization
        self.metadata = metadata
        dt = metadata_control_dt_s(metadata)
        self.control_dt_s: float | None = float(dt) if dt is not None else None
        transform = metadata.get("action_transform")
        self.increment_gain: float | None = float(transform["gain"]) if transform else None

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Action(s) in [-1, 1]^2 for raw env observation(s) of shape (40,) or (N, 40)."""
        batch, single = as_observation_batch(observation, np.float32)
        obs = batch[0] if single else batch
        net_obs = self.normalization.apply(obs) if self.normalization is not None else obs
        action, state = self.model.predict(
            net_obs, state=state, episode_start=episode_start, deterministic=deterministic
        )
        action = np.asarray(action, dtype=np.float32)
        if self.increment_gain is not None:
            action = incremental_to_env_action(obs, action, self.increment_gain)
        return action, state

    def __repr__(self) -> str:
        return f"SB3Policy({self.algo}, {self.path.name}, control_dt_s={self.control_dt_s})"


def _installed_sb3() -> str:
    try:
        return importlib_metadata.version("stable-baselines3")
    except importlib_metadata.PackageNotFoundError as exc:
        raise ImportError(
            "loading a saved model needs Stable-Baselines3: pip install 'lucontrol[rl]'"
        ) from exc


def _read_zip(path: Path) -> tuple[dict[str, Any], str | None]:
    """The model's ``data`` JSON and its saved SB3 version, checking the archive on the way."""
    if not zipfile.is_zipfile(path):
        raise ValueError(
            f"{path} is not a Stable-Baselines3 model: not a zip archive (truncated or corrupt?)"
        )
    try:
        with zipfile.ZipFile(path) as archive:
            bad = archive.testzip()
            if bad is not None:
                raise ValueError(f"{path} is corrupt: member {bad!r} fails its checksum")
            names = set(archive.namelist())
            if "data" not in names or "policy.pth" not in names:
                raise ValueError(
                    f"{path} is not a complete Stable-Baselines3 model (truncated or corrupt?): "
                    "no 'data'/'policy.pth' inside"
                )
            data = json.loads(archive.read("data").decode("utf-8"))
            version = None
            if "_stable_baselines3_version" in names:
                version = archive.read("_stable_baselines3_version").decode().strip()
    except (zipfile.BadZipFile, EOFError, OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path} is truncated or corrupt ({exc})") from exc
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path} is corrupt: its 'data' entry is not JSON ({exc})") from exc
    if not isinstance(data, dict):
        raise ValueError(
            f"{path} is not a Stable-Baselines3 model: its 'data' entry is a JSON "
            f"{type(data).__name__}, not an object"
        )
    return data, version


def _algo_name(data: dict[str, Any], metadata: dict[str, Any], path: Path) -> str:
    if metadata.get("algo"):
        return str(metadata["algo"]).upper()
    module = str((data.get("policy_class") or {}).get("__module__", ""))
    parts = module.split(".")
    if len(parts) > 1 and parts[1] in _MODULE_ALGO:
        return _MODULE_ALGO[parts[1]]
    if module.startswith("stable_baselines3.common"):
        return "PPO"
    raise ValueError(
        f"cannot tell which algorithm saved {path} (policy module {module!r}); put a JSON "
        f'beside it with {{"algo": "ppo"}} (or sac, td3)'
    )


def _load_normalization(path: Path, expect: bool) -> ObsNormalization | None:
    stats = path.with_name(path.stem + VECNORM_SUFFIX)
    if not stats.is_file():
        if expect:
            raise FileNotFoundError(
                f"{path} was trained with VecNormalize but its statistics {stats.name} are missing"
            )
        return None
    try:
        with stats.open("rb") as fh:
            vecnorm = pickle.load(fh)  # noqa: S301 - files we ship beside the model
    except Exception as exc:  # noqa: BLE001 - any unpickling failure means a bad file
        raise ValueError(f"{stats} is truncated or corrupt ({exc})") from exc
    from stable_baselines3.common.vec_env import VecNormalize

    if not isinstance(vecnorm, VecNormalize):
        kind = f"{type(vecnorm).__module__}.{type(vecnorm).__qualname__}"
        raise ValueError(
            f"{stats} holds a {kind}, not the VecNormalize statistics the agent was trained "
            f"with; put the {VECNORM_SUFFIX} saved with {path.name} beside it"
        )
    if not vecnorm.norm_obs:
        return None
    rms = vecnorm.obs_rms
    if isinstance(rms, dict):
        raise ValueError(
            f"{stats} holds statistics for a dict observation space ({sorted(rms)}); LuControl "
            f"envs give one array of shape ({OBS_DIM},)"
        )
    mean, var = np.asarray(rms.mean, dtype=np.float64), np.asarray(rms.var, dtype=np.float64)
    if mean.shape != (OBS_DIM,):
        raise ValueError(
            f"{stats} holds statistics for observations of shape {mean.shape}; LuControl envs "
            f"give ({OBS_DIM},)"
        )
    return ObsNormalization(mean, var, float(vecnorm.clip_obs), float(vecnorm.epsilon))


def read_metadata(path: Path) -> dict[str, Any] | None:
    """The checked metadata ``<stem>.json`` beside the model ``path``
    (``baselines.agent_metadata.check_agent_metadata``), ``None`` if there is none.

    Raises:
        ValueError: it is not JSON, or a value in it is not allowed.
    """
    meta_path = path.with_suffix(".json")
    if not meta_path.is_file():
        return None
    try:
        metadata = json.loads(meta_path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{meta_path} is not valid JSON ({exc})") from exc
    except UnicodeDecodeError:
        raise ValueError(f"{meta_path} is not a text file") from None
    return check_agent_metadata(metadata, str(meta_path))


def agent_label(path: str | Path) -> str:
    """How messages name the agent saved in ``path``: ``agent <file name>``."""
    return f"agent {Path(path).name}"


def _no_metadata(path: Path) -> FileNotFoundError:
    """The refusal of a model without metadata: how it acts is unknown."""
    return FileNotFoundError(
        f"{path} has no metadata {path.with_suffix('.json').name} beside it, so how it acts is "
        f"unknown (it would fly at {DEFAULT_CONTROL_DT_S:g} s with absolute actions); put the "
        f"model.json that lucontrol train wrote beside it as {path.with_suffix('.json').name}, "
        "or write one with control_dt_s and action_transform"
    )


def load_sb3_policy(
    path: str | Path, device: str = "cpu", metadata: dict[str, Any] | None = None
) -> SB3Policy:
    """Load ``path`` (an SB3 ``.zip``) as an ``SB3Policy``.

    Args:
        path: The model file.
        device: Torch device for inference.
        metadata: The agent's metadata (``control_dt_s``, ``action_transform``, ...), for a model
            that has no ``<stem>.json`` beside it; by default that file is read.

    An agent whose metadata names other airframe tables (or another lucontrol version) flies
    with an ``lucontrol_env.model.provenance.OtherModelWarning`` naming both.

    Raises:
        FileNotFoundError: If the file, its metadata, or the statistics its metadata requires
            are missing.
        ValueError: A truncated or corrupt zip, a model saved by an incompatible library version,
            one whose observation/action spaces do not match LuControl's (40,) / (2,), metadata
            with a value that is not allowed, or statistics that are not VecNormalize's.
        ImportError: If Stable-Baselines3 is not installed.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"model file {path} not found")
    installed = _installed_sb3()
    data, saved = _read_zip(path)
    if metadata is not None:
        metadata = check_agent_metadata(metadata, str(path))
    else:
        metadata = read_metadata(path)
    if saved and saved.split(".")[0] != installed.split(".")[0]:
        raise ValueError(
            f"{path} was saved with Stable-Baselines3 {saved}; installed is {installed} "
            f"(major versions differ): install stable-baselines3=={saved}"
        )
    algo = _algo_name(data, metadata or {}, path)
    import stable_baselines3

    cls = getattr(stable_baselines3, algo, None)
    if cls is None:
        raise ValueError(f"{path}: algorithm {algo!r} is not in Stable-Baselines3 {installed}")
    custom = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": lambda _: 0.0}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = cls.load(str(path), device=device, custom_objects=custom)
    except Exception as exc:  # noqa: BLE001 - report any load failure with the versions
        raise ValueError(
            f"cannot load {path} as {algo} (saved with Stable-Baselines3 {saved or 'unknown'}, "
            f"installed {installed}): {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
        ) from exc
    obs_shape = getattr(model.observation_space, "shape", None)
    act_shape = getattr(model.action_space, "shape", None)
    if obs_shape != (OBS_DIM,) or act_shape != (2,):
        raise ValueError(
            f"{path} is a model for observations {obs_shape} and actions {act_shape}; LuControl "
            f"envs have observations ({OBS_DIM},) and actions (2,)"
        )
    if metadata is None:  # refused after the checks of the file itself, which say more
        raise _no_metadata(path)
    normalization = _load_normalization(path, expect=metadata.get("normalize") not in (None, False))
    warn_if_other_model(metadata, agent_label(path))
    return SB3Policy(model, algo, path, normalization, metadata)
