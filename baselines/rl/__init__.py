"""Reinforcement-learning agents for LuControl: configuration, training, hyperparameters.

``lucontrol train`` (see :mod:`benchmarks.cli.train`) runs :func:`baselines.rl.train.train`
with a :class:`baselines.rl.config.TrainConfig`; the per-env hyperparameters are the RL Baselines3
Zoo YAML files in ``baselines/rl/hyperparams/``.
"""
