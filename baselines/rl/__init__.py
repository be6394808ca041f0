"""Reinforcement-learning agents for LuControl: configuration, training, hyperparameters.

``lucontrol train`` (see ``benchmarks.cli.train``) runs ``baselines.rl.train.train``
with a ``baselines.rl.config.TrainConfig``; the per-env hyperparameters are the RL Baselines3
Zoo YAML files in ``baselines/rl/hyperparams/``.
"""
