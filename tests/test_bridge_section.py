"""Thin-walled section properties against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from limenv.bridge import BoxSectionConfig, box_girder_properties
from limenv.bridge.section import ThinWalledSection, rectangle_properties, thin_walled_properties


def rectangular_box(b: float, h: float, t: float) -> ThinWalledSection:
    """Midline b x h box of uniform thickness, cut at the bottom centre."""
    cell = ((0.0, 0.0), (b / 2, 0.0), (b / 2, h), (-b / 2, h), (-b / 2, 0.0))
    return ThinWalledSection(cell=cell, cell_thickness=(t,) * 5)


def test_rectangular_box_closed_forms():
    b, h, t = 3.0, 1.5, 0.02
    p = thin_walled_properties(rectangular_box(b, h, t))
    assert p.area == pytest.approx(2 * (b + h) * t)
    # thin walls: flanges b t (h/2)^2 each plus webs t h^3 / 12, and the plates' own t^3 terms
    assert p.I_y == pytest.approx(2 * b * t * (h / 2) ** 2 + 2 * t * h**3 / 12 + 2 * b * t**3 / 12)
    assert p.I_z == pytest.approx(2 * h * t * (b / 2) ** 2 + 2 * t * b**3 / 12 + 2 * h * t**3 / 12)
    assert p.J == pytest.approx(2 * t * b**2 * h**2 / (b + h))  # Bredt, uniform t
    # double symmetry: shear centre = centroid
    assert p.shear_centre_z == pytest.approx(h / 2, abs=1e-12)
    assert p.centroid_z == pytest.approx(h / 2, abs=1e-12)


def test_thin_tube_torsion_and_bending():
    r, t, n = 1.0, 0.01, 720
    th = np.linspace(0.0, 2 * np.pi, n, endpoint=False) - np.pi / 2
    sec = ThinWalledSection(cell=tuple(zip(r * np.cos(th), r * np.sin(th), strict=True)),
                            cell_thickness=(t,) * n)
    p = thin_walled_properties(sec)
    assert p.J == pytest.approx(2 * np.pi * r**3 * t, rel=1e-4)
    assert p.I_y == pytest.approx(np.pi * r**3 * t, rel=1e-4)
    assert abs(p.shear_centre_z) < 1e-9


def test_shear_centre_tends_to_open_i_section():
    # box with vanishing webs: the flanges act alone, shear centre at h I_b / (I_t + I_b) below
    # the top flange (unequal-flange I-beam)
    h, bt, bb, t = 2.0, 3.0, 1.0, 0.1
    cell = ((0.0, 0.0), (bb / 2, 0.0), (bb / 2, h), (-bb / 2, h), (-bb / 2, 0.0))
    sec = ThinWalledSection(cell=cell, cell_thickness=(t, 1e-6, t, 1e-6, t),
                            branches=((2, bt / 2, h, t), (3, -bt / 2, h, t)))
    p = thin_walled_properties(sec)
    I_t, I_b = t * bt**3, t * bb**3
    assert p.shear_centre_z == pytest.approx(h - h * I_b / (I_t + I_b), rel=1e-4)


def test_paper_girder_reaches_the_inferred_mass():
    cfg = BoxSectionConfig()
    p = box_girder_properties(cfg)
    # docs/MODEL.md: about 5.1 m^2 of concrete, 21 t/m with the 76.0 kN/m secondary load
    assert p.area == pytest.approx(5.1, rel=0.02)
    assert p.area * cfg.density + 76.0e3 / 9.81 == pytest.approx(21.0e3, rel=0.02)
    assert 0.0 < p.shear_centre_z < p.centroid_z < cfg.height
    assert p.I_z > p.I_y > 0.0


def test_solid_rectangle():
    p = rectangle_properties(2.0, 1.0)
    assert p.I_y == pytest.approx(1.0 * 8.0 / 12)
    assert p.I_z == pytest.approx(2.0 / 12)
    assert p.J == pytest.approx(0.229 * 2.0 * 1.0, rel=5e-3)  # tabulated beta = 0.229 at a/b = 2
