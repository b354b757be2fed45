"""Trained policies: the observation pipeline of training and a run folder's model behind
the same ``predict`` as the classical controllers.

Training stacks, on ``limenv.env.sb3.LimBridgeSB3VecEnv``: ``ResidualAction``
(optional: the policy adds to the skyhook's action), ``VelocityObservation``
(optional: appends the car-body velocity estimates the skyhook uses, since the sensor
observation has accelerations but no heave or sway velocity), ``VecMonitor``,
``VecNormalize``. ``TrainedPolicy`` repeats these steps on single observations, with the normalisation statistics frozen, so any loop that drives a
classical controller drives a trained one.
"""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np
from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.vec_env import VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

from agents.controllers import Skyhook, VelocityEstimator, _batch, _env_parts, _start_state
from limenv.env.observation import OBS_BOUND

ALGOS = {"ppo": PPO, "sac": SAC, "td3": TD3}
VELOCITY_SCALE = 0.01  # scale of the appended velocity estimates [m/s]


def velocity_features(velocity: np.ndarray) -> np.ndarray:
    """Velocity estimates [m/s] -> observation entries, bounded like the others."""
    return np.clip(velocity / VELOCITY_SCALE, -OBS_BOUND, OBS_BOUND)


class VelocityObservation(VecEnvWrapper):
    """Appends ``VelocityEstimator``'s car-body velocities (scale 0.01 m/s) to the
    observation; the estimate restarts from rest with every episode."""

    def __init__(self, venv):
        from gymnasium import spaces

        cfg, labels = _env_parts(venv)
        self.estimator = VelocityEstimator(labels, cfg.scenario.n_cars, cfg.ctrl_dt)
        low = np.concatenate([venv.observation_space.low,
                              np.full(self.estimator.width, -OBS_BOUND)])
        space = spaces.Box(low.astype(np.float32), -low.astype(np.float32), dtype=np.float32)
        super().__init__(venv, observation_space=space)
        self.velocity = np.zeros((venv.num_envs, self.estimator.width))

    def _augment(self, obs: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        return np.concatenate([obs, velocity_features(velocity)], axis=-1).astype(np.float32)

    def reset(self) -> VecEnvObs:
        obs = self.venv.reset()
        self.velocity = self.estimator.update(obs.astype(np.float64), 0.0 * self.velocity)
        return self._augment(obs, self.velocity)

    def step_wait(self) -> VecEnvStepReturn:
        obs, reward, done, infos = self.venv.step_wait()
        for i in np.flatnonzero(done):
            last = infos[i]["terminal_observation"]
            v_last = self.estimator.update(np.asarray(last, dtype=np.float64)[None],
                                           self.velocity[i:i + 1])
            infos[i]["terminal_observation"] = self._augment(last, v_last[0])
        self.velocity[done] = 0.0
        self.velocity = self.estimator.update(obs.astype(np.float64), self.velocity)
        return self._augment(obs, self.velocity), reward, done, infos


class ResidualAction(VecEnvWrapper):
    """Residual policy on a classical controller: the env receives
    ``clip(base(obs) + action, -1, 1)``, ``base`` driven with its own filter state on the
    raw observations (so a zero policy output is the classical controller)."""

    def __init__(self, venv, base):
        super().__init__(venv)
        self.base = base
        self.obs = None
        self.state = None
        self.starts = np.ones(venv.num_envs, dtype=bool)

    def reset(self) -> VecEnvObs:
        self.obs = self.venv.reset()
        self.state, self.starts = None, np.ones(self.num_envs, dtype=bool)
        return self.obs

    def step_async(self, actions: np.ndarray) -> None:
        base, self.state = self.base.predict(self.obs, self.state, self.starts)
        self.venv.step_async(np.clip(base + actions, -1.0, 1.0))

    def step_wait(self) -> VecEnvStepReturn:
        self.obs, reward, done, infos = self.venv.step_wait()
        self.starts = done.copy()
        return self.obs, reward, done, infos


def read_config(run_dir: str | Path) -> dict:
    with open(Path(run_dir) / "config.json") as fh:
        return json.load(fh)


class TrainedPolicy:
    """The model of a run folder with its observation pipeline.

    ``TrainedPolicy.load(run_dir, which="best")`` loads ``best_model.zip`` (the best
    held-out evaluation) or ``which="final"`` ``model.zip``, and the matching
    normalisation statistics. ``env_kwargs`` are the environment's keyword arguments of
    the run (the policy only fits observations of that scenario).
    """

    def __init__(self, model, config: dict, obs_rms=None, clip_obs: float = 10.0,
                 epsilon: float = 1e-8, name: str = "trained"):
        self.model = model
        self.config = config
        self.env_kwargs = dict(config["env_kwargs"])
        self.obs_rms = obs_rms
        self.clip_obs = clip_obs
        self.epsilon = epsilon
        self.name = name
        self.estimator = None
        self.state_width = 0  # velocity estimates
        if config.get("velocity_estimate"):
            obs = config["observation"]
            self.estimator = VelocityEstimator(tuple(obs["labels"]), obs["n_cars"],
                                               obs["ctrl_dt"])
            self.state_width = self.estimator.width
        self.base = None
        if config.get("residual"):
            self.base = Skyhook(**config["residual"])
        self.base_width = self.base.state_width if self.base is not None else 0
        # VecFrameStack: the last n_stack observations (velocity estimates appended), the
        # oldest first, zeros before the episode's first; the state keeps all but the newest
        self.n_stack = int(config.get("hyperparams", {}).get("frame_stack") or 1)
        self.stack_width = 0
        if self.n_stack > 1:
            n_obs = len(config["observation"]["labels"]) + self.state_width
            self.stack_width = (self.n_stack - 1) * n_obs

    @classmethod
    def load(cls, run_dir: str | Path, which: str = "best") -> TrainedPolicy:
        run = Path(run_dir)
        config = read_config(run)
        prefix = {"best": "best_", "final": ""}[which]
        model_path = run / f"{prefix}model.zip"
        if not model_path.exists():
            model_path = run / "model.zip"
            prefix = ""
        if not model_path.exists():
            raise FileNotFoundError(f"run folder {run} holds no checkpoint (best_model.zip, "
                                    "model.zip): a repository copy of a run keeps only its "
                                    "summaries; train or resume the run first")
        model = ALGOS[config["algo"]].load(model_path, device="cpu")
        norm_path = run / f"{prefix}vecnormalize.pkl"
        obs_rms, clip, eps = None, 10.0, 1e-8
        if norm_path.exists():
            with open(norm_path, "rb") as fh:
                vn = pickle.load(fh)
            if vn.norm_obs:
                obs_rms, clip, eps = vn.obs_rms, vn.clip_obs, vn.epsilon
        return cls(model, config, obs_rms, clip, eps, name=run.name)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs, single = _batch(observation)
        raw = obs
        n = obs.shape[0]
        widths = np.cumsum([self.state_width, self.base_width])
        full = _start_state(state, episode_start, n, widths[-1] + self.stack_width)
        s, base_state, older = np.split(full, widths, axis=1)
        if self.estimator is not None:
            s = self.estimator.update(obs, s)
            # float32 like VelocityObservation's output
            obs = np.concatenate([obs, velocity_features(s)], axis=1).astype(np.float32)
        if self.n_stack > 1:
            stacked = np.concatenate([older, obs], axis=1)
            older = stacked[:, obs.shape[1]:]
            obs = stacked
        if self.obs_rms is not None:
            obs = np.clip((obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon),
                          -self.clip_obs, self.clip_obs)  # VecNormalize.normalize_obs
        action, _ = self.model.predict(obs.astype(np.float32), deterministic=deterministic)
        if self.base is not None:
            base, base_state = self.base.predict(raw.astype(np.float32), base_state)
            action = base + action
        action = np.clip(action, -1.0, 1.0).astype(np.float32)
        s = np.concatenate([s, base_state, older], axis=1)
        return (action[0], s[0]) if single else (action, s)
