"""Compile the package's numba kernels into the disk cache before a parallel test run.

On a cold cache most of the suite's time is numba compiling the coupled step: one
specialisation per wheel-rail contact of the solver's serial step, of the environment's
step, and of the multi-core step (rigid for the batch simulator, the environment's
contact for the vector env). Under pytest-xdist each worker would compile every kernel
that its own tests meet first, so the two workers compile the same kernels twice. Here the
kernels are compiled once, in ``len(PARTS)`` processes side by side (each part about the
same compile time), before the workers start; the workers then load them from the cache.

numba writes each cache file to a temporary file and renames it into place, so processes
that compile side by side into the same ``__pycache__`` are safe (numba's caching docs).

Each part runs a few steps of the smallest passages that take the kernels' argument types
(the types, not the sizes, select a specialisation); it checks nothing. Run as
``python tests/warm_kernels.py PART`` (``tests/conftest.py`` does it under xdist).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np

TINY = dict(n_cars=1, run_in=2.0, run_out=0.0, taper=2.0, speed_kmh=120.0)


def _bridge():
    from limenv.bridge import BridgeConfig

    return BridgeConfig(n_spans=1, n_modes=6, calibrate=False)


def solver_step(contact: str, parallel: bool = False) -> None:
    """The solver's batch step (``step_batch`` / ``step_batch_parallel``) on ``contact``."""
    from limenv.sim import BatchSimulator, Scenario

    sc = Scenario(contact=contact, bridge=_bridge(), **TINY)
    batch = BatchSimulator([sc, sc], parallel=parallel)
    for b in range(2):
        batch.reset(b, np.random.default_rng(b))
    batch.step(2)


def env_step(contact: str, parallel: bool = False) -> None:
    """The environment's compiled step on ``contact`` (serial, or the multi-core step
    between its two compiled halves)."""
    from limenv.env import LimBridgeVectorEnv

    env = LimBridgeVectorEnv(2, parallel=parallel, contact=contact, bridge=_bridge(), **TINY)
    env.reset(seed=0)
    env.step(np.zeros((2, *env.single_action_space.shape)))
    env.close()


def _env_contact() -> str:
    from limenv.env.config import CONTACT

    return CONTACT


# the kernels in two parts of about equal compile time; each contact's serial step
# and environment step stay in one part (the environment's step calls the solver's)
PARTS = (
    lambda: (solver_step("rigid"), env_step("rigid"), solver_step("rigid", parallel=True),
             solver_step("hertz"), env_step("hertz")),
    lambda: (solver_step("creep"), env_step("creep"), env_step(_env_contact(), parallel=True),
             solver_step("linear"), env_step("linear")),
)


def warm_all(python: str = sys.executable) -> tuple[float, list[str]]:
    """Run every part in its own process, side by side: the wall time [s] and the output of
    each part that failed (the tests then compile what it left and report the failure)."""
    t0 = time.perf_counter()
    here = os.path.abspath(__file__)
    procs = [subprocess.Popen([python, here, str(i)], stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True) for i in range(len(PARTS))]
    outputs = [p.communicate()[0] for p in procs]
    failed = [f"part {i} (exit {p.returncode}):\n{out}"
              for i, (p, out) in enumerate(zip(procs, outputs, strict=True)) if p.returncode]
    return time.perf_counter() - t0, failed

if __name__ == "__main__":
    PARTS[int(sys.argv[1])]()
