# A training-family study for Challenge task 2 (Mach 1.4 at 40,000 ft), not a shipped recipe:
# ppo_challenge.yml's task-2 entry with the paper's randomisation narrowed to the cases the
# agents are judged on (Table 1's start perturbations, altitude offsets up to +200 ft, the
# paper's wind with probability 1/2, one aero scale in 0.7-1.3) in place of altitude offsets up
# to +1000 ft. Results per seed in docs/guide/challenge_agents.md ("The training family").
#   lucontrol train --algo ppo --env LuChallenge2-v0 --seed N --timesteps 3000000 \
#     --vectorization native --hyperparams baselines/rl/hyperparams/ppo_challenge2_table1.yml \
#     --eval-freq 100000 --n-eval-episodes 8 --checkpoint-freq 500000

LuChallenge2-v0:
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
    - baselines.rl.wrappers.WideSpeedReward
    - baselines.rl.wrappers.EpisodeMetricsInfo
  monitor_kwargs: "dict(info_keywords=(\"E_bar_ft\", \"E_max_ft\", \"crashed\", \"departed\"))"
  callback: baselines.rl.callbacks.EpisodeMetricsCallback
