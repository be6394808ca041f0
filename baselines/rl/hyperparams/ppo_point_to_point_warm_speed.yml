# PPO for the point-to-point family started from a clone of an nmpc that weighs the speed error
# 8 times the leaderboard's (s_V 0.5 ft/s against 4; s_h 5 ft as there): the same as
# ppo_point_to_point_warm.yml but for the expert. The same file drives "lucontrol train --algo ppo
# --env LuPointToPoint-v0 --hyperparams baselines/rl/hyperparams/ppo_point_to_point_warm_speed.yml".
# The weighting was chosen on the third suite alone (seed 2028,
# docs/point_to_point_agents/oracle_bounds_seed2028.json), flown by nmpc without the env before
# any agent was trained on it: of twelve (s_h ft, s_V ft/s) pairs, (5, 4), (50, 2), (10, 2),
# (20, 2), (5, 2), (10, 1), (20, 1), (10, 1.5), (20, 3), (5, 1), (5, 0.5), (2.5, 1), the most
# tasks close to the oracle (17 of 20; the leaderboard's (5, 4): 14), then the most within the
# limits (6 of 8), then the lowest suite score (2.48).
# A study (two seeds), not shipped.

LuPointToPoint-v0:
  n_envs: 16
  n_timesteps: !!float 2e6
  policy: MlpPolicy
  n_steps: 256
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_1e-4
  ent_coef: 0.0
  clip_range: 0.1
  max_grad_norm: 0.5
  vf_coef: 0.5
  normalize: "{'norm_obs': True, 'norm_reward': True, 'clip_obs': 10.0}"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-2.3)"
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
    rounds: 3
    epochs: 20
    anchor_batches: 8
    anchor_weight: 1.0
