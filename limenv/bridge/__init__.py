"""Elevated bridge: configuration, girder section, 3-D frame FE and modal model.

Entry points: ``build_bridge(BridgeConfig())`` for the paper's three-span bridge
and ``uniform_beam_bridge(length, EI, mass_per_length, ...)`` for an isolated
simply supported span; both return a ``BridgeModel``. Your own bridge (docs/BRIDGES.md): a bridge
file, ``load_bridge(path)`` (a ``BridgeConfig``); imported modes, ``load_modes(path)`` or
``modal_bridge(...)`` (a ``ModalBridge``, whose ``build()`` gives the ``BridgeModel``); a
long viaduct, ``BridgeConfig(modal_basis='span', ...)`` (``limenv.bridge.viaduct``: per-span
modal groups integrated in a window that follows the train).
"""

from limenv.bridge.config import BoxSectionConfig, BridgeConfig, PierConfig
from limenv.bridge.files import PAPER_BRIDGE_FILE, BridgeFileError, load_bridge
from limenv.bridge.modal import ModalBridge, modal_bridge
from limenv.bridge.modal_files import load_modes, write_modes
from limenv.bridge.model import (
    BridgeModel,
    TrackShapeTable,
    build_bridge,
    calibrate,
    uniform_beam_bridge,
    with_calibration,
)
from limenv.bridge.opensees import from_opensees
from limenv.bridge.section import SectionProperties, box_girder_properties

__all__ = [
    "PAPER_BRIDGE_FILE",
    "BoxSectionConfig",
    "BridgeFileError",
    "BridgeConfig",
    "BridgeModel",
    "ModalBridge",
    "PierConfig",
    "SectionProperties",
    "TrackShapeTable",
    "box_girder_properties",
    "build_bridge",
    "calibrate",
    "from_opensees",
    "load_bridge",
    "load_modes",
    "modal_bridge",
    "uniform_beam_bridge",
    "with_calibration",
    "write_modes",
]
