"""The paper's bridge built in OpenSeesPy with the frame model's section properties (the
twin of ``limenv.bridge.model._assemble``, for tests/test_bridge_opensees.py)."""

from __future__ import annotations

import itertools

from limenv.bridge.model import _girder_beam, _pier_beam
from limenv.bridge.section import box_girder_properties

ARM_STIFFNESS = 1e4  # rigid arms: this many times the girder's bending stiffness [-]


def build_paper_bridge(ops, cfg, native) -> list[list[int]]:
    """Elastic beam-column girders and piers with the native model's calibrated section
    properties; the girder mass (with the secondary load) lumped at nodes above the axis
    (its centre of mass) on rigid arms, with the section's polar inertia; bearings as in
    docs/MODEL.md (fixed at each span's start, sliding at its end, bending rotations free)
    on rigid arms from the pier tops. Returns the girder-axis nodes of each span."""
    sec = box_girder_properties(cfg.section)
    g = _girder_beam(cfg, sec, native.calibration["girder_elastic_modulus_Pa"])
    p = _pier_beam(cfg, native.calibration["pier_width_m"])
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    tags = itertools.count(1)
    girder_t, pier_t = next(tags), next(tags)
    ops.geomTransf("Linear", girder_t, 0.0, 0.0, 1.0)  # local y = global y, z = global z
    ops.geomTransf("Linear", pier_t, 1.0, 0.0, 0.0)  # along z: local z = global x
    E = 1.0  # moduli folded into the stiffnesses below (E A, E I, G J given as products)
    arm = ARM_STIFFNESS * g.EI_y

    def beam(a, b, transf, EA, EIy, EIz, GJ, mass=0.0):
        extra = ["-mass", mass, "-cMass"] if mass else []
        ops.element("elasticBeamColumn", next(tags), a, b, EA, E, 1.0, GJ, EIy, EIz, transf,
                    *extra)

    def node(x, z):
        tag = next(tags)
        ops.node(tag, x, 0.0, z)
        return tag

    z_axis = cfg.pier.height + sec.shear_centre_z
    arm_top = {}
    for j in range(1, cfg.n_spans):
        x = j * cfg.span_length
        col = [node(x, cfg.pier.height * i / cfg.pier.n_elements)
               for i in range(cfg.pier.n_elements + 1)]
        ops.fix(col[0], 1, 1, 1, 1, 1, 1)
        for a, b in zip(col[:-1], col[1:], strict=True):
            beam(a, b, pier_t, p.EA, p.EI_y, p.EI_z, p.GJ, p.mass)
        arm_top[j] = node(x, z_axis)
        beam(col[-1], arm_top[j], pier_t, arm, arm, arm, arm)
    n_e = cfg.elements_per_span
    le = cfg.span_length / n_e
    spans = []
    for s in range(cfg.n_spans):
        nodes = [node(s * cfg.span_length + i * le, z_axis) for i in range(n_e + 1)]
        for a, b in zip(nodes[:-1], nodes[1:], strict=True):
            beam(a, b, girder_t, g.EA, g.EI_y, g.EI_z, g.GJ)
        for i, nd in enumerate(nodes):  # the section's mass at its centre, above the axis
            trib = le * (0.5 if i in (0, n_e) else 1.0)
            c = node(s * cfg.span_length + i * le, z_axis + g.mass_offset_z)
            beam(nd, c, pier_t, arm, arm, arm, arm)
            jc = g.polar_inertia - g.mass * g.mass_offset_z**2
            ops.mass(c, g.mass * trib, g.mass * trib, g.mass * trib, jc * trib, 0.0, 0.0)
        for end, support, dofs in ((nodes[0], s, (1, 2, 3, 4)), (nodes[-1], s + 1, (2, 3, 4))):
            if support in arm_top:
                ops.equalDOF(arm_top[support], end, *dofs)
            else:
                ops.fix(end, *[1 if d + 1 in dofs else 0 for d in range(6)])
        spans.append(nodes)
    ops.constraints("Transformation")
    return spans
