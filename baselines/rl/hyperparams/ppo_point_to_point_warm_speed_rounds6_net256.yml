# ppo_point_to_point_warm_speed_rounds6.yml with a policy network of two layers of 256 in place of
# two of 64: fitted offline to the six-round labels of seed 1 (85/15 split, 60 passes), the
# 64-wide policy's held-out action error is 0.045 and the 256-wide one's 0.036 (the labels'
# variance is 0.095). Trained on seeds 0 and 1, the smaller fit error left the close counts where
# they were (docs/guide/point_to_point_agents.md, "The expert's ceiling, and a wider network"):
# a study, not shipped. Everything else as there, the value network too (tests/test_train.py
# checks it).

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
  policy_kwargs: "dict(net_arch=dict(pi=[256, 256], vf=[64, 64]), log_std_init=-2.3)"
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
    anchor_batches: 8
    anchor_weight: 1.0
