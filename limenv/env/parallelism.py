"""Serial or multi-core stepping of a vector environment's passages (``parallel="auto"``).

The multi-core step (numba ``prange`` over the passages, ``limenv.sim.kernel.
step_batch_parallel`` between two compiled halves of the environment step) pays a thread
start-up and join every control step, and it is a kernel of its own (compiled on top of the
single environment's). On the 2-core machine of benchmarks/README.md it was slower than the
serial step at every batch size measured, and far slower on a machine busy with other work,
where a step waits for the descheduled thread (``LimBridgeVectorEnv(1)``: 73 steps/s
against 1,633 serial; 2 envs: 415-550 against 2,317-3,088; 8 envs: 1,626-1,956 against
3,366-3,519; 32 and 64 envs: see benchmarks/README.md). So ``"auto"`` (the default)
steps serially unless the process may use at least ``MIN_CORES`` cores and every thread
gets at least ``MIN_CAR_PASSAGES_PER_THREAD`` car-passages (``num_envs * n_cars``) and at
least ``MIN_PASSAGES_PER_THREAD`` passages. Those thresholds hold where the serial step is
measured slower; on machines with more cores they are a conservative estimate (pass
``parallel=True`` to force the multi-core step, ``False`` for the serial one). The serial
vector env runs the very kernels of the single environment (same functions, same argument
types), so it loads their cached machine code and compiles nothing of its own.
"""

from __future__ import annotations

import importlib
import os

import numpy as np

MIN_CORES = 4  # a 2-core machine never gained (benchmarks/README.md)
MIN_PASSAGES_PER_THREAD = 2  # one passage per thread is all launch cost
MIN_CAR_PASSAGES_PER_THREAD = 4  # work per thread per control step to amortise the launch
PARALLEL_CHOICES = (True, False, "auto")


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity), at most numba's thread count."""
    try:
        n = len(os.sched_getaffinity(0))
    except AttributeError:  # no affinity on this platform
        n = os.cpu_count() or 1
    # numba is imported already (limenv imports it first); looked up, not imported here, so
    # that this module is no compiled source of the package (limenv.kernel_cache)
    threads = importlib.import_module("numba").config.NUMBA_NUM_THREADS
    return max(1, min(n, int(threads)))


def choose_parallel(parallel, num_envs: int, n_cars: int, cores: int | None = None) -> bool:
    """Whether ``num_envs`` passages of ``n_cars`` cars step on several cores: ``parallel``
    itself if it is True or False, the rule of the module docstring for ``"auto"`` (on
    ``cores``, default ``usable_cores()``)."""
    if isinstance(parallel, bool | np.bool_):
        return bool(parallel)
    if not isinstance(parallel, str) or parallel != "auto":
        raise ValueError(f"parallel must be True, False or 'auto', got {parallel!r}")
    threads = usable_cores() if cores is None else int(cores)
    if threads < MIN_CORES:
        return False
    return (num_envs >= MIN_PASSAGES_PER_THREAD * threads
            and num_envs * n_cars >= MIN_CAR_PASSAGES_PER_THREAD * threads)
