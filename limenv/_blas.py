"""One BLAS thread for the package's small dense problems (the bridge's eigenproblems).

A threaded OpenBLAS spends most of a 225 x 225 ``eigh`` waking and waiting for its
threads, and on a machine whose cores are busy with other work its threads fight for them:
the bridge's calibration (26 ``eigh`` calls) took 0.4 s with one thread and 7-12 s with
OpenBLAS's default of one thread per core on a loaded 2-core machine. The thread count also
changes the last bits of the eigenvectors, so one thread everywhere also makes the models
the same whatever ``OPENBLAS_NUM_THREADS`` says.

``single_threaded_blas()`` sets the calling thread's OpenBLAS thread count to 1 for the
duration of a ``with`` block and restores it afterwards, through OpenBLAS's
``openblas_set_num_threads_local`` (thread-local: other threads of the process, and BLAS
calls outside the block, keep their setting). It acts on every OpenBLAS library loaded in
the process (numpy's and scipy's wheels each bring their own), found in
``/proc/self/maps``. Where that cannot be done (another BLAS, another operating system)
it uses ``threadpoolctl`` if that is installed, and otherwise leaves the threads alone:
set ``OPENBLAS_NUM_THREADS=1`` (or ``OMP_NUM_THREADS=1``) there.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import os


@functools.cache
def _local_setters() -> tuple:
    """``openblas_set_num_threads_local`` of each OpenBLAS library loaded now (empty if
    none can be found)."""
    import numpy  # noqa: F401  (their libraries are loaded before they are looked for)
    import scipy.linalg  # noqa: F401

    try:
        with open(f"/proc/{os.getpid()}/maps", encoding="utf-8") as maps:
            names = {line.split()[-1] for line in maps if "/" in line}
    except OSError:
        return ()
    paths = sorted(p for p in names
                   if "openblas" in (b := os.path.basename(p).lower()) and ".so" in b)
    setters = []
    for path in paths:
        try:
            fn = ctypes.CDLL(path).openblas_set_num_threads_local
        except (OSError, AttributeError):
            continue
        fn.restype, fn.argtypes = ctypes.c_int, [ctypes.c_int]
        setters.append(fn)
    return tuple(setters)


def _threadpoolctl_limits():
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


@contextlib.contextmanager
def single_threaded_blas():
    """One BLAS thread in the calling thread within the block (see the module docstring)."""
    setters = _local_setters()
    if not setters:
        with _threadpoolctl_limits():
            yield
        return
    previous = [fn(1) for fn in setters]
    try:
        yield
    finally:
        for fn, n in zip(setters, previous, strict=True):
            fn(n)
