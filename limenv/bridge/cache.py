"""Disk cache of the bridge's calibration and eigenpairs, shared by every process.

Building the paper's bridge costs about 26 dense eigenproblems, 94 % of them in the
calibration of the girder modulus and pier width to the target frequencies (0.4 s with one
BLAS thread on a quiet machine, several seconds on a loaded one). ``build_bridge`` keeps
what those solves give here, and rebuilds the rest of the model (assembly, track tables:
about 25 ms) with the same code on every call, so a model from the cache is the model a
fresh build gives, array for array and bit for bit:

- ``calibration``: girder E and pier width, keyed on the calibration's configuration
  (``repr`` of the ``BridgeConfig`` with the fields that do not change the frequencies
  neutralised, as ``calibrate`` does);
- ``modes``: the lowest eigenvalues and mass-normalized eigenvectors of ``K phi = w^2 M
  phi``, keyed on the bytes of K and M themselves and the number of modes.

Every key also holds a stamp of the code: the bridge package's sources, the numpy and
scipy versions and this cache's format, so a change of any of them misses the old entries
(which stay on disk until removed: the folder may be deleted at any time).

Where: ``$LIMENV_CACHE_DIR/bridge`` if that is set, else ``$XDG_CACHE_HOME/limenv/bridge``,
else ``~/.cache/limenv/bridge``. ``LIMENV_BRIDGE_CACHE=0`` (or ``off``, ``no``, ``false``)
switches the cache off (every build solves again). Each entry is one ``.npz`` file (no
pickles). Writers write a temporary file in the same folder and rename it over the entry
(``os.replace``, atomic), so concurrent workers never see a partial entry; an entry that
cannot be read, or whose stored key differs, is ignored and written again. A folder that
cannot be written is reported once (a warning through the ``limenv`` logger) and the build
goes on without the cache.
"""

from __future__ import annotations

import functools
import hashlib
import logging
from collections.abc import Callable
from pathlib import Path

import numpy as np

from limenv.disk_cache import ENV_DIR, cache_root, read_entry, switched_on, write_entry

FORMAT = "1"
ENV_SWITCH = "LIMENV_BRIDGE_CACHE"
_SOURCES = ("__init__.py", "cache.py", "config.py", "curved.py", "fem.py", "model.py",
            "plan.py", "section.py")

logger = logging.getLogger("limenv")
_warned: set[str] = set()


def enabled() -> bool:
    """Whether builds read and write the disk cache (``LIMENV_BRIDGE_CACHE``)."""
    return switched_on(ENV_SWITCH)


def cache_dir() -> Path:
    """The folder of the bridge entries (see the module docstring)."""
    return cache_root() / "bridge"


def source_stamp(root: Path) -> str:
    """SHA-256 over the bridge sources in ``root``, numpy's and scipy's versions and the
    cache format."""
    import scipy

    h = hashlib.sha256(f"format {FORMAT}\0numpy {np.__version__}\0scipy {scipy.__version__}\0"
                       .encode())
    for name in _SOURCES:
        h.update(name.encode() + b"\0" + (Path(root) / name).read_bytes() + b"\0")
    return h.hexdigest()


@functools.cache
def code_stamp() -> str:
    """``source_stamp`` of this package's bridge sources (computed once per process)."""
    return source_stamp(Path(__file__).resolve().parent)


def entry_key(kind: str, *parts: bytes | str) -> str:
    """The key of an entry of ``kind`` described by ``parts`` (hex SHA-256, code stamp
    included)."""
    h = hashlib.sha256(f"{kind}\0{code_stamp()}\0".encode())
    for p in parts:
        p = p.encode() if isinstance(p, str) else bytes(p)
        h.update(len(p).to_bytes(8, "little") + p)
    return h.hexdigest()


def _warn_once(folder: Path, exc: OSError) -> None:
    if str(folder) in _warned:
        return
    _warned.add(str(folder))
    logger.warning("limenv: the bridge cache folder %s cannot be written (%s); building "
                   "without it (set %s to another folder, or %s=0)", folder, exc, ENV_DIR,
                   ENV_SWITCH)


def load_or_compute(kind: str, key: str, names: tuple[str, ...],
                    compute: Callable[[], dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """The arrays ``names`` of the entry ``key`` of ``kind``: read from the cache, or
    ``compute()``d and written (with the cache off: computed)."""
    if not enabled():
        return compute()
    path = cache_dir() / f"{kind}-{key[:32]}.npz"
    arrays = read_entry(path, key, names)
    if arrays is None:
        arrays = compute()
        write_entry(path, key, arrays, _warn_once)
    return arrays
