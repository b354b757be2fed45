"""Disk cache of the creep contact's geometry tables (``limenv.vehicle.wheel_profile``).

Tabulating the contact functions costs a dense search over the tread for every point of
the table and Newton steps on the roll (about 0.6 s for the default 301 points), once per
process and wheel-rail pair. The table is kept on disk, keyed on everything it depends on:
the wheel and rail profiles and the tabulation's arguments (their ``repr``: every field is
a float, a string or a tuple of floats, written exactly), a stamp of the module that
computes it, of this one and of numpy's version; a table from the cache is the fresh one
bit for bit.

Where: ``contact`` under the caches' root (``limenv.disk_cache``: ``$LIMENV_CACHE_DIR``,
else ``$XDG_CACHE_HOME/limenv``, else ``~/.cache/limenv``). ``LIMENV_CONTACT_CACHE=0`` (or
``off``, ``no``, ``false``) switches it off. A folder that cannot be written is reported
once (a warning through the ``limenv`` logger) and the table is computed every time.
"""

from __future__ import annotations

import functools
import hashlib
import logging
from pathlib import Path

import numpy as np

from limenv.disk_cache import ENV_DIR, cache_root, read_entry, switched_on, write_entry
from limenv.vehicle.wheel_profile import (
    ContactGeometry,
    RailProfile,
    WheelProfile,
    contact_geometry,
)

FORMAT = "1"
ENV_SWITCH = "LIMENV_CONTACT_CACHE"
_SOURCES = ("wheel_profile.py", "geometry_cache.py")
_NAMES = ("y", "table", "scalars")
_SCALARS = ("wheel_radius", "half_spacing", "contact_angle", "wheel_curvature",
            "rail_curvature")

logger = logging.getLogger("limenv")
_warned: set[str] = set()


def cache_dir() -> Path:
    """The folder of the contact-geometry entries."""
    return cache_root() / "contact"


@functools.cache
def code_stamp() -> str:
    """SHA-256 over the sources that compute a table, numpy's version and the format."""
    h = hashlib.sha256(f"format {FORMAT}\0numpy {np.__version__}\0".encode())
    here = Path(__file__).resolve().parent
    for name in _SOURCES:
        h.update(name.encode() + b"\0" + (here / name).read_bytes() + b"\0")
    return h.hexdigest()


def _warn_once(folder: Path, exc: OSError) -> None:
    if str(folder) in _warned:
        return
    _warned.add(str(folder))
    logger.warning("limenv: the contact-geometry cache folder %s cannot be written (%s); "
                   "computing without it (set %s to another folder, or %s=0)", folder, exc,
                   ENV_DIR, ENV_SWITCH)


def cached_contact_geometry(profile: WheelProfile, rail: RailProfile, wheel_radius: float,
                            half_spacing: float, y_max: float, n: int) -> ContactGeometry:
    """``contact_geometry(profile, rail, wheel_radius, half_spacing, y_max, n)``, read from
    the disk cache when an entry of the same arguments is there (else computed and
    written)."""
    if not switched_on(ENV_SWITCH):
        return contact_geometry(profile, rail, wheel_radius, half_spacing, y_max, n)
    args = repr((profile, rail, float(wheel_radius), float(half_spacing), float(y_max),
                 int(n)))
    key = hashlib.sha256(f"{code_stamp()}\0{args}".encode()).hexdigest()
    path = cache_dir() / f"geometry-{key[:32]}.npz"
    stored = read_entry(path, key, _NAMES)
    if stored is not None:
        return ContactGeometry(y=stored["y"], table=stored["table"],
                               **dict(zip(_SCALARS, (float(x) for x in stored["scalars"]), strict=True)))
    geometry = contact_geometry(profile, rail, wheel_radius, half_spacing, y_max, n)
    write_entry(path, key, {"y": geometry.y, "table": geometry.table,
                            "scalars": np.array([getattr(geometry, s) for s in _SCALARS])},
                _warn_once)
    return geometry
