"""Calls of compiled (numba) functions without the dispatcher's per-call type resolution.

A dispatcher call works out the numba type of every argument before it runs the compiled
code; for the solver's model, state and workspace (about a hundred arrays) that costs more
than 10 us, and a few us for the small per-step functions of the environment.
``FastCall(fn)`` resolves the types once, at its first call, and then calls the compiled
entry point directly. Use it only where the argument types never change (arrays this
package allocates: fixed dtype, dimensions and C order).
"""

from __future__ import annotations

import numba


class FastCall:
    """``fn(*args)`` through the entry point compiled for the first call's argument types."""

    __slots__ = ("fn", "entry")

    def __init__(self, fn):
        self.fn = fn
        self.entry = None

    def __call__(self, *args):
        entry = self.entry
        if entry is None:
            entry = self.entry = self.fn.compile(tuple(numba.typeof(a) for a in args))
        return entry(*args)

    def __reduce__(self):  # the entry point is found again after unpickling
        return FastCall, (self.fn,)
