# sac_point_to_point_warm_slow.yml (SAC at learning rate 3e-5 from an nmpc clone) started from the
# clone of ppo-warm-r6-p2p instead: the expert that weighs the speed error 8 times the
# leaderboard's (s_h 5 ft, s_V 0.5 ft/s) and six DAgger rounds (230,400 labels), as in
# ppo_point_to_point_warm_speed_rounds6.yml. Everything else as in sac_point_to_point_warm_slow.yml
# (tests/test_train.py checks it). At 3e-5 SAC improved on its clone of the leaderboard's nmpc on
# every seed and suite flown; this asks whether it does so from the clone closest to the oracle.
# Budget: 0.5 M environment steps per seed, seeds 0-4 in that order.
# The recipe of the shipped group sac-warm-r6-p2p (five seeds; docs/guide/point_to_point_agents.md,
# "SAC from the six-round clone").

LuPointToPoint-v0:
  n_envs: 16
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  learning_rate: !!float 3e-5
  buffer_size: 1000000
  learning_starts: 0
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 2
  ent_coef: auto_0.01
  target_entropy: -4.0
  normalize: "{'norm_obs': True, 'norm_reward': False, 'clip_obs': 10.0}"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], qf=[128, 128]))"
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
  warm_start:
    expert: nmpc
    expert_kwargs:
      sigma_altitude_ft: 5.0
      sigma_velocity_fps: 0.5
    n_envs: 32
    rounds: 6
    epochs: 20
    anchor_batches: 2
    anchor_weight: 1.0
    log_std: -2.3
