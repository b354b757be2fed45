"""Entries of the disk caches (``limenv.bridge.cache``, ``limenv.vehicle.geometry_cache``):
one ``.npz`` file per entry holding its key and its arrays (no pickles), written atomically.

The root is ``$LIMENV_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/limenv``, else
``~/.cache/limenv``; each cache keeps its entries in a folder of its own there and has a
switch of its own (an environment variable; ``0``, ``off``, ``no`` or ``false`` turns it off).
Writers write a temporary file in the same folder and rename it over the entry
(``os.replace``), so concurrent workers never see a partial entry; an entry that cannot be
read, or whose stored key differs, is ignored (and written again by its cache).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

ENV_DIR = "LIMENV_CACHE_DIR"
_OFF = ("0", "off", "no", "false")


def switched_on(switch: str) -> bool:
    """Whether the cache of the environment variable ``switch`` is on (the default)."""
    return os.environ.get(switch, "1").strip().lower() not in _OFF


def cache_root() -> Path:
    """The folder that holds every cache's folder (see the module docstring)."""
    root = os.environ.get(ENV_DIR)
    if root:
        return Path(root).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return base / "limenv"


def _pack(arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Arrays as stored: a Fortran-ordered 2-D array transposed (restored by ``_unpack``,
    with its strides: later products then take the same BLAS path)."""
    out = {}
    for name, a in arrays.items():
        if a.ndim == 2 and a.flags.f_contiguous and not a.flags.c_contiguous:
            out[f"F:{name}"] = np.ascontiguousarray(a.T)
        else:
            out[f"C:{name}"] = np.array(a, order="C")
    return out


def _unpack(stored) -> dict[str, np.ndarray]:
    out = {}
    for field in stored.files:
        order, _, name = field.partition(":")
        if order == "F":
            out[name] = np.array(stored[field]).T
        elif order == "C":
            out[name] = np.array(stored[field])
    return out


def read_entry(path: Path, key: str, names: tuple[str, ...]) -> dict[str, np.ndarray] | None:
    """The arrays of the entry at ``path``; None if it is missing, unreadable, of another
    key or lacks one of ``names``."""
    try:
        with np.load(path, allow_pickle=False) as stored:
            if "key" not in stored.files or str(stored["key"]) != key:
                return None
            arrays = _unpack(stored)
    except Exception:  # missing, partial, corrupt: rebuild (and rewrite)
        return None
    if any(n not in arrays for n in names):
        return None
    return arrays


def write_entry(path: Path, key: str, arrays: dict[str, np.ndarray],
                on_error: Callable[[Path, OSError], None]) -> None:
    """Write the entry atomically (temporary file in the folder, then ``os.replace``);
    ``on_error(folder, exc)`` when the folder cannot be written (the entry is then not
    kept)."""
    folder = path.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        on_error(folder, exc)
        return
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(f, key=np.array(key), **_pack(arrays))
        os.replace(tmp, path)
    except OSError as exc:
        on_error(folder, exc)
        with contextlib.suppress(OSError):
            os.unlink(tmp)
