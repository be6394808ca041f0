# SAC for the Challenge tasks, one agent per task, in the RL Baselines3 Zoo format; the same file
# drives "lucontrol train --algo sac --env LuChallengeK-v0 --vectorization native
# --hyperparams baselines/rl/hyperparams/sac_challenge.yml".
# The environment side is ppo_challenge.yml's: the env's own reward (plus WideSpeedReward's wide
# speed term on task 2, AccelerationReward's on task 3), incremental actions from trim,
# control_dt_s = 0.1 s, randomisation "paper", through the native vector env.
# 16 copies, one update of a 256-sample minibatch per 8 transitions (gradient_steps 2 per step of
# the 16 copies): an eighth of SAC's usual update ratio, for wall-clock speed on two cores.
# normalize: observations only (running mean/std; the replay buffer keeps raw observations and
# SB3 normalises them when sampling); rewards stay raw so the entropy temperature sees their scale.
# Budget: 0.5 M environment steps per seed, a sixth of PPO's 3 M.

LuChallenge1-v0: &sac-challenge
  n_envs: 16
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  learning_rate: !!float 3e-4
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 2
  ent_coef: auto
  normalize: "{'norm_obs': True, 'norm_reward': False, 'clip_obs': 10.0}"
  policy_kwargs: "dict(net_arch=[128, 128], log_std_init=-2.0)"
  env_kwargs:
    control_dt_s: 0.1
    randomisation: paper
  env_wrapper:
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.EpisodeMetricsInfo
  monitor_kwargs: "dict(info_keywords=(\"E_bar_ft\", \"E_max_ft\", \"crashed\", \"departed\"))"
  callback: baselines.rl.callbacks.EpisodeMetricsCallback

LuChallenge2-v0:
  <<: *sac-challenge
  env_wrapper:
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.WideSpeedReward
    - baselines.rl.wrappers.EpisodeMetricsInfo

LuChallenge3-v0:
  <<: *sac-challenge
  env_wrapper:
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.AccelerationReward
    - baselines.rl.wrappers.EpisodeMetricsInfo
