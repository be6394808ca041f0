"""``lucontrol train --algo ppo|sac|td3 --env ENV_ID --timesteps N --seed S [--out DIR] [--resume]``."""

from __future__ import annotations

import argparse
from typing import Any

import lucontrol_env
from baselines.rl.config import ALGOS, TrainConfig, config_field_docs
from benchmarks.cli._common import MIN_CLI_CONTROL_DT_S
from benchmarks.cli._output import check_file_path


def _hp_value(value: Any) -> Any:
    """A YAML value, with the numbers YAML 1.1 reads as text (``1e-4``, ``nan``) as floats."""
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    if isinstance(value, list):
        return [_hp_value(v) for v in value]
    if isinstance(value, dict):
        return {k: _hp_value(v) for k, v in value.items()}
    return value


def parse_hp(items: list[str]) -> dict[str, Any]:
    """``--hp`` overrides: ``KEY=VALUE`` (VALUE read as YAML, e.g. ``learning_rate=1e-4``,
    ``policy_kwargs="dict(net_arch=[64, 64])"``) or a whole mapping, ``{"learning_rate": 1e-4}``
    (JSON or YAML).

    Raises:
        ValueError: a malformed item, one naming a key twice, or a value that is not YAML.
    """
    import json

    import yaml

    out: dict[str, Any] = {}

    def add(key: str, value: Any) -> None:
        if key in out:
            raise ValueError(f"--hp {key} is given twice; give each key once")
        out[key] = _hp_value(value)

    for item in items:
        text = item.strip()
        if text.startswith("{"):
            try:
                mapping = json.loads(text)
            except json.JSONDecodeError:
                try:
                    mapping = yaml.safe_load(text)
                except yaml.YAMLError as exc:
                    first = str(exc).splitlines()[0]
                    raise ValueError(
                        f"--hp {item!r} is not a JSON or YAML mapping ({first})"
                    ) from None
            if not isinstance(mapping, dict) or not all(isinstance(k, str) for k in mapping):
                raise ValueError(f"--hp {item!r} must map names to values")
            for key, value in mapping.items():
                add(key, value)
            continue
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ValueError(f'--hp must look like KEY=VALUE or {{"KEY": VALUE}}; got {item!r}')
        try:
            add(key, yaml.safe_load(value))
        except yaml.YAMLError as exc:
            first = str(exc).splitlines()[0]
            raise ValueError(f"--hp {key}: {value!r} is not a YAML value ({first})") from None
    return out


def _train(args: argparse.Namespace) -> int:
    try:
        import stable_baselines3  # noqa: F401
    except ImportError as exc:
        raise ImportError("training needs the RL extra: pip install 'lucontrol[rl]'") from exc
    from pathlib import Path

    from baselines.rl.train import train

    for env_id in args.env.split(","):
        if env_id.strip() not in lucontrol_env.ENV_IDS:
            raise ValueError(f"unknown env {env_id!r}; allowed: {', '.join(lucontrol_env.ENV_IDS)}")
    if not 0 <= args.seed < 2**32:
        raise ValueError(f"--seed must be within [0, 2**32); got {args.seed}")
    if args.verbose not in (0, 1, 2):
        raise ValueError(f"--verbose must be 0, 1 or 2; got {args.verbose}")
    if args.control_dt_s is not None and not MIN_CLI_CONTROL_DT_S <= args.control_dt_s <= 1.0:
        raise ValueError(
            f"--control-dt-s must be within [{MIN_CLI_CONTROL_DT_S:g}, 1] s; got {args.control_dt_s:g}"
        )
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise ValueError(f"--out {args.out} is a file, not a folder")
    check_file_path(str(Path(args.out) / "config.json"), "--out")
    cfg = TrainConfig(
        algo=args.algo,
        env_id=args.env,
        total_timesteps=args.timesteps,
        seed=args.seed,
        out_dir=args.out,
        run_name=args.run_name,
        resume=args.resume,
        hyperparams_file=args.hyperparams,
        n_envs=args.n_envs,
        control_dt_s=args.control_dt_s,
        checkpoint_freq=args.checkpoint_freq,
        eval_freq=args.eval_freq,
        n_eval_episodes=args.n_eval_episodes,
        vectorization=args.vectorization,
        progress_bar=not args.no_progress,
        tensorboard=not args.no_tensorboard,
        verbose=args.verbose,
        extra_hyperparams=parse_hp(args.hp),
    )
    result = train(cfg)
    print(
        f"trained {cfg.algo} on {cfg.env_id}: {result.timesteps} steps in "
        f"{result.wall_time_s:.0f} s -> {result.model_path}"
    )
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``train``."""
    docs = config_field_docs()
    d = TrainConfig()
    p = sub.add_parser(
        "train",
        help="train a Stable-Baselines3 agent (PPO, SAC, TD3) on a LuControl env",
        description="Train with the RL Zoo hyperparameters of baselines/rl/hyperparams; writes "
        "runs/<env>__<algo>__<seed>__<time>/ with TensorBoard logs, checkpoints, evaluations and "
        "model.zip + model.json.",
    )
    p.add_argument("--algo", required=True, choices=ALGOS, help=docs["algo"])
    p.add_argument("--env", required=True, metavar="ENV_ID", help=docs["env_id"])
    p.add_argument("--timesteps", type=int, default=None, metavar="N", help=docs["total_timesteps"])
    p.add_argument("--seed", type=int, default=d.seed, help=docs["seed"])
    p.add_argument("--out", default=d.out_dir, metavar="DIR", help=docs["out_dir"])
    p.add_argument("--run-name", default=None, help=docs["run_name"])
    p.add_argument("--resume", action="store_true", help=docs["resume"])
    p.add_argument("--hyperparams", default=None, metavar="YML", help=docs["hyperparams_file"])
    p.add_argument("--n-envs", type=int, default=None, help=docs["n_envs"])
    p.add_argument("--control-dt-s", type=float, default=None, help=docs["control_dt_s"])
    p.add_argument(
        "--checkpoint-freq", type=int, default=d.checkpoint_freq, help=docs["checkpoint_freq"]
    )
    p.add_argument("--eval-freq", type=int, default=d.eval_freq, help=docs["eval_freq"])
    p.add_argument(
        "--n-eval-episodes", type=int, default=d.n_eval_episodes, help=docs["n_eval_episodes"]
    )
    p.add_argument(
        "--vectorization", default=d.vectorization, choices=("auto", "native", "dummy"),
        help=docs["vectorization"],
    )  # fmt: skip
    p.add_argument(
        "--hp", action="append", default=[], metavar="KEY=VALUE",
        help="hyperparameter override, repeatable: KEY=VALUE with a YAML value "
        "(learning_rate=1e-4, policy_kwargs='dict(net_arch=[64, 64])') or a mapping "
        "('{\"learning_rate\": 1e-4}'); checked against the algorithm's arguments",
    )  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-tensorboard", action="store_true", help="no TensorBoard logs")
    p.add_argument("--verbose", type=int, default=0, help=docs["verbose"])
    p.set_defaults(func=_train)
