"""Native vector environment of LimBridge-v0: all passages in one compiled call per step."""

from __future__ import annotations

import inspect

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from limenv.env.config import EnvConfig, config_signature
from limenv.env.core import check_actions, side_view
from limenv.env.engine import STEP_BEFORE_RESET, PassageBatch, ResetNeeded
from limenv.env.observation import OBS_BOUND
from limenv.env.parallelism import choose_parallel
from limenv.env.reward import COSTS, SIGNALS, TERMS
from limenv.validation import integer

RESET_KEYS = ("t", "x_front", "speed_kmh", "status")


class LimBridgeVectorEnv(VectorEnv):
    """``num_envs`` LimBridge-v0 passages stepped together (``gym.make_vec``'s
    ``vector_entry_point``).

    Each sub-environment behaves exactly like ``LimBridgeEnv`` with the same keyword
    arguments: ``reset(seed=s)`` seeds sub-environment ``i`` with ``s + i`` (as
    ``SyncVectorEnv`` does), so trajectories, rewards and infos equal those of a
    ``SyncVectorEnv`` of single environments. Infos are dicts of arrays with ``_key``
    masks, as gymnasium's vector environments give them. Reset options hold for the
    episodes that reset starts (automatic resets take none, as in ``SyncVectorEnv``).
    ``step`` (and an 'rgb_array' ``render``) before a sub-environment's first reset
    raises ``gymnasium.error.ResetNeeded``, as ``SyncVectorEnv`` of ``gym.make``
    environments does; ``sub_envs`` shows each passage as a single environment.

    Args:
        num_envs: passages in the batch.
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (default; the step after the end
            resets, ignoring its action, reward 0), ``SAME_STEP`` (reset within the ending
            step; ``info["final_obs"]``, ``info["final_info"]``) or ``DISABLED`` (reset
            with ``options={"reset_mask": mask}``).
        parallel: ``"auto"`` (default): the multi-core step only where it is faster than
            the serial one, judged from the usable cores, ``num_envs`` and ``n_cars``
            (``limenv.env.parallelism``: on fewer than 4 cores always serial, as measured on
            2 cores); True: spread the passages over the CPU cores (numba ``prange``, a
            kernel of its own, compiled once); False: serial, the single environment's
            kernels. ``self.parallel`` tells which was chosen.
        max_episode_steps: cut-off in control steps; None (default) or -1: none, the
            passage ends each episode (the registration has no limit).
        render_mode: None or 'rgb_array' (a tuple of side views).
        **kwargs: the keyword arguments of ``LimBridgeEnv`` (``limenv.env.EnvConfig.from_kwargs``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100,
                "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, *, autoreset_mode=AutoresetMode.NEXT_STEP,
                 parallel: bool | str = "auto", render_mode: str | None = None, **kwargs):
        num_envs = integer("num_envs", num_envs, 1)
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(f"autoreset_mode must be one of "
                             f"{[m.value for m in AutoresetMode]}, got {autoreset_mode!r}"
                             ) from None
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of "
                             f"{self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        self.config = EnvConfig.from_kwargs(
            kwargs, ("num_envs", "autoreset_mode", "parallel", "render_mode"))
        self.num_envs = num_envs
        self.autoreset_mode = mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.config.ctrl_dt),
                         "autoreset_mode": mode}
        self.parallel = choose_parallel(parallel, num_envs, self.config.scenario.n_cars)
        self._engine = PassageBatch(self.config, num_envs, parallel=self.parallel)
        self._interface = self._engine.interface
        self.single_action_space = spaces.Box(-1.0, 1.0, (self._engine.n_action,),
                                              dtype=np.float32)
        self.single_observation_space = spaces.Box(
            -OBS_BOUND, OBS_BOUND, (self._interface.size,), dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self._rngs: list[np.random.Generator | None] = [None] * num_envs
        self._rng_seeds: list[int | None] = [None] * num_envs
        # every sub-environment has been reset (``never_reset`` of the engine's episode
        # state all False), kept so that a step need not check
        self._all_reset = False
        self._sub_envs: tuple[SubEnvironment, ...] | None = None

    @property
    def batch(self):
        """The ``limenv.sim.BatchSimulator`` of the passages."""
        return self._engine.sim

    @property
    def reward_weights(self) -> dict[str, float]:
        return dict(self._engine.weights)

    @property
    def observation_labels(self) -> tuple[str, ...]:
        return self._interface.labels

    @property
    def dt(self) -> float:
        return self.config.ctrl_dt

    @property
    def max_episode_steps(self) -> int | None:
        """The ``max_episode_steps`` keyword (``LimBridgeEnv.max_episode_steps``)."""
        return self.config.max_episode_steps

    def _seed(self, seed) -> None:
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            super().reset(seed=int(seed))
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed must be an int or a list of {n} seeds, got {seed!r}")
        for i, s in enumerate(seeds):
            if s is not None or self._rngs[i] is None:
                self._rngs[i], self._rng_seeds[i] = seeding.np_random(s)

    def _reset_env(self, b: int, options: dict | None = None) -> None:
        """New episode of sub-environment ``b`` (``options`` for this episode only)."""
        rng = self.sub_env_rng(b)
        self._engine.reset(b, rng, options or {})
        observes = self._interface.observes
        self._interface.reset(b, self._engine.observe()[b] if observes else None, rng)
        if not self._all_reset:
            self._all_reset = not self._engine.episode.never_reset.any()

    def sub_env_rng(self, b: int) -> np.random.Generator:
        """The random generator of sub-environment ``b`` (seeded from entropy if it has
        none yet, as ``Env.np_random``)."""
        if self._rngs[b] is None:
            self._seed([None] * self.num_envs)
        return self._rngs[b]

    @property
    def sub_envs(self) -> tuple[SubEnvironment, ...]:
        """Each sub-environment as a single environment (``SubEnvironment``)."""
        if self._sub_envs is None:
            self._sub_envs = tuple(SubEnvironment(self, b) for b in range(self.num_envs))
        return self._sub_envs

    def reset(self, *, seed=None, options: dict | None = None):
        mask = np.ones(self.num_envs, dtype=bool)
        if options is not None and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"], dtype=bool)
            if mask.shape != (self.num_envs,):
                raise ValueError(f"options['reset_mask'] must have shape ({self.num_envs},)")
        opts = self._engine.check_options(options, reset_mask=True)
        self._seed(seed)
        for b in np.flatnonzero(mask):
            self._reset_env(int(b), opts)
        obs = self._observe()
        return obs, self._reset_infos(mask)

    def _observe(self) -> np.ndarray:
        """Observations of the current states (the interface's last ones when it shapes
        them)."""
        if self._interface.observes:
            return self._interface.current()
        return self._engine.observe()

    def step(self, actions):
        if not self._all_reset:
            self._raise_reset_needed("step")
        a = self._interface.command(check_actions(actions, self.action_space.shape))
        e = self._engine
        ep = e.episode  # its needs_reset and rate_limited
        pending = ep.needs_reset.copy()
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            stepped = ~pending
        elif pending.any():
            raise ResetNeeded("sub-environments "
                              f"{np.flatnonzero(pending).tolist()} are done: reset them first")
        else:
            stepped = np.ones(self.num_envs, dtype=bool)
        reward, out, status, terminated, truncated, obs, clipped = e.step(a)
        self._interface.stepped()
        obs = self._interface.step(obs, stepped, self._rngs)
        ev = e.info_arrays(out, status, clipped)
        if self._interface.rate_limit.active:
            ev["action_rate_limited"] = ep.rate_limited.copy()
        finished = terminated | truncated
        infos: dict = {}
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            for b in np.flatnonzero(pending):
                self._reset_env(int(b))
            if pending.any():
                obs = self._observe()
                reward[pending] = 0.0
                terminated[pending] = False
                truncated[pending] = False
            ep.needs_reset[:] = finished & stepped
            infos = self._step_infos(ev, stepped, pending)
        elif self.autoreset_mode == AutoresetMode.SAME_STEP:
            if finished.any():
                final_obs = np.full(self.num_envs, None, dtype=object)
                for b in np.flatnonzero(finished):
                    final_obs[b] = obs[b]
                    self._reset_env(int(b))
                final_info = self._step_infos(ev, finished, np.zeros_like(finished))
                obs = self._observe()
                infos = {"final_obs": final_obs, "_final_obs": finished.copy(),
                         "final_info": final_info, "_final_info": finished.copy()}
                infos.update(self._step_infos(ev, ~finished, finished))
            else:
                infos = self._step_infos(ev, stepped, np.zeros_like(stepped))
        else:
            ep.needs_reset[:] = finished
            infos = self._step_infos(ev, stepped, np.zeros_like(stepped))
        return obs, reward, terminated, truncated, infos

    def _reset_values(self, key: str, mask: np.ndarray) -> np.ndarray:
        e = self._engine
        if key == "t":
            return np.zeros(self.num_envs)
        if key == "x_front":
            return np.full(self.num_envs, e.solver.start_position)
        if key == "speed_kmh":
            return e.episode.speed_kmh.copy()
        return np.zeros(self.num_envs, dtype=np.int64)

    def _reset_infos(self, mask: np.ndarray) -> dict:
        if not mask.any():
            return {}
        infos = {}
        for key in RESET_KEYS:
            values = self._reset_values(key, mask)
            values[~mask] = 0
            infos[key] = values
            infos[f"_{key}"] = mask.copy()
        return infos

    def _step_infos(self, ev: dict, step_mask: np.ndarray, reset_mask: np.ndarray) -> dict:
        """Infos of the sub-environments in ``step_mask`` (step infos) and ``reset_mask``
        (reset infos), laid out as ``SyncVectorEnv`` lays out the single envs' infos."""
        flat = {f"reward_{k}": ev[k] for k in TERMS}
        flat["cost"] = ev["cost"]
        flat["costs"] = {k: ev[f"cost_{k}"] for k in COSTS}
        for k in SIGNALS:
            flat[k] = ev[k]
        flat["action_clipped"] = ev["action_clipped"]
        if "action_rate_limited" in ev:
            flat["action_rate_limited"] = ev["action_rate_limited"]
        for k in RESET_KEYS:
            flat[k] = ev[k]
        everyone = bool(step_mask.all())
        any_step = bool(step_mask.any())
        any_reset = bool(reset_mask.any())

        def one(values, key):
            if everyone:
                return values.copy(), step_mask.copy()
            out = np.where(step_mask, values, 0).astype(values.dtype)
            mask = step_mask.copy()
            if key in RESET_KEYS and any_reset:
                out[reset_mask] = self._reset_values(key, reset_mask)[reset_mask]
                mask |= reset_mask
            return out, mask

        infos: dict = {}
        for key, values in flat.items():
            if isinstance(values, dict):
                if not any_step:
                    continue
                sub = {}
                for k, v in values.items():
                    sub[k], sub[f"_{k}"] = one(v, k)
                infos[key], infos[f"_{key}"] = sub, step_mask.copy()
            elif any_step or (key in RESET_KEYS and any_reset):
                infos[key], infos[f"_{key}"] = one(values, key)
        return infos

    def _raise_reset_needed(self, call: str) -> None:
        never = np.flatnonzero(self._engine.episode.never_reset).tolist()
        what = (STEP_BEFORE_RESET if call == "step"
                else "Cannot call `env.render()` before calling `env.reset()`")
        raise ResetNeeded(f"{what} (sub-environments {never} were never reset)")

    def render(self):
        """'rgb_array': a tuple of ``num_envs`` side views (``SubEnvironment.render``)."""
        if self.render_mode != "rgb_array":
            return None
        if not self._all_reset:
            self._raise_reset_needed("render")
        return tuple(side_view(self._engine, b) for b in range(self.num_envs))


class SubEnvironment:
    """Sub-environment ``index`` of a ``LimBridgeVectorEnv`` seen as one ``LimBridgeEnv``
    (what SB3's ``get_attr``, ``set_attr`` and ``env_method`` reach through
    ``limenv.env.sb3``).

    Its own: ``reset(seed=, options=)`` (this passage only; the others go on),
    ``render()``, ``np_random`` (settable), ``np_random_seed``, ``scenario``,
    ``episode_steps``, ``max_episode_steps``, ``longest_episode_steps``, the single ``observation_space`` and
    ``action_space``. Every
    other attribute the passages share is read from the vector environment; attributes a
    user sets that the environment does not have are kept per sub-environment. The
    passages of a batch step and close together, through the vector environment (``step``
    and ``close`` of a sub-environment raise NotImplementedError).
    """

    _OWN = ("np_random", "np_random_seed", "scenario", "episode_steps", "max_episode_steps",
            "longest_episode_steps",
            "observation_space", "action_space", "metadata", "unwrapped", "reset", "render",
            "step", "close")

    def __init__(self, venv: LimBridgeVectorEnv, index: int):
        object.__setattr__(self, "_venv", venv)
        object.__setattr__(self, "_index", index)
        object.__setattr__(self, "_user", {})

    def __repr__(self) -> str:
        return f"<SubEnvironment {self._index} of {self._venv!r}>"

    @property
    def np_random(self) -> np.random.Generator:
        return self._venv.sub_env_rng(self._index)

    @property
    def np_random_seed(self) -> int:
        """The seed of ``np_random``; -1 after ``np_random`` was set (as ``Env``)."""
        self._venv.sub_env_rng(self._index)
        return self._venv._rng_seeds[self._index]

    @property
    def scenario(self):
        """The ``limenv.sim.Scenario`` of the current episode."""
        return self._venv._engine.scenarios[self._index]

    @property
    def episode_steps(self) -> int:
        """Control steps of the current episode's passage."""
        e = self._venv._engine
        return -(-int(e.episode.n_phys[self._index]) // e.substeps)

    @property
    def max_episode_steps(self) -> int | None:
        """The ``max_episode_steps`` keyword, as ``LimBridgeEnv.max_episode_steps``."""
        return self._venv.max_episode_steps

    @property
    def longest_episode_steps(self) -> int:
        """Control steps of the longest episode the configuration can give."""
        return self._venv._engine.longest_episode()

    @property
    def observation_space(self) -> spaces.Box:
        return self._venv.single_observation_space

    @property
    def action_space(self) -> spaces.Box:
        return self._venv.single_action_space

    @property
    def metadata(self) -> dict:
        return {k: v for k, v in self._venv.metadata.items() if k != "autoreset_mode"}

    @property
    def unwrapped(self) -> SubEnvironment:
        return self

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """New episode of this passage alone: ``(observation, info)`` as
        ``LimBridgeEnv.reset``."""
        venv, b = self._venv, self._index
        if options is not None and "reset_mask" in options:
            raise ValueError("options['reset_mask'] is for the vector environment, "
                             "not for one of its sub-environments")
        if seed is not None and (isinstance(seed, bool)
                                 or not isinstance(seed, int | np.integer)):
            raise ValueError(f"seed must be an integer or None, got {seed!r}")
        mask = np.zeros(venv.num_envs, dtype=bool)
        mask[b] = True
        seeds = [None] * venv.num_envs
        seeds[b] = None if seed is None else int(seed)
        obs, infos = venv.reset(seed=seeds, options={**(options or {}), "reset_mask": mask})
        return obs[b], {k: infos[k][b].item() for k in RESET_KEYS}

    def render(self):
        """'rgb_array': the side view of this passage (``limenv.env.core.side_view``)."""
        venv = self._venv
        if venv.render_mode != "rgb_array":
            return None
        if venv._engine.episode.never_reset[self._index]:
            venv._raise_reset_needed("render")
        return side_view(venv._engine, self._index)

    def step(self, action):
        raise NotImplementedError("the passages of a batch step together: use the vector "
                                  "environment's step()")

    def close(self):
        raise NotImplementedError("the passages of a batch close together: use the vector "
                                  "environment's close()")

    def __getattr__(self, name: str):
        user = self._user
        if name in user:
            return user[name]
        value = getattr(self._venv, name)
        if callable(value) and not isinstance(value, spaces.Space):
            raise AttributeError(f"{name!r} is a method of the vector environment; of a "
                                 f"sub-environment only reset() and render() can be called")
        return value

    def __setattr__(self, name: str, value) -> None:
        if name == "np_random":
            if not isinstance(value, np.random.Generator):
                raise ValueError(f"np_random must be a numpy.random.Generator, got {value!r}")
            self._venv._rngs[self._index] = value
            self._venv._rng_seeds[self._index] = -1
        elif name in self._OWN or hasattr(self._venv, name):
            raise AttributeError(f"{name!r} of a sub-environment cannot be set (the passages "
                                 f"of a batch share it, or it is read-only)")
        else:
            self._user[name] = value


LimBridgeVectorEnv.__init__.__signature__ = config_signature(
    inspect.Parameter("num_envs", inspect.Parameter.POSITIONAL_OR_KEYWORD, default=1,
                      annotation=int),
    *(inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=default)
      for name, default in (("autoreset_mode", AutoresetMode.NEXT_STEP), ("parallel", "auto"),
                            ("render_mode", None))))
