# PPO for the point-to-point family started from a clone of a Mach-first nmpc, in the RL Baselines3
# Zoo format plus LuControl's warm_start key (baselines/rl/warm_start.py); the same file drives
# "lucontrol train --algo ppo --env LuPointToPoint-v0
# --hyperparams baselines/rl/hyperparams/ppo_point_to_point_warm_machfirst.yml".
# ppo_point_to_point.yml's family, wrappers and reward (a new task of the suite's generator at
# every reset, never one of the suite's; 16 copies in DummyVecEnv, 256 steps per rollout,
# minibatches of 1,024, 10 epochs) with ppo_challenge_warm.yml's warm start:
# - warm_start: three DAgger rounds of 32 copies, each flown until every copy has ended an episode
#   (38,400 labelled steps per round, 115,200 in all), labelled by nmpc built without the env (it reads only the observation,
#   as the agent does, and extrapolates the reference from it); round r is flown by nmpc with
#   probability 0.5^r per step and by the policy otherwise, and after each round the policy's mean
#   and value are fitted to every label so far (20 epochs);
# - the expert puts Mach first, with task 3's setting (s_h 50 ft, s_V 2 ft/s; the leaderboard's
#   nmpc, 5 ft and 4 ft/s, holds the altitude and lets Mach lag: it is close on 10 of the first
#   suite's 20 tasks, the other 10 mostly by its Mach error). The setting was taken from task 3,
#   not tuned on the point-to-point tasks;
# - anchor_batches: 8 behaviour-cloning minibatches on those labels before each PPO rollout;
# - 2 M PPO steps, learning rate 1e-4 falling linearly to 0, clip range 0.1, initial action noise
#   exp(-2.3) = 0.1.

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
      sigma_altitude_ft: 50.0
      sigma_velocity_fps: 2.0
    n_envs: 32
    rounds: 3
    epochs: 20
    anchor_batches: 8
    anchor_weight: 1.0
