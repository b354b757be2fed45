"""Calls of compiled (numba) functions without the dispatcher's per-call type resolution.

A dispatcher call works out the numba type of every argument before it runs the compiled
code; for the solver's model, state and workspace (about a hundred arrays) that costs more
than 10 us, and a few us for the small per-step functions of the environment.
``FastCall(fn)`` resolves the types once, at its first call, and then calls the compiled
entry point directly, so a later argument of another type would be misread. Two guards
keep that from happening: the first call refuses any array (also inside a tuple or
NamedTuple argument) that is not C-contiguous and aligned, so every entry point is
compiled for C arrays; and every array that comes from outside the package is checked
where it enters (``require_array``: dtype, dimensions, C order), once, before it is kept
or passed on. Arrays the package allocates itself have their dtype and order fixed where
they are made.

Resolving the types is also where numba compiles a kernel that its disk cache lacks
(``cache=True``; about 1 min of CPU time for the solver and environment kernels, see
benchmarks/README.md; the wall time grows with the machine's load). The first time
that is about to happen in a process, ``FastCall`` says so once: through the ``limenv``
logger at INFO level where the application has configured logging, otherwise as a note on
stderr. Kernels loaded from a warm cache say nothing.
"""

from __future__ import annotations

import logging
import sys

import numba
import numpy as np

from limenv.numba_compat import in_disk_cache

logger = logging.getLogger("limenv")

COMPILE_NOTE = ("limenv: compiling the numba kernels, which are not in the cache yet "
                "(once: about 1 min of CPU time, so about 1 min on an idle machine; a machine "
                "busy with other work multiplies the wait, 2-4x at a load of 4 on 2 "
                "cores); later runs load them from the cache")
_compile_noted = False


def note_compilation(fn, sig: tuple) -> None:
    """Say once per process that a kernel is about to be compiled (not when cached)."""
    global _compile_noted
    if _compile_noted or tuple(sig) in fn.overloads or in_disk_cache(fn, sig):
        return
    _compile_noted = True
    if logger.hasHandlers():
        logger.info(COMPILE_NOTE)
    else:
        print(COMPILE_NOTE, file=sys.stderr, flush=True)


def require_array(name: str, a, dtype, ndim: int) -> np.ndarray:
    """``a`` itself if it is a C-contiguous, aligned numpy array of ``dtype`` with ``ndim``
    dimensions (what a compiled call reads); TypeError naming ``name`` otherwise."""
    if type(a) is np.ndarray and a.ndim == ndim and a.dtype == dtype:
        flags = a.flags
        if flags.c_contiguous and flags.aligned:
            return a
    dtype = np.dtype(dtype)
    if not isinstance(a, np.ndarray):
        got = type(a).__name__
    else:
        got = (f"{a.dtype} array with {a.ndim} dimensions"
               f"{'' if a.flags.c_contiguous else ', not C-contiguous'}"
               f"{'' if a.flags.aligned else ', not aligned'}")
    raise TypeError(f"{name} must be a C-contiguous {dtype} array with {ndim} dimensions "
                    f"(np.ascontiguousarray(x, dtype=np.{dtype})), got {got}")


def _check_layout(value, where: str) -> None:
    """TypeError for an array in ``value`` (recursively in tuples) that is not C-contiguous
    and aligned."""
    if isinstance(value, np.ndarray):
        if not (value.flags.c_contiguous and value.flags.aligned):
            raise TypeError(f"{where} must be a C-contiguous, aligned array (a compiled call "
                            f"reads it by its first call's layout), got strides "
                            f"{value.strides} for shape {value.shape}")
    elif isinstance(value, tuple):
        fields = getattr(value, "_fields", None) or range(len(value))
        for name, item in zip(fields, value, strict=True):
            _check_layout(item, f"{where}.{name}" if isinstance(name, str) else f"{where}[{name}]")


class FastCall:
    """``fn(*args)`` through the entry point compiled for the first call's argument types
    (which must be C-contiguous arrays, numbers and tuples of them; see the module
    docstring)."""

    __slots__ = ("fn", "entry", "signature")

    def __init__(self, fn):
        self.fn = fn
        self.entry = None
        self.signature = None

    def __call__(self, *args):
        entry = self.entry
        if entry is None:
            for i, a in enumerate(args):
                _check_layout(a, f"argument {i} of {self.fn.__name__}")
            sig = tuple(numba.typeof(a) for a in args)
            note_compilation(self.fn, sig)
            entry = self.fn.compile(sig)
            self.entry, self.signature = entry, sig
        return entry(*args)

    def __reduce__(self):  # the entry point is found again after unpickling
        return FastCall, (self.fn,)
