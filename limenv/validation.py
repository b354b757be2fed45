"""Input checks shared by every configuration object.

Each check raises ``ValueError`` naming the parameter and the accepted range, so
that a bad scenario fails before any work is done; a value of the wrong type (a string
where a number belongs, a number where a name belongs) raises ``ArgumentTypeError``,
which is both a ``TypeError`` and a ``ValueError``. Numbers may be of any real type:
Python's ``int``, ``float``, ``fractions.Fraction``, ``decimal.Decimal``, numpy's
integer and floating scalars and 0-d arrays of them; ``bool`` is not a number here.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from decimal import Decimal
from pathlib import Path

import numpy as np


class ArgumentTypeError(TypeError, ValueError):
    """A parameter of the wrong type. A ``TypeError``, and a ``ValueError`` as well so that
    callers that report configuration errors (``except ValueError``) report it too."""


def _real(value):
    """``value`` as a real number (a 0-d numpy array as its scalar), or None for
    anything else: bools, strings, complex numbers, sequences, None."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value[()]
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real | Decimal):
        return None
    return value


def _finite(name: str, value: float) -> float:
    x = _real(value)
    if x is None:
        raise ArgumentTypeError(f"{name} must be a real number, got {value!r}")
    try:
        v = float(x)
    except OverflowError:  # an int beyond the float range
        v = math.inf if x > 0 else -math.inf
    except ValueError:  # Decimal('sNaN')
        v = math.nan
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def positive(name: str, value: float) -> float:
    """``value > 0``."""
    v = _finite(name, value)
    if v <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return v


def non_negative(name: str, value: float) -> float:
    """``value >= 0``."""
    v = _finite(name, value)
    if v < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return v


def in_range(name: str, value: float, lo: float, hi: float, *, lo_open: bool = False,
             hi_open: bool = False) -> float:
    """``lo <= value <= hi`` (or open at either end)."""
    v = _finite(name, value)
    bad_lo = v <= lo if lo_open else v < lo
    bad_hi = v >= hi if hi_open else v > hi
    if bad_lo or bad_hi:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        raise ValueError(f"{name} must be in {left}{lo}, {hi}{right}, got {value!r}")
    return v


def integer(name: str, value: int, lo: int, hi: int | None = None) -> int:
    """Integer with ``lo <= value (<= hi)``; a real number with an integer value (2.0)
    counts, bools do not."""
    x = _real(value)
    if x is None:
        raise ArgumentTypeError(f"{name} must be an integer, got {value!r}")
    if isinstance(x, numbers.Integral):
        v = int(x)
    else:
        f = _finite(name, x)
        if not f.is_integer():
            raise ValueError(f"{name} must be an integer, got {value!r}")
        v = int(f)
    if v < lo or (hi is not None and v > hi):
        rng = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise ValueError(f"{name} must be an integer {rng}, got {value!r}")
    return v


def one_of(name: str, value: str, choices: Iterable[str]) -> str:
    """``value`` is one of ``choices`` (a string where the choices are strings)."""
    choices = tuple(choices)
    listed = ", ".join(map(repr, choices))
    if all(isinstance(c, str) for c in choices) and not isinstance(value, str):
        raise ArgumentTypeError(f"{name} must be one of {listed}; got {value!r}")
    if value not in choices:
        raise ValueError(f"{name} must be one of {listed}; got {value!r}")
    return value


def pair(name: str, value, what: str) -> tuple:
    """Two entries ``(a, b)`` from a tuple, list or 1-d array of length 2; ``what``
    describes them for the error message (``"(low, high) speeds in km/h"``)."""
    if isinstance(value, np.ndarray):
        if value.ndim != 1:
            raise ValueError(f"{name} must be {what}, got {value!r}")
        value = value.tolist()
    if not isinstance(value, tuple | list):
        raise ArgumentTypeError(f"{name} must be {what}, got {value!r}")
    if len(value) != 2:
        raise ValueError(f"{name} must be {what}, got {value!r}")
    return value[0], value[1]


def file_version(path, what: str) -> tuple[str, int, int]:
    """(path, modification time [ns], size) of the file at ``path``: the key under which a
    loader caches what it read, so that a changed file is read again. ValueError naming
    ``what`` (e.g. 'profile') when the file cannot be read."""
    p = Path(path)
    try:
        st = p.stat()
    except OSError as exc:
        raise ValueError(f"cannot read {what} {str(p)!r}: {exc.strerror}") from None
    return str(p), st.st_mtime_ns, st.st_size
