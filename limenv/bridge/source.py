"""What a scenario's ``bridge`` may be: a ``BridgeConfig`` or the path of a bridge file.

A path (``str`` or ``os.PathLike``), or the name of a shipped bridge file (``'paper'``), is
read with ``limenv.bridge.files.load_bridge`` (once per file version), so the scenario
then holds the ``BridgeConfig`` the file describes.
"""

from __future__ import annotations

import os

from limenv.bridge.config import BridgeConfig
from limenv.validation import ArgumentTypeError


def resolve_bridge(name: str, value):
    """``value`` as the bridge a scenario holds: a ``BridgeConfig`` as is, a bridge file
    (path or shipped name) loaded. Raises ValueError for a bad file (one line
    ``FILE:LINE: FIELD ...``) and ``ArgumentTypeError`` for another type, naming ``name``."""
    if isinstance(value, BridgeConfig):
        return value
    if isinstance(value, str | os.PathLike):
        from limenv.bridge.files import BridgeFileError, load_bridge

        try:
            return load_bridge(value)
        except BridgeFileError:
            raise
        except ValueError as exc:  # unreadable: name the parameter
            raise ValueError(f"{name}: {exc}") from None
    raise ArgumentTypeError(f"{name} must be a BridgeConfig or the path of a bridge file "
                            f"(YAML), got {type(value).__name__}")
