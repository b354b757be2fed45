"""``parallel="auto"`` of the vector env: the choice rule (not timing), and the serial vector
env running the single environment's compiled kernels (no overload of its own)."""

from __future__ import annotations

import numpy as np
import pytest

from limenv.env import parallelism
from limenv.env.parallelism import choose_parallel

ENVS = (1, 2, 3, 4, 8, 16, 32, 64, 256)
CARS = (1, 2, 4, 8)


@pytest.mark.parametrize("cores", [1, 2, 3])
def test_few_cores_always_serial(cores):
    # measured on 2 cores: the multi-core step was slower at every batch size
    assert not any(choose_parallel("auto", n, c, cores) for n in ENVS for c in CARS)


@pytest.mark.parametrize("cores", [4, 8, 16, 64])
def test_auto_is_monotone_and_needs_work_per_thread(cores):
    grid = {(n, c): choose_parallel("auto", n, c, cores) for n in ENVS for c in CARS}
    for (n, c), par in grid.items():
        if par:  # more passages or more cars never turn it off
            assert all(grid[m, d] for m in ENVS for d in CARS if m >= n and d >= c)
            assert n >= 2 * cores  # at least two passages per thread
            assert n * c >= 4 * cores
    assert not any(grid[1, c] for c in CARS)  # one passage: never
    assert grid[256, 8] == (256 >= 2 * cores)


def test_explicit_choice_is_kept():
    for cores in (1, 2, 64):
        assert choose_parallel(True, 1, 1, cores) is True
        assert choose_parallel(False, 256, 8, cores) is False
        assert choose_parallel(np.True_, 1, 1, cores) is True


@pytest.mark.parametrize("bad", ["yes", "Auto", 1, None, 0.5])
def test_bad_value_names_the_argument(bad):
    with pytest.raises(ValueError, match="parallel must be True, False or 'auto'"):
        choose_parallel(bad, 4, 1, 4)


def test_usable_cores_within_affinity():
    import os

    n = parallelism.usable_cores()
    assert 1 <= n <= len(os.sched_getaffinity(0))


def _overloads():
    from limenv.env import _kernels, engine
    from limenv.sim import kernel

    out = {}
    for module in (_kernels, kernel, engine):
        for name, fn in vars(module).items():
            if hasattr(fn, "overloads") and hasattr(fn, "py_func"):
                out[f"{module.__name__}.{name}"] = len(fn.overloads)
    return out


def test_default_vector_env_reuses_the_single_envs_kernels(monkeypatch):
    import gymnasium as gym

    import limenv
    from limenv.env import LimBridgeVectorEnv

    monkeypatch.setattr(parallelism, "usable_cores", lambda: 2)
    kw = dict(n_cars=1, n_modes=8, contact="rigid")
    env = gym.make(limenv.ENV_ID, **kw)
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    before = _overloads()
    venv = LimBridgeVectorEnv(3, **kw)
    assert venv.parallel is False
    venv.reset(seed=0)
    for _ in range(3):
        venv.step(np.zeros(venv.action_space.shape, dtype=np.float32))
    after = _overloads()
    assert {k: v for k, v in after.items() if v != before.get(k, 0)} == {}
