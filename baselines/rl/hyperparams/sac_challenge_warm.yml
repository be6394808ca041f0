# SAC for Challenge task 1 started from a clone of nmpc's flights, in the RL Baselines3 Zoo format
# plus LuControl's warm_start key (baselines/rl/warm_start.py); the same file drives
# "lucontrol train --algo sac --env LuChallenge1-v0 --vectorization native
# --hyperparams baselines/rl/hyperparams/sac_challenge_warm.yml".
# The environment side and the warm start are ppo_challenge_warm.yml's (the env's own reward,
# incremental actions from trim, control_dt_s 0.1 s, randomisation "paper"; three DAgger rounds of
# 48 copies, 86,400 labels, by the leaderboard's nmpc built without the env). SAC's side is
# sac_point_to_point_warm.yml's, the setting that held the clone there: 16 copies, one update of a
# 256-sample minibatch per 8 transitions, learning rate 1e-4, the entropy weight tuned from 0.01
# toward an entropy of -4, the actor's log standard deviation fitted to -2.3, every labelled
# transition in the replay buffer (learning_starts 0), two anchor minibatches per step of the
# copies. Budget: 0.5 M environment steps per seed (a quarter of PPO's 2 M on tasks 1 and 3, a
# sixth of its 3 M on task 2), five seeds per task.

LuChallenge1-v0: &sac-challenge-warm
  n_envs: 16
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  learning_rate: !!float 1e-4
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
  warm_start: &sac-challenge-warm-start
    expert: nmpc
    n_envs: 48
    rounds: 3
    epochs: 20
    anchor_batches: 2
    anchor_weight: 1.0
    log_std: -2.3

# Task 2: ppo_challenge_warm.yml's task-2 environment side (WideSpeedReward) and warm start (four
# rounds of 48 copies, 115,200 labels) with the same SAC settings and budget as task 1.
LuChallenge2-v0:
  <<: *sac-challenge-warm
  env_wrapper:
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.WideSpeedReward
    - baselines.rl.wrappers.EpisodeMetricsInfo
  warm_start:
    <<: *sac-challenge-warm-start
    rounds: 4

# Task 3: ppo_challenge_warm.yml's task-3 environment side (AccelerationReward) and warm start
# (nmpc with Mach first, s_h 50 ft and s_V 2 ft/s; three rounds of 24 copies of the 120 s
# episodes, 86,400 labels) with the same SAC settings and budget as task 1.
LuChallenge3-v0:
  <<: *sac-challenge-warm
  env_wrapper:
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.AccelerationReward
    - baselines.rl.wrappers.EpisodeMetricsInfo
  warm_start:
    <<: *sac-challenge-warm-start
    expert_kwargs:
      sigma_altitude_ft: 50.0
      sigma_velocity_fps: 2.0
    n_envs: 24
