"""Elevated bridge: configuration, girder section, 3-D frame FE and modal model.

Entry points: ``build_bridge(BridgeConfig())`` for the paper's three-span bridge
and ``uniform_beam_bridge(length, EI, mass_per_length, ...)`` for an isolated
simply supported span; both return a ``BridgeModel``.
"""

from limenv.bridge.config import BoxSectionConfig, BridgeConfig, PierConfig
from limenv.bridge.model import (
    BridgeModel,
    TrackShapeTable,
    build_bridge,
    calibrate,
    uniform_beam_bridge,
    with_calibration,
)
from limenv.bridge.section import SectionProperties, box_girder_properties

__all__ = [
    "BoxSectionConfig",
    "BridgeConfig",
    "BridgeModel",
    "PierConfig",
    "SectionProperties",
    "TrackShapeTable",
    "box_girder_properties",
    "build_bridge",
    "calibrate",
    "uniform_beam_bridge",
    "with_calibration",
]
