# PPO for the Challenge tasks started from a clone of nmpc's flights, in the RL Baselines3 Zoo
# format plus LuControl's warm_start key (baselines/rl/warm_start.py); the same file drives
# "lucontrol train --algo ppo --env LuChallengeK-v0 --vectorization native
# --hyperparams baselines/rl/hyperparams/ppo_challenge_warm.yml".
# ppo_challenge.yml's recipe (64 copies through the native vector env, 128 steps per rollout,
# minibatches of 1,024, 10 epochs, gamma 0.99, VecNormalize, incremental actions from trim,
# control_dt_s 0.1 s, randomisation "paper", the env's reward plus WideSpeedReward on task 2 and
# AccelerationReward on task 3) with:
# - warm_start: before PPO's first step, three rounds (task 2: four, below) of 48 env copies
#   flown to an episode end (86,400 labelled steps), nmpc labelling every step with the
#   incremental action nearest its own (nmpc built without the env: it reads only the
#   observation, as the agent does); round r
#   is flown by nmpc with probability 0.5^r per step and by the policy otherwise (DAgger), and
#   after each round the policy's mean and value are fitted to everything so far (20 epochs);
# - anchor_batches: 8 behaviour-cloning minibatches on those labels before each PPO rollout,
#   which keeps PPO from drifting off the cloned policy (without them the nominal E_max rose
#   from 94 to 147 ft on task 1 and from 73 to 91 ft on task 2 in 3 M steps);
# - 2 M PPO steps (with the anchor the evaluations were flat from 0.1 M to 3 M steps).
# - a smaller step for a policy that starts good: learning rate 1e-4 falling linearly to 0,
#   clip range 0.1, initial action noise exp(-2.3) = 0.1 (was 0.37).
# On task 3 the leaderboard's nmpc holds its altitude and lets Mach lag (E_max 68.6 ft, Mach error
# 0.173, above the 0.145 the agents are asked for), and so did its clones; task 3's expert is nmpc
# with a Mach-first weighting (below).

LuChallenge1-v0: &ppo-challenge-warm
  n_envs: 64
  n_timesteps: !!float 2e6
  policy: MlpPolicy
  n_steps: 128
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
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.EpisodeMetricsInfo
  monitor_kwargs: "dict(info_keywords=(\"E_bar_ft\", \"E_max_ft\", \"crashed\", \"departed\"))"
  callback: baselines.rl.callbacks.EpisodeMetricsCallback
  warm_start:
    expert: nmpc
    n_envs: 48
    rounds: 3
    epochs: 20
    anchor_batches: 8
    anchor_weight: 1.0

# Task 2: four rounds (115,200 labels) and 3 M PPO steps. With three rounds and 2 M steps one
# seed of five ended at a Mach error of 0.0226 (asked: 0.02) and the five flew 9.5 x and 26 x
# the bound from Table 1's -5 deg alpha and +5 deg theta starts; a pilot of seed 0 with four
# rounds and 3 M steps flew 0.0145, and 16.4 and 10.4 ft from those starts (was 26.4 and 27.5).
LuChallenge2-v0:
  <<: *ppo-challenge-warm
  n_timesteps: !!float 3e6
  env_wrapper:
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.WideSpeedReward
    - baselines.rl.wrappers.EpisodeMetricsInfo
  warm_start:
    expert: nmpc
    n_envs: 48
    rounds: 4
    epochs: 20
    anchor_batches: 8
    anchor_weight: 1.0

# Task 3's episodes are 120 s (1,200 steps): 24 copies per round give the same 86,400 labels.
# The expert is nmpc with Mach first: s_h 50 ft and s_V 2 ft/s (the leaderboard's nmpc: 5 ft and
# 4 ft/s, which holds the altitude and lets Mach lag by 0.173). Nominal task 3, flown through the
# incremental action: E_max 1,842 ft and Mach error 0.096 (the oracle: 2,196 ft, 0.0725).
LuChallenge3-v0:
  <<: *ppo-challenge-warm
  env_wrapper:
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.AccelerationReward
    - baselines.rl.wrappers.EpisodeMetricsInfo
  warm_start:
    expert: nmpc
    expert_kwargs:
      sigma_altitude_ft: 50.0
      sigma_velocity_fps: 2.0
    n_envs: 24
    rounds: 3
    epochs: 20
    anchor_batches: 8
    anchor_weight: 1.0
