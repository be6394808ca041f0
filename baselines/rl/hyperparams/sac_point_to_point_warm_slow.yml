# sac_point_to_point_warm.yml with SAC's learning rate 3e-5 in place of 1e-4, as
# sac_challenge_warm_slow.yml is sac_challenge_warm.yml at 3e-5 (there the smaller step kept nmpc's
# clone on every seed of all three Challenge tasks, where 1e-4 lost it on two to four of five).
# Everything else, the warm start and its anchor included, is as there (tests/test_train.py checks
# it). Budget: 0.5 M environment steps per seed; seeds 0 and 1 first.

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
    n_envs: 32
    rounds: 3
    epochs: 20
    anchor_batches: 2
    anchor_weight: 1.0
    log_std: -2.3
