"""The arguments of a training run, as one typed dataclass (CleanRL style).

Per-environment hyperparameters (network, learning rate, ``n_envs``, ``n_timesteps``, env kwargs
incl. ``control_dt_s`` and ``randomisation``, ``normalize``) live in the RL Baselines3 Zoo YAML files
``baselines/rl/hyperparams/{ppo,sac,td3}.yml``; ``TrainConfig`` holds what belongs to one run
(algorithm, env, seed, budget, where to write) and the few overrides a user may want.
"""

from __future__ import annotations

import dataclasses
import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lucontrol_env.tasks.catalog import challenge_env_id

ALGOS: tuple[str, ...] = ("ppo", "sac", "td3")
HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
#: Control interval used for learning (s). At 0.1 s an episode of the minimum-time climb is a few
#: thousand decisions instead of ten thousand at the env default of 0.02 s, which shortens the
#: credit-assignment horizon fivefold and makes every environment step (five 0.02 s RK4 sub-steps)
#: do more simulated flight per network evaluation. The aircraft's short-period mode (~1 s) is
#: still resolved. The leaderboard flies each agent at the interval it was trained at.
LEARNING_CONTROL_DT_S = 0.1
_RUN_NAME = re.compile(r"^[A-Za-z0-9_.,\-]+$")


@dataclass
class TrainConfig:
    """One training run. Every field can be given on the command line (``lucontrol train``)."""

    algo: str = "ppo"
    """Algorithm: ``ppo``, ``sac`` or ``td3`` (Stable-Baselines3)."""

    env_id: str = challenge_env_id(1)
    """Gymnasium id to train on. Several ids separated by commas train one policy on a mixture
    (environment copies assigned round-robin), e.g. the three Challenge tasks."""

    total_timesteps: int | None = None
    """Environment steps to train for (summed over the parallel copies); ``None`` takes
    ``n_timesteps`` from the hyperparameter file."""

    seed: int = 0
    """Seed of the networks, the environments' randomisation and the evaluation episodes."""

    out_dir: str = "runs"
    """Directory under which the run directory ``env__algo__seed__time`` is created."""

    run_name: str | None = None
    """Run directory name; default ``<env>__<algo>__<seed>__<unix time>`` (CleanRL style)."""

    resume: bool = False
    """Continue the newest run of this env/algo/seed under ``out_dir`` (or ``run_name``) from its
    last complete checkpoint: model, replay buffer (off-policy) and VecNormalize statistics."""

    hyperparams_file: str | None = None
    """RL Zoo YAML file; default ``baselines/rl/hyperparams/<algo>.yml``."""

    n_envs: int | None = None
    """Override of the number of parallel environment copies (``n_envs`` in the YAML)."""

    control_dt_s: float | None = None
    """Override of the env's control interval (s); the YAML uses 0.1 s for learning
    (``LEARNING_CONTROL_DT_S``)."""

    checkpoint_freq: int = 20_000
    """Save a checkpoint every this many environment steps (summed over copies)."""

    eval_freq: int = 20_000
    """Evaluate the deterministic policy every this many environment steps (0 disables)."""

    n_eval_episodes: int = 4
    """Episodes per evaluation, drawn from the same randomised family as training."""

    vectorization: str = "auto"
    """``native`` (LuControl's batched vector env through its SB3 adapter), ``dummy`` (SB3's
    DummyVecEnv of single envs), or ``auto`` (native when available, else dummy)."""

    progress_bar: bool = True
    """Show a progress bar (tqdm/rich)."""

    tensorboard: bool = True
    """Write TensorBoard logs into ``<run>/tb``."""

    torch_threads: int = 1
    """``torch.set_num_threads``; one thread per training process leaves the other core free."""

    device: str = "cpu"
    """Torch device; small MLPs train fastest on the CPU."""

    verbose: int = 0
    """SB3 verbosity (0 quiet, 1 info)."""

    extra_hyperparams: dict[str, Any] = field(default_factory=dict)
    """Overrides merged into the YAML entry (e.g. ``{"learning_rate": 1e-4}``)."""

    def __post_init__(self) -> None:
        if self.algo not in ALGOS:
            raise ValueError(f"algo must be one of {list(ALGOS)}; got {self.algo!r}")
        if not self.env_id or any(not e.strip() for e in self.env_id.split(",")):
            raise ValueError(f"env_id must name one or more env ids; got {self.env_id!r}")
        if self.total_timesteps is not None and int(self.total_timesteps) <= 0:
            raise ValueError(f"total_timesteps must be positive; got {self.total_timesteps!r}")
        if self.n_envs is not None and int(self.n_envs) <= 0:
            raise ValueError(f"n_envs must be positive; got {self.n_envs!r}")
        if self.control_dt_s is not None and not (0.0 < float(self.control_dt_s) <= 1.0):
            raise ValueError(f"control_dt_s must be in (0, 1] s; got {self.control_dt_s!r}")
        for name in ("checkpoint_freq", "eval_freq"):
            if int(getattr(self, name)) < 0:
                raise ValueError(f"{name} must be >= 0; got {getattr(self, name)!r}")
        if self.n_eval_episodes <= 0:
            raise ValueError(f"n_eval_episodes must be positive; got {self.n_eval_episodes!r}")
        if self.vectorization not in ("auto", "native", "dummy"):
            raise ValueError(
                f"vectorization must be 'auto', 'native' or 'dummy'; got {self.vectorization!r}"
            )
        if self.torch_threads <= 0:
            raise ValueError(f"torch_threads must be positive; got {self.torch_threads!r}")
        if self.run_name is not None and not _RUN_NAME.match(self.run_name):
            raise ValueError(
                f"run_name may contain letters, digits and _ . , - only; got {self.run_name!r}"
            )

    @property
    def env_ids(self) -> list[str]:
        """The env ids of the mixture (one element for a single env)."""
        return [e.strip() for e in self.env_id.split(",")]

    @property
    def hyperparams_path(self) -> Path:
        """The YAML file the hyperparameters come from."""
        if self.hyperparams_file:
            return Path(self.hyperparams_file)
        return HYPERPARAMS_DIR / f"{self.algo}.yml"

    def run_prefix(self) -> str:
        """``env__algo__seed`` (the run name without its time stamp)."""
        env = "+".join(self.env_ids)
        return f"{env}__{self.algo}__{self.seed}"

    def default_run_name(self, now_s: float | None = None) -> str:
        """``env__algo__seed__time`` with the Unix time in seconds."""
        return f"{self.run_prefix()}__{int(time.time() if now_s is None else now_s)}"

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (for the run's metadata)."""
        return dataclasses.asdict(self)


def config_field_docs() -> dict[str, str]:
    """Field name -> the docstring under it (used for the CLI help)."""
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(TrainConfig))
    docs: dict[str, str] = {}
    body = tree.body[0].body  # type: ignore[attr-defined]
    for node, nxt in zip(body, body[1:], strict=False):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and isinstance(nxt, ast.Expr)
            and isinstance(nxt.value, ast.Constant)
            and isinstance(nxt.value.value, str)
        ):
            docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs
