# PPO for the point-to-point family, in the RL Baselines3 Zoo format; the same file drives
# "lucontrol train --algo ppo --env LuPointToPoint-v0 --hyperparams
# baselines/rl/hyperparams/ppo_point_to_point.yml".
# One agent for every point-to-point task: each episode flies a new task drawn by the suite's
# generator (lucontrol_env.envs.task_family.PointToPointFamily: the five kinds, start and end
# across the flyable envelope, time constants on either side of what the aircraft can follow),
# never one of the suite's 20 tasks. The family wrapper rebuilds the reference at every reset, so
# the copies run in SB3's DummyVecEnv (the native vector env flies one reference).
# The Challenge recipe otherwise (incremental actions from trim, control_dt_s = 0.1 s,
# randomisation "paper", normalised observations and rewards), with ManoeuvreReward's wide
# altitude and speed terms: the family's errors span 200 ft to several thousand.

LuPointToPoint-v0:
  n_envs: 16
  n_timesteps: !!float 3e6
  policy: MlpPolicy
  n_steps: 256
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
  vf_coef: 0.5
  normalize: "{'norm_obs': True, 'norm_reward': True, 'clip_obs': 10.0}"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)"
  env_kwargs:
    control_dt_s: 0.1
    randomisation: paper
  env_wrapper:
    - lucontrol_env.envs.task_family.PointToPointFamily
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.ManoeuvreReward
    - baselines.rl.wrappers.EpisodeMetricsInfo
  monitor_kwargs: "dict(info_keywords=(\"E_bar_ft\", \"E_max_ft\", \"crashed\", \"departed\"))"
  callback: baselines.rl.callbacks.EpisodeMetricsCallback
