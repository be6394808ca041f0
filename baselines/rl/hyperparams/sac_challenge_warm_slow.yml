# sac_challenge_warm.yml's task-1 entry with SAC's learning rate 3e-5 in place of 1e-4. With 1e-4,
# two of five seeds left nmpc's clone within SAC's first 50,000 steps while the anchor's action
# error on the labels stayed small: the actor was moved in the states the labels do not cover,
# by a critic fitted to few of them. A smaller step lets the critic learn those states before the
# actor has gone far from the clone. The warm start, its anchor (learning rate 1e-3, its own) and
# everything else are as there (tests/test_train.py checks it). Budget: 0.5 M environment steps
# per seed, five seeds per task; tasks 2 and 3 below.

LuChallenge1-v0: &sac-slow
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
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.EpisodeMetricsInfo
  monitor_kwargs: "dict(info_keywords=(\"E_bar_ft\", \"E_max_ft\", \"crashed\", \"departed\"))"
  callback: baselines.rl.callbacks.EpisodeMetricsCallback
  warm_start: &sac-slow-warm-start
    expert: nmpc
    n_envs: 48
    rounds: 3
    epochs: 20
    anchor_batches: 2
    anchor_weight: 1.0
    log_std: -2.3

# Task 2: sac_challenge_warm.yml's task-2 entry (WideSpeedReward, four DAgger rounds) with the same
# learning rate. Budget: 0.5 M steps per seed, five seeds.
LuChallenge2-v0:
  <<: *sac-slow
  env_wrapper:
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.WideSpeedReward
    - baselines.rl.wrappers.EpisodeMetricsInfo
  warm_start:
    <<: *sac-slow-warm-start
    rounds: 4

# Task 3: sac_challenge_warm.yml's task-3 entry (AccelerationReward; nmpc with Mach first, s_h 50 ft
# and s_V 2 ft/s, three rounds of 24 copies) with the same learning rate. Budget: 0.5 M steps per
# seed, five seeds.
LuChallenge3-v0:
  <<: *sac-slow
  env_wrapper:
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.AccelerationReward
    - baselines.rl.wrappers.EpisodeMetricsInfo
  warm_start:
    <<: *sac-slow-warm-start
    expert_kwargs:
      sigma_altitude_ft: 50.0
      sigma_velocity_fps: 2.0
    n_envs: 24
