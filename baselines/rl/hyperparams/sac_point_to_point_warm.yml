# SAC for the point-to-point family started from a clone of nmpc's flights, in the RL Baselines3
# Zoo format plus LuControl's warm_start key (baselines/rl/warm_start.py); the same file drives
# "lucontrol train --algo sac --env LuPointToPoint-v0
# --hyperparams baselines/rl/hyperparams/sac_point_to_point_warm.yml".
# The environment side and the warm start are ppo_point_to_point_warm.yml's: a new task of the
# suite's generator at every reset (never one of the suite's), incremental actions, ManoeuvreReward,
# 16 copies in DummyVecEnv; three DAgger rounds of 32 copies (115,200 labels) by the leaderboard's
# nmpc built without the env. For SAC the warm start also fits both critics to the flights'
# returns, the actor's log standard deviation to -2.3 (an action noise of 0.1 before the
# squashing, as PPO's log_std_init), and puts every labelled transition into the replay buffer,
# so learning_starts is 0 (SB3 flies uniform random actions before it).
# SAC: one update of a 256-sample minibatch per 8 transitions (2 gradient steps per step of the 16
# copies), as sac_challenge.yml, at a learning rate of 1e-4 (3e-4 lost the clone within 20,000
# steps of a trial: its flights departed). The entropy weight is tuned from 0.01 (rewards are O(1)
# per step; SB3's start of 1 buys noise before the critic knows the task) toward an entropy of -4:
# with SB3's default target of -2 the weight doubled in 30,000 steps of the trial, since the
# clone's squashed actions (the labels often at +-1) have less entropy than that.
# anchor_batches: 2 behaviour-cloning minibatches of 1,024 labels, at 1e-3, before each of SAC's
# rollouts (one step of the copies): two for SAC's two actor updates.
# Budget: 0.5 M environment steps per seed (a quarter of PPO's 2 M), five seeds.

LuPointToPoint-v0:
  n_envs: 16
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  learning_rate: !!float 1e-4
  buffer_size: 1000000
  learning_starts: 0
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 2
  ent_coef: auto_0.01
  target_entropy: -4.0
  normalize: "{'norm_obs': True, 'norm_reward': False, 'clip_obs': 10.0}"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], qf=[128, 128]))"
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
    n_envs: 32
    rounds: 3
    epochs: 20
    anchor_batches: 2
    anchor_weight: 1.0
    log_std: -2.3
