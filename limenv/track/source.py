"""What a scenario's ``irregularity`` may be: a spectrum name or a measured profile.

A measured profile is given as a ``MeasuredProfile`` or as the path of a profile CSV
(``limenv.track.profile``); paths are read once per file version (path, size and
modification time), so that a reset naming the same file does not parse it again.
"""

from __future__ import annotations

import os
from functools import lru_cache

from limenv.track.profile import MeasuredProfile, load_profile_csv
from limenv.track.spectra import SPECTRUM_NAMES
from limenv.validation import ArgumentTypeError, file_version


@lru_cache(maxsize=16)
def _load(path: str, mtime_ns: int, size: int) -> MeasuredProfile:
    return load_profile_csv(path)


def load_profile_cached(path) -> MeasuredProfile:
    """``load_profile_csv(path)``, read again only when the file changed."""
    return _load(*file_version(path, "profile"))


def looks_like_path(value: str) -> bool:
    """A string names a profile file (not a spectrum) when it ends in .csv or holds a
    path separator."""
    return value.lower().endswith(".csv") or os.sep in value or "/" in value


def _load_named(name: str, path) -> MeasuredProfile:
    try:
        return load_profile_cached(path)
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None


def resolve_irregularity(name: str, value):
    """A spectrum name (returned as is) or a measured profile (returned loaded).

    ``value`` is a spectrum name of ``SPECTRUM_NAMES``, a ``MeasuredProfile``, an
    ``os.PathLike`` or a string path of a profile CSV. Raises ValueError (unknown name,
    unreadable or malformed file) or ``ArgumentTypeError`` (a TypeError and ValueError: another
    type), naming ``name``.
    """
    if isinstance(value, MeasuredProfile):
        return value
    if isinstance(value, os.PathLike):
        return _load_named(name, value)
    if not isinstance(value, str):
        raise ArgumentTypeError(f"{name} must be a spectrum name, a profile CSV path or a "
                                f"MeasuredProfile, got {type(value).__name__} {value!r}")
    if value in SPECTRUM_NAMES:
        return value
    if looks_like_path(value):
        return _load_named(name, value)
    names = ", ".join(map(repr, dict.fromkeys(SPECTRUM_NAMES)))
    raise ValueError(f"{name} must be one of {names} or the path of a profile CSV (*.csv); "
                     f"got {value!r}")
