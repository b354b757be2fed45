# PPO hyperparameters, keyed by environment id, then control mode (rl-zoo layout).
# env_kwargs: the training scenario (one car, 8 bridge modes: about 3x the steps/s of the
# 4-car, 40-mode paper train; see agents/README.md). velocity_estimate appends the
# car-body velocity estimates to the observation (agents.policy.VelocityObservation).
LimBridge-v0:
  suspension:
    n_timesteps: !!float 1e6
    policy: MlpPolicy
    n_envs: 16
    normalize: {norm_obs: true, norm_reward: true}
    velocity_estimate: true
    env_kwargs: {n_cars: 1, n_modes: 8, speed_kmh: [50.0, 90.0], load: [AW0, AW2]}
    n_steps: 256
    batch_size: 512
    n_epochs: 10
    gamma: 0.98
    gae_lambda: 0.95
    learning_rate: lin_1e-4
    clip_range: 0.2
    ent_coef: 0.0
    max_grad_norm: 0.5
    policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -4.0}
  motor:
    n_timesteps: !!float 5e5
    policy: MlpPolicy
    n_envs: 16
    normalize: {norm_obs: true, norm_reward: true}
    velocity_estimate: false
    env_kwargs: {n_cars: 1, n_modes: 8, speed_kmh: [50.0, 90.0], load: [AW0, AW2]}
    n_steps: 256
    batch_size: 512
    n_epochs: 10
    gamma: 0.99
    learning_rate: lin_3e-4
    policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -4.0}
  both:
    n_timesteps: !!float 1e6
    policy: MlpPolicy
    n_envs: 16
    normalize: {norm_obs: true, norm_reward: true}
    velocity_estimate: true
    env_kwargs: {n_cars: 1, n_modes: 8, speed_kmh: [50.0, 90.0], load: [AW0, AW2]}
    n_steps: 256
    batch_size: 512
    n_epochs: 10
    gamma: 0.99
    learning_rate: lin_3e-4
    policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -4.0}
