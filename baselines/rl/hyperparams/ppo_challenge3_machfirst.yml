# A reward study for Challenge task 3 (Mach 0.5 to 1.4 at 30,000 ft), not a shipped recipe:
# ppo_challenge.yml's task-3 entry with baselines.rl.wrappers.MachFirstRampReward (speed first,
# the altitude term phased in from 1.28 M to 2.24 M steps, the crash penalty scaled to the shaped
# reward) in place of AccelerationReward; constant learning rate 3e-4, 3 M steps per seed.
# Results per seed in docs/guide/challenge_agents.md ("Task 3: the acceleration").
#   lucontrol train --algo ppo --env LuChallenge3-v0 --seed N --timesteps 3000000 \
#     --vectorization native --hyperparams baselines/rl/hyperparams/ppo_challenge3_machfirst.yml \
#     --eval-freq 100000 --n-eval-episodes 8 --checkpoint-freq 500000

LuChallenge3-v0:
  n_envs: 64
  n_timesteps: !!float 3e6
  policy: MlpPolicy
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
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
    - baselines.rl.wrappers.MachFirstRampReward
    - baselines.rl.wrappers.EpisodeMetricsInfo
  monitor_kwargs: "dict(info_keywords=(\"E_bar_ft\", \"E_max_ft\", \"crashed\", \"departed\"))"
  callback: baselines.rl.callbacks.EpisodeMetricsCallback
