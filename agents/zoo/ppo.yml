# PPO hyperparameters of LimBridge-v0 in rl-zoo3's flat layout (one entry per environment
# id; every key but rl-zoo3's own - n_timesteps, n_envs, normalize, policy_kwargs as a
# Python string, env_wrapper, frame_stack - is a keyword argument of PPO), for
#   python -m rl_zoo3.train --algo ppo --env LimBridge-v0 --gym-packages limenv \
#       --conf-file agents/zoo/ppo.yml --env-kwargs task:"'service'"
# rl-zoo3 takes the environment's keyword arguments from its command line only
# (--env-kwargs key:value), not from this file. The same PPO settings as
# agents/hyperparams/ppo.yml (LimBridge-v0 / suspension) without agents.train's own keys
# (velocity_estimate, residual, env_kwargs), which rl-zoo3 would pass to PPO.
LimBridge-v0:
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  n_envs: 16
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: lin_1e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-4.0)"
