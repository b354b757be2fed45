"""``limenv.bridge.from_opensees``: the paper's bridge built in OpenSeesPy (elastic
beam-column girders and piers with the frame model's section properties) has the native
model's first vertical and lateral frequencies within 1 % and gives the native passage's
deck displacement within 2 %. Skipped without OpenSeesPy (``pip install
'limenv[opensees]'``)."""

from __future__ import annotations

import ctypes
import importlib.util
from pathlib import Path

import numpy as np
import pytest
from opensees_paper import build_paper_bridge

from limenv.bridge import BridgeConfig, build_bridge
from limenv.bridge.model import _girder_beam
from limenv.bridge.section import box_girder_properties
from limenv.sim import Scenario, Simulator


def _opensees():
    """openseespy.opensees, or None. The Linux wheel ships libblas.so.3 beside its module
    without an rpath to it; where the system has none, the wheel's own copy is loaded
    first."""
    spec = importlib.util.find_spec("openseespylinux")
    if spec is None:
        return None
    try:
        import openseespy.opensees as ops
    except RuntimeError:
        blas = Path(spec.origin).parent / "lib" / "libblas.so.3"
        if not blas.exists():
            return None
        ctypes.CDLL(str(blas), mode=ctypes.RTLD_GLOBAL)
        try:
            import openseespy.opensees as ops
        except RuntimeError:
            return None
    return ops


ops = _opensees()
pytestmark = pytest.mark.skipif(ops is None, reason="OpenSeesPy is not installed")
CFG = BridgeConfig(n_modes=8)
SHORT = {"n_cars": 1, "run_in": 5.0, "run_out": 5.0}


def opensees_bridge(n_modes: int, **kw):
    from limenv.bridge import from_opensees

    native = build_bridge(CFG)
    spans = build_paper_bridge(ops, CFG, native)
    return from_opensees(spans, track_eccentricity=CFG.track_eccentricity,
                         rail_height=CFG.rail_height, n_modes=n_modes,
                         damping_ratio=CFG.damping_ratio, **kw)


def test_first_vertical_and_lateral_frequencies_within_one_percent():
    native = build_bridge(replace_modes(12))
    g = _girder_beam(CFG, box_girder_properties(CFG.section),
                     native.calibration["girder_elastic_modulus_Pa"])
    mb = opensees_bridge(12, mass_per_length=g.mass, polar_inertia=g.polar_inertia,
                         mass_offset_z=g.mass_offset_z)
    for label, target in (("vertical", 3.16), ("lateral", 3.05)):
        f_native = native.frequencies_hz[list(native.mode_labels).index(label)]
        f_ops = mb.frequencies_hz[list(mb.labels).index(label)]
        assert f_native == pytest.approx(target, rel=1e-6)
        assert f_ops == pytest.approx(f_native, rel=0.01), label
    # OpenSees' eigenvectors with modalProperties' generalized masses pass the deck check
    assert np.all(mb.deck_mass_share <= 1.0 + 1e-9)
    assert mb.deck_mass_share[list(mb.labels).index("vertical")] > 0.99


def replace_modes(n: int) -> BridgeConfig:
    from dataclasses import replace

    return replace(CFG, n_modes=n)


def test_paper_passage_deck_displacement_within_two_percent():
    reference = Simulator(Scenario(bridge=CFG, **SHORT)).run(seed=1)
    run = Simulator(Scenario(bridge=opensees_bridge(8), **SHORT)).run(seed=1)
    key = "deck_vertical_displacement_mm"
    assert run.paper_maxima()[key] == pytest.approx(reference.paper_maxima()[key], rel=0.02)
    # the vertical deck displacement at every midspan and step (lumped masses: 0.3 % lower
    # frequencies than the consistent masses of the frame model)
    a, b = (r.signals["deck_disp"][..., 1] for r in (reference, run))
    assert np.abs(a - b).max() <= 0.02 * np.abs(a).max()


def test_missing_opensees_is_a_clear_import_error(monkeypatch):
    import builtins

    from limenv.bridge.opensees import _ops

    real = builtins.__import__

    def no_opensees(name, *args, **kwargs):
        if name.startswith("openseespy"):
            raise ImportError("No module named 'openseespy'")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_opensees)
    with pytest.raises(ImportError, match=r"pip install 'limenv\[opensees\]'"):
        _ops(None)
