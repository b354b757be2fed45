"""stable-baselines3 ``VecEnv`` on the native LimBridge-v0 vector environment.

>>> from stable_baselines3 import PPO                           # doctest: +SKIP
>>> from limenv.env.sb3 import LimBridgeSB3VecEnv
>>> venv = LimBridgeSB3VecEnv(num_envs=16, control="suspension")  # doctest: +SKIP
>>> PPO("MlpPolicy", venv).learn(100_000)                        # doctest: +SKIP

SB3's semantics: a finished sub-environment is reset within the step, the returned
observation is the new episode's first one, ``infos[i]["terminal_observation"]`` holds
the last one and ``infos[i]["TimeLimit.truncated"]`` tells truncation from termination.
Seeding as ``DummyVecEnv``: ``venv.seed(s)`` gives sub-environment ``i`` the seed ``s + i``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from limenv.env.vector import LimBridgeVectorEnv


def split_infos(infos: dict, n: int) -> list[dict[str, Any]]:
    """A vector env's info dict of arrays and ``_key`` masks -> one dict per sub-env."""
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    for key, values in infos.items():
        if key.startswith("_") or key in ("final_obs", "final_info"):
            continue
        mask = infos[f"_{key}"]
        if isinstance(values, dict):
            for i, sub in enumerate(split_infos(values, n)):
                if mask[i]:
                    out[i][key] = sub
            continue
        items = values.tolist()
        for i in np.flatnonzero(mask):
            out[i][key] = items[i]
    return out


class LimBridgeSB3VecEnv(VecEnv):
    """``num_envs`` passages as one SB3 ``VecEnv`` (keyword arguments of ``LimBridgeEnv``,
    plus ``parallel`` and ``max_episode_steps`` of ``LimBridgeVectorEnv``)."""

    def __init__(self, num_envs: int = 1, **kwargs):
        kwargs.pop("autoreset_mode", None)
        self.venv = LimBridgeVectorEnv(num_envs, autoreset_mode=AutoresetMode.SAME_STEP,
                                       **kwargs)
        self.render_mode = self.venv.render_mode
        super().__init__(num_envs, self.venv.single_observation_space,
                         self.venv.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self):
        seeds = self._seeds
        if all(s is None for s in seeds):
            seed = None
        elif any(s is None for s in seeds):
            raise ValueError("seed either all sub-environments or none")
        else:
            seed = [int(s) for s in seeds]
        options = self._options[0]
        if any(o != options for o in self._options):
            raise ValueError("the sub-environments of one batch share their reset options")
        obs, infos = self.venv.reset(seed=seed, options=options or None)
        self.reset_infos = split_infos(infos, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        obs, reward, terminated, truncated, infos = self.venv.step(self._actions)
        dones = terminated | truncated
        per_env = split_infos(infos, self.num_envs)
        if dones.any():
            final = split_infos(infos["final_info"], self.num_envs)
            for i in np.flatnonzero(dones):
                self.reset_infos[i] = per_env[i]
                per_env[i] = final[i]
                per_env[i]["terminal_observation"] = infos["final_obs"][i]
        for i in range(self.num_envs):
            per_env[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, reward.astype(np.float32), dones, per_env

    def close(self) -> None:
        self.venv.close()

    def _indices(self, indices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        """The vector env's attribute, once per requested sub-environment."""
        value = getattr(self.venv, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        fn = getattr(self.venv, method_name)
        return [fn(*method_args, **method_kwargs) for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._indices(indices)]
