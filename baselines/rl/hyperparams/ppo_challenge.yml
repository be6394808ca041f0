# PPO for the Challenge tasks, one agent per task, in the RL Baselines3 Zoo format; the same file
# drives "lucontrol train --algo ppo --env LuChallengeK-v0 --vectorization native
# --hyperparams baselines/rl/hyperparams/ppo_challenge.yml".
# One agent per task: the native vector env (one compiled step for the 64 copies) takes one env id,
# and the tasks' errors differ by two orders of magnitude (the oracle's E_max: 80, 61, 2,196 ft),
# so one normalisation of rewards and returns would be task 3's.
# Large batches (64 copies x 128 steps, minibatches of 1,024); incremental actions from trim (see
# baselines/rl/wrappers.py); control_dt_s = 0.1 s; randomisation "paper" (Tables 1-2's initial
# perturbations, the paper's wind with probability 1/2, one aero scale in 0.7-1.3 per episode).
# The reward: the env's own (its altitude, pitch, speed and smoothness terms and the crash
# penalty), not the climb's shaped TrainingReward; on task 2 (Mach 1.4 at 40,000 ft) plus
# WideSpeedReward's wide speed term (the env's is flat beyond ~100 ft/s of error), on task 3 (Mach
# 0.5 to 1.4) AccelerationReward's stronger and wider one.
# normalize: observations by running mean/std, rewards by the running return std.
# Learning rate: on tasks 1 and 2 it falls linearly from 3e-4 to 0 (the Zoo's lin_3e-4), so the
# final model is the one the last, smallest updates settle on; task 3's agents were trained at a
# constant 3e-4.

LuChallenge1-v0: &ppo-challenge
  n_envs: 64
  n_timesteps: !!float 3e6
  policy: MlpPolicy
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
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
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.EpisodeMetricsInfo
  monitor_kwargs: "dict(info_keywords=(\"E_bar_ft\", \"E_max_ft\", \"crashed\", \"departed\"))"
  callback: baselines.rl.callbacks.EpisodeMetricsCallback

LuChallenge2-v0: &ppo-challenge-speed
  <<: *ppo-challenge
  env_wrapper:
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.WideSpeedReward
    - baselines.rl.wrappers.EpisodeMetricsInfo

LuChallenge3-v0:
  <<: *ppo-challenge
  learning_rate: !!float 3e-4
  env_wrapper:
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.AccelerationReward
    - baselines.rl.wrappers.EpisodeMetricsInfo
