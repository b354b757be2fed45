"""What a scenario's ``bridge`` may be: a ``BridgeConfig``, a ``ModalBridge`` (imported
modes), or the path of a bridge file or a modes file.

A path (``str`` or ``os.PathLike``) ending in .npz or .csv is a modes file
(``limenv.bridge.modal_files.load_modes``); any other path, or the name of a shipped
bridge file (``'paper'``), a bridge file (``limenv.bridge.files.load_bridge``). Files are
read once per file version, and the scenario then holds the config or the modes.
``bridge_model(bridge)`` is the ``BridgeModel`` the solver couples to.
"""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path

from limenv.bridge.config import BridgeConfig
from limenv.bridge.modal import ModalBridge
from limenv.validation import ArgumentTypeError, file_version


@lru_cache(maxsize=16)
def _load_modes(path: str, mtime_ns: int, size: int) -> ModalBridge:
    from limenv.bridge.modal_files import load_modes

    return load_modes(path)


def load_modes_cached(path) -> ModalBridge:
    """``load_modes(path)``, read again only when the file changed."""
    return _load_modes(*file_version(path, "modes file"))


def bridge_model(bridge):
    """The ``BridgeModel`` of a scenario's bridge: built from a ``BridgeConfig`` (cached,
    ``build_bridge``) or from a ``ModalBridge``'s modes."""
    if isinstance(bridge, ModalBridge):
        return bridge.build()
    from limenv.bridge.model import build_bridge

    return build_bridge(bridge)


def resolve_bridge(name: str, value):
    """``value`` as the bridge a scenario holds: a ``BridgeConfig`` or ``ModalBridge`` as
    is, a bridge file (path or shipped name) or modes file loaded. Raises ValueError for a bad file (one line
    ``FILE:LINE: FIELD ...``) and ``ArgumentTypeError`` for another type, naming ``name``."""
    if isinstance(value, BridgeConfig | ModalBridge):
        return value
    if isinstance(value, str | os.PathLike):
        from limenv.bridge.files import BridgeFileError, load_bridge

        try:
            if Path(value).suffix.lower() in (".npz", ".csv"):
                return load_modes_cached(value)
            return load_bridge(value)
        except BridgeFileError:
            raise
        except ValueError as exc:  # unreadable: name the parameter
            raise ValueError(f"{name}: {exc}") from None
    raise ArgumentTypeError(f"{name} must be a BridgeConfig, a ModalBridge or the path of a "
                            f"bridge file (YAML) or modes file (.npz, .csv), got "
                            f"{type(value).__name__}")
