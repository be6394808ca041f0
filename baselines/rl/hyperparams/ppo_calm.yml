# PPO on the minimum-time climb with a calmer optimiser than ppo.yml: 16 envs (8,192 steps per
# rollout), learning rate 1e-4, minibatch 512; everything else (reward, wrappers, randomisation) is
# the LuClimb-v0 entry of ppo.yml. Over 3 seeds it learns far more evenly than ppo.yml (see the
# README's reinforcement-learning section).
#   lucontrol train --algo ppo --env LuClimb-v0 --hyperparams baselines/rl/hyperparams/ppo_calm.yml
#   python -m rl_zoo3.train --algo ppo --env LuClimb-v0 --gym-packages lucontrol_env \
#       --conf-file baselines/rl/hyperparams/ppo_calm.yml
LuClimb-v0:
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: !!float 1e-4
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
  vf_coef: 0.5
  normalize: "{'norm_obs': True, 'norm_reward': True, 'clip_obs': 10.0}"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)"
  env_kwargs:
    control_dt_s: 0.1
    # The climb starts on the runway (h0 = 0), so altitude offsets are drawn upwards only; the
    # other ranges are "paper"'s (Table 1). Table 2's extreme rows (-20 deg alpha0, +50 deg theta0,
    # +1000 ft h0) stay outside the training family and test generalisation.
    randomisation:
      perturbation_ranges:
        velocity_fps: [-80.0, 80.0]
        alpha_deg: [-5.0, 5.0]
        theta_deg: [-5.0, 5.0]
        q_deg_s: [-8.0, 8.0]
        altitude_ft: [0.0, 200.0]
      wind_probability: 0.5
      aero_scale_range: [0.7, 1.3]
  env_wrapper:
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.TrainingReward
    - baselines.rl.wrappers.EpisodeMetricsInfo
  monitor_kwargs: "dict(info_keywords=(\"E_bar_ft\", \"E_max_ft\", \"crashed\", \"departed\"))"
  callback: baselines.rl.callbacks.EpisodeMetricsCallback

