# PPO for the Challenge tasks started from a clone of nmpc's flights, in the RL Baselines3 Zoo
# format plus LuControl's warm_start key (baselines/rl/warm_start.py); the same file drives
# "lucontrol train --algo ppo --env LuChallengeK-v0 --vectorization native
# --hyperparams baselines/rl/hyperparams/ppo_challenge_warm.yml".
# ppo_challenge.yml's recipe (64 copies through the native vector env, 128 steps per rollout,
# minibatches of 1,024, 10 epochs, gamma 0.99, VecNormalize, incremental actions from trim,
# control_dt_s 0.1 s, randomisation "paper", the env's reward plus WideSpeedReward on task 2 and
# AccelerationReward on task 3) with:
# - warm_start: before PPO's first step, three rounds of 48 env copies flown to an episode end
#   (86,400 labelled steps), nmpc labelling every step with the incremental action nearest its
#   own (nmpc built without the env: it reads only the observation, as the agent does); round r
#   is flown by nmpc with probability 0.5^r per step and by the policy otherwise (DAgger), and
#   after each round the policy's mean and value are fitted to everything so far (20 epochs);
# - anchor_batches: 8 behaviour-cloning minibatches on those labels before each PPO rollout,
#   which keeps PPO from drifting off the cloned policy (without them the nominal E_max rose
#   from 94 to 147 ft on task 1 and from 73 to 91 ft on task 2 in 3 M steps);
# - 2 M PPO steps (with the anchor the evaluations were flat from 0.1 M to 3 M steps).
# - a smaller step for a policy that starts good: learning rate 1e-4 falling linearly to 0,
#   clip range 0.1, initial action noise exp(-2.3) = 0.1 (was 0.37).
# On task 3 nmpc holds its altitude and lets Mach lag (E_max 68.6 ft, Mach error 0.173, above the
# 0.145 the agents are asked for): its clone starts from a flight that misses the Mach target.
# The task-3 entry is a study (the clones of three seeds, docs/guide/challenge_agents.md), not
# shipped: the shipped families ppo-warm-challenge-sN fly task 3 with ppo-challenge3-sN.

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

LuChallenge2-v0:
  <<: *ppo-challenge-warm
  env_wrapper:
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.WideSpeedReward
    - baselines.rl.wrappers.EpisodeMetricsInfo

# Task 3's episodes are 120 s (1,200 steps): 24 copies per round give the same 86,400 labels.
LuChallenge3-v0:
  <<: *ppo-challenge-warm
  env_wrapper:
    - baselines.rl.wrappers.IncrementalAction
    - baselines.rl.wrappers.AccelerationReward
    - baselines.rl.wrappers.EpisodeMetricsInfo
  warm_start:
    expert: nmpc
    n_envs: 24
    rounds: 3
    epochs: 20
    anchor_batches: 8
    anchor_weight: 1.0
