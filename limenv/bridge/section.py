"""Thin-walled single-cell section properties (girder) and solid rectangles (piers).

A section is described by wall midlines: one closed cell (polygon, one thickness
per edge), open branches attached to cell vertices (the deck cantilevers) and
lumped areas (haunch fillets). Coordinates: y lateral (left positive), z up,
origin at the bottom of the girder on its symmetry axis.

Conventions: I_y = integral (z - z_c)^2 dA (vertical bending), I_z = integral
(y - y_c)^2 dA (lateral bending), J = Bredt's 4 A_m^2 / (closed integral ds/t)
plus sum b t^3 / 3 of the open branches. Haunch lumps add to A, I_y, I_z and the
mass but not to J or to the shear-flow calculation of the shear centre (they sit
at wall junctions and only stiffen the corners).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from limenv.bridge.config import BoxSectionConfig, PierConfig


@dataclass(frozen=True)
class SectionProperties:
    """Cross-section properties about the centroid (J about the shear centre)."""

    area: float  # m^2
    I_y: float  # m^4, about the horizontal centroidal axis (vertical bending)
    I_z: float  # m^4, about the vertical centroidal axis (lateral bending)
    J: float  # m^4, St Venant torsion constant
    centroid_y: float  # m
    centroid_z: float  # m, above the girder bottom
    shear_centre_y: float  # m
    shear_centre_z: float  # m, above the girder bottom


@dataclass(frozen=True)
class ThinWalledSection:
    """Midline description: cell polygon, branches and lumps (all in m)."""

    cell: tuple[tuple[float, float], ...]  # (y, z) vertices, counter-clockwise or not
    cell_thickness: tuple[float, ...]  # edge i runs from vertex i to vertex i+1
    branches: tuple[tuple[int, float, float, float], ...] = ()  # (vertex, y_free, z_free, t)
    lumps: tuple[tuple[float, float, float], ...] = ()  # (y, z, area)

    def walls(self) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """All straight walls as (start, end, thickness)."""
        pts = np.asarray(self.cell, dtype=float)
        n = len(pts)
        out = [(pts[i], pts[(i + 1) % n], self.cell_thickness[i]) for i in range(n)]
        out += [(np.array([yf, zf]), pts[k], t) for k, yf, zf, t in self.branches]
        return out


def _wall_integrals(p: np.ndarray, q: np.ndarray, t: float) -> tuple[float, np.ndarray, np.ndarray]:
    """Area, first moments (y, z) and second moments (yy, zz, yz) of one wall about the origin."""
    d = q - p
    length = float(np.hypot(*d))
    area = length * t
    first = area * (p + q) / 2.0
    # exact for a coordinate linear along the wall, plus the through-thickness part
    yy = area * (p[0] ** 2 + p[0] * q[0] + q[0] ** 2) / 3.0
    zz = area * (p[1] ** 2 + p[1] * q[1] + q[1] ** 2) / 3.0
    yz = area * (2 * p[0] * p[1] + p[0] * q[1] + q[0] * p[1] + 2 * q[0] * q[1]) / 6.0
    n = np.array([-d[1], d[0]]) / length
    own = length * t**3 / 12.0
    second = np.array([yy + own * n[0] ** 2, zz + own * n[1] ** 2, yz + own * n[0] * n[1]])
    return area, first, second


def _shear_centre(sec: ThinWalledSection, yc: float, zc: float, Iyy: float, Izz: float,
                  Iyz: float) -> tuple[float, float]:
    """Shear centre from the shear-flow distribution of the walls (thin-walled theory).

    Open flows q0(s) = -(a Q_z(s) + b Q_y(s)) from the free branch ends and from a
    cut in the cell, then the constant cell flow that makes the twist zero
    (closed integral q/t ds = 0). The moment of the flows about the origin gives
    the line of action of the resultant. Flows are quadratic along a straight
    wall, so Simpson's rule on each wall is exact.
    """
    pts = np.asarray(sec.cell, dtype=float)
    n = len(pts)
    cut_free = {k for k, *_ in sec.branches}
    if 0 in cut_free:
        raise ValueError("the cell's vertex 0 (where it is cut) must carry no branch")
    den = Iyy * Izz - Iyz**2  # Iyy = int (y-yc)^2 dA here, Izz = int (z-zc)^2 dA

    def wall_flow(p, q, t, q_start, vy, vz):
        # Q_y' = t (y - yc), Q_z' = t (z - zc) along s; unit shear (vy, vz)
        a = (vy * Izz - vz * Iyz) / den
        b = (vz * Iyy - vy * Iyz) / den
        d = q - p
        length = float(np.hypot(*d))
        s = np.array([0.0, 0.5, 1.0]) * length
        qy = t * ((p[0] - yc) * s + d[0] / length * s**2 / 2.0)
        qz = t * ((p[1] - zc) * s + d[1] / length * s**2 / 2.0)
        flows = q_start - a * qy - b * qz
        arm = p[0] * d[1] / length - p[1] * d[0] / length  # r x tangent (constant on the wall)
        simpson = length / 6.0 * (flows[0] + 4 * flows[1] + flows[2])
        return flows[2], simpson * arm, simpson / t, simpson * d / length

    def resultant(vy, vz):
        moment = 0.0
        force = np.zeros(2)
        inflow = np.zeros(n)
        for k, yf, zf, t in sec.branches:
            q_end, m, _, f = wall_flow(np.array([yf, zf]), pts[k], t, 0.0, vy, vz)
            inflow[k] += q_end
            moment += m
            force += f
        q = 0.0
        moments, twists, flex = [], [], []
        for i in range(n):
            q += inflow[i]
            q, m, tw, f = wall_flow(pts[i], pts[(i + 1) % n], sec.cell_thickness[i], q, vy, vz)
            force += f
            moments.append(m)
            twists.append(tw)
            length = float(np.hypot(*(pts[(i + 1) % n] - pts[i])))
            flex.append(length / sec.cell_thickness[i])
        qc = -sum(twists) / sum(flex)
        twice_area = float(np.sum(pts[:, 0] * np.roll(pts[:, 1], -1)
                                  - np.roll(pts[:, 0], -1) * pts[:, 1]))
        return moment + sum(moments) + qc * twice_area, force

    # resultant (F_y, F_z) through (ys, zs): moment about the origin = ys F_z - zs F_y; the
    # flows' own resultant is used (it equals the unit load up to the t^3 terms in I)
    m_y, f_y = resultant(1.0, 0.0)
    m_z, f_z = resultant(0.0, 1.0)
    return m_z / f_z[1], -m_y / f_y[0]


def thin_walled_properties(sec: ThinWalledSection) -> SectionProperties:
    """Area, centroidal second moments, Bredt torsion constant and shear centre."""
    area = 0.0
    first = np.zeros(2)
    second = np.zeros(3)
    for p, q, t in sec.walls():
        a, f, s = _wall_integrals(p, q, t)
        area += a
        first += f
        second += s
    wall_area, wall_first, wall_second = area, first.copy(), second.copy()
    for y, z, a in sec.lumps:
        area += a
        first += a * np.array([y, z])
        second += a * np.array([y * y, z * z, y * z])
    yc, zc = first / area
    I_z = second[0] - area * yc**2
    I_y = second[1] - area * zc**2

    pts = np.asarray(sec.cell, dtype=float)
    n = len(pts)
    twice_area = abs(float(np.sum(pts[:, 0] * np.roll(pts[:, 1], -1)
                                  - np.roll(pts[:, 0], -1) * pts[:, 1])))
    flex = sum(float(np.hypot(*(pts[(i + 1) % n] - pts[i]))) / sec.cell_thickness[i]
               for i in range(n))
    J = twice_area**2 / flex  # Bredt: 4 A_m^2 / closed integral ds/t
    for k, yf, zf, t in sec.branches:
        J += float(np.hypot(yf - pts[k][0], zf - pts[k][1])) * t**3 / 3.0

    # shear flows use the walls alone (see module docstring)
    wyc, wzc = wall_first / wall_area
    ys, zs = _shear_centre(sec, wyc, wzc,
                           wall_second[0] - wall_area * wyc**2,
                           wall_second[1] - wall_area * wzc**2,
                           wall_second[2] - wall_area * wyc * wzc)
    return SectionProperties(area=float(area), I_y=float(I_y), I_z=float(I_z), J=float(J),
                             centroid_y=float(yc), centroid_z=float(zc),
                             shear_centre_y=float(ys), shear_centre_z=float(zs))


def box_girder_geometry(cfg: BoxSectionConfig) -> ThinWalledSection:
    """Midline model of the trapezoidal box: cell cut at the bottom-slab centre."""
    zt = cfg.height - cfg.top_thickness / 2.0
    zb = cfg.bottom_thickness / 2.0
    yb = (cfg.bottom_width - cfg.web_thickness) / 2.0  # web midline at the bottom slab
    yt = cfg.web_top_spacing / 2.0
    cell = ((0.0, zb), (yb, zb), (yt, zt), (-yt, zt), (-yb, zb))
    thick = (cfg.bottom_thickness, cfg.web_thickness, cfg.top_thickness, cfg.web_thickness,
             cfg.bottom_thickness)
    half = cfg.top_width / 2.0
    branches = ((2, half, zt, cfg.cantilever_thickness), (3, -half, zt, cfg.cantilever_thickness))
    # haunch triangles in the four inner corners, lumped at their centroids
    zt_in = cfg.height - cfg.top_thickness
    zb_in = cfg.bottom_thickness
    a_top = 0.5 * cfg.top_haunch_width * cfg.top_haunch_depth
    a_bot = 0.5 * cfg.bottom_haunch_width * cfg.bottom_haunch_depth
    y_top = yt - cfg.web_thickness / 2.0 - cfg.top_haunch_width / 3.0
    y_bot = yb - cfg.web_thickness / 2.0 - cfg.bottom_haunch_width / 3.0
    lumps = tuple((s * y, z, a) for s in (1.0, -1.0) for y, z, a in (
        (y_top, zt_in - cfg.top_haunch_depth / 3.0, a_top),
        (y_bot, zb_in + cfg.bottom_haunch_depth / 3.0, a_bot)) if a > 0.0)
    return ThinWalledSection(cell=cell, cell_thickness=thick, branches=branches, lumps=lumps)


def box_girder_properties(cfg: BoxSectionConfig) -> SectionProperties:
    """Section properties of the girder from its geometry."""
    return thin_walled_properties(box_girder_geometry(cfg))


def rectangle_properties(depth: float, width: float) -> SectionProperties:
    """Solid rectangle: depth along the member's local z' (longitudinal for a pier), width along y.

    J uses the series approximation a b^3 (1/3 - 0.21 (b/a)(1 - b^4 / (12 a^4))), a >= b.
    """
    a, b = max(depth, width), min(depth, width)
    J = a * b**3 * (1.0 / 3.0 - 0.21 * (b / a) * (1.0 - b**4 / (12.0 * a**4)))
    return SectionProperties(area=depth * width, I_y=width * depth**3 / 12.0,
                             I_z=depth * width**3 / 12.0, J=J, centroid_y=0.0, centroid_z=0.0,
                             shear_centre_y=0.0, shear_centre_z=0.0)


def pier_properties(cfg: PierConfig, width: float | None = None) -> SectionProperties:
    """Pier section; ``width`` overrides the lateral dimension (calibration knob)."""
    return rectangle_properties(cfg.depth, cfg.width if width is None else width)
