"""Everything of the package that reaches into numba beyond its documented API, in one place.

The solver's speed rests on three such pieces: array views without reference counting
(``borrow``, an LLVM intrinsic), a look-up of numba's disk-cache index (to say whether a
kernel is about to be compiled) and cache locators of the package's own (to invalidate the
cache when any compiled source changes). numba can change each of them in any release, so
the versions they were tested with are stated here (``TESTED_NUMBA``, the same range as
``pyproject.toml``'s pin), and importing the package with another numba fails at once with
a message that says so, instead of running silently wrong or slow
(``LIMENV_UNTESTED_NUMBA=1`` lets it run anyway, at the user's risk).
"""

from __future__ import annotations

import os

import numba
from llvmlite import ir
from numba import types
from numba.core import caching
from numba.extending import intrinsic, overload

# numba minor releases the package is tested with (inclusive range), as (major, minor)
TESTED_NUMBA = ((0, 68), (0, 68))
UNTESTED_ENV = "LIMENV_UNTESTED_NUMBA"


def numba_version_tuple(version: str) -> tuple[int, int]:
    """(major, minor) of a numba version string such as '0.68.1' or '0.69.0rc1'."""
    parts = version.split(".")
    try:
        return int(parts[0]), int("".join(ch for ch in parts[1] if ch.isdigit()) or "0")
    except (IndexError, ValueError):
        raise RuntimeError(f"cannot read the numba version {version!r}") from None


def check_numba_version(version: str = numba.__version__, environ=os.environ) -> None:
    """RuntimeError unless ``version`` lies in ``TESTED_NUMBA`` (or the override is set)."""
    lo, hi = TESTED_NUMBA
    if lo <= numba_version_tuple(version) <= hi:
        return
    if environ.get(UNTESTED_ENV) == "1":
        return
    raise RuntimeError(
        f"limenv is tested with numba {lo[0]}.{lo[1]} to {hi[0]}.{hi[1]}, found {version}: "
        f"its compiled solver uses numba internals that change between releases. Install a "
        f"tested numba (pip install 'numba>={lo[0]}.{lo[1]},<{hi[0]}.{hi[1] + 1}') or set "
        f"{UNTESTED_ENV}=1 to run anyway")


# -- array views without reference counting ------------------------------------------------

@intrinsic
def borrow(typingctx, a):
    """``a`` (a numba array) without its memory owner (``meminfo``) and Python parent.

    numba counts a reference each time a variable takes an array, also where an inlined
    stage takes its arguments; in the step's loops that is some hundred atomic increments
    and decrements per physics step. A borrowed view has a null owner, for which numba's
    reference counting is a no-op that LLVM folds away. It is valid while ``a`` itself is
    alive, which the solver guarantees by borrowing only from its own arguments, for the
    duration of the call."""
    if not isinstance(a, types.Array):
        return None

    def codegen(context, builder, signature, args):
        value = args[0]
        for field in (0, 1):  # meminfo, parent
            value = builder.insert_value(value, ir.Constant(value.type.elements[field], None),
                                         field)
        return value

    return a(a), codegen


def row_view(tup, b):
    """The named tuple ``tup`` with every array field replaced by the borrowed view of its
    entry ``b`` along the leading axis (scalar fields as they are); compiled code only.

    Write into a field of the view through a name of its own (``q = view.q; q[i] = x``, or
    by passing ``view.q`` to a function): with numba 0.68 a write ``view.q[i] = x`` inside an
    inlined function does not reach the array (``tests/test_numba_compat.py``)."""
    raise NotImplementedError("row_view is for compiled code")


def borrowed(tup):
    """The named tuple ``tup`` with every array field borrowed; compiled code only."""
    raise NotImplementedError("borrowed is for compiled code")


def _field_code(tup, index: bool) -> str:
    parts = []
    for name, typ in zip(tup.fields, tup.types, strict=True):
        if isinstance(typ, types.Array):
            parts.append(f"borrow(tup.{name})[b]" if index else f"borrow(tup.{name})")
        elif isinstance(typ, types.BaseNamedTuple):  # a component's tuple: the same, nested
            parts.append(f"row_view(tup.{name}, b)" if index else f"borrowed(tup.{name})")
        else:
            parts.append(f"tup.{name}")
    return ", ".join(parts) + ("," if len(parts) == 1 else "")


def _named_tuple_impl(tup, index: bool):
    if not isinstance(tup, types.BaseNamedTuple):
        return None
    args = "tup, b" if index else "tup"
    if not tup.fields:
        src = f"def impl({args}):\n    return cls()\n"
    else:
        src = f"def impl({args}):\n    return cls({_field_code(tup, index)})\n"
    scope = {"cls": tup.instance_class, "borrow": borrow, "row_view": row_view,
             "borrowed": borrowed}
    exec(src, scope)  # noqa: S102 - the field names come from the named tuple's type
    return scope["impl"]


@overload(row_view, inline="always")
def _row_view(tup, b):
    return _named_tuple_impl(tup, index=True)


@overload(borrowed, inline="always")
def _borrowed(tup):
    return _named_tuple_impl(tup, index=False)


def is_named(typ, cls) -> bool:
    """Whether the numba type ``typ`` is the named tuple class ``cls`` (for the overloads
    that dispatch on a component's parameter type)."""
    return isinstance(typ, types.BaseNamedTuple) and typ.instance_class is cls


# -- the disk cache ------------------------------------------------------------------------

def in_disk_cache(fn, sig: tuple) -> bool | None:
    """Whether numba's disk cache holds the dispatcher ``fn`` compiled for ``sig`` (None:
    cannot tell). Looks the key up in the cache index, as ``Dispatcher.compile`` does
    before loading; any failure means "cannot tell"."""
    try:
        cache = fn._cache
        key = cache._index_key(sig, fn.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except Exception:
        return None


UserProvidedCacheLocator = caching.UserProvidedCacheLocator
InTreeCacheLocator = caching.InTreeCacheLocator


def install_cache_locators(*classes) -> None:
    """Put the locator ``classes`` ahead of numba's own (idempotent)."""
    impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl  # renamed in numba 0.61
    registered = impl._locator_classes
    for cls in reversed(classes):
        if cls not in registered:
            registered.insert(0, cls)
