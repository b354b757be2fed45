# PPO for the residual on the curve task (agents/README.md, "Curve task"): ppo.yml's
# suspension entry with a learning rate five times lower. With ppo.yml's own the residual's
# held-out return fell as it trained (the controllable part of the curve's cost is a few
# thousandths of a step's, under the spread of its Q/P floor); with this one it stays near
# its base. python -m agents.train --task curve --residual skyhook --hyperparams THIS_FILE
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
    learning_rate: lin_2e-5  # ppo.yml's lin_1e-4 / 5
    clip_range: 0.2
    ent_coef: 0.0
    max_grad_norm: 0.5
    policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -4.0}
