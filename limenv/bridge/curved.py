"""The frame of a horizontally curved bridge: girder chords on the plan curve, nodal frames.

``curved_frame`` lays the bridge of ``BridgeConfig.plan_curvature`` out as
``limenv.bridge.model`` lays out the straight one, with the geometry of
``limenv.bridge.plan``: girder nodes at the track stations k * element_length, e to the
right of the track line, joined by straight (chord) elements; a pier under the girder
axis at each intermediate support, its top and every girder node carrying the frame of
the plan curve at its station (x the local tangent, y left/radial, z up), so that the
bearings (the sliding end slides along its local tangent), the torsion restraint and the
rigid arms to the pier tops act in those frames and the girder DOFs read (u_x, u_y, u_z,
theta_x, theta_y, theta_z) in the local frame as on the straight girder.

Not modelled: curved (as against chord) elements, and warping of the section.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from limenv.bridge.config import BridgeConfig
from limenv.bridge.fem import BeamProperties, FrameAssembler
from limenv.bridge.plan import curvature, girder_points


def span_bearings(fa: FrameAssembler, nodes, span: int, pier_tops: dict) -> None:
    """The bearings of span ``span`` (girder ``nodes``; supports ``span`` and ``span + 1``,
    on a pier top of ``pier_tops`` or an abutment): fixed at the span start, sliding along
    the girder at its end; torsion restrained, bending rotations free (docs/MODEL.md). In
    the nodes' own frames where they have one."""
    for end, support, fixed in ((nodes[0], span, True), (nodes[-1], span + 1, False)):
        dofs = [0, 1, 2, 3] if fixed else [1, 2, 3]
        if support in pier_tops:
            fa.rigid_link(end, pier_tops[support], dofs)
        else:
            fa.fix(end, dofs)


@dataclass(frozen=True)
class CurvedLayout:
    """What ``curved_frame`` adds to the assembler, for the model's bases."""

    girder_nodes: list  # node numbers of each span, in station order
    pier_nodes: list  # every pier node
    # d s_girder / d x_track per element (chord over station length), (n_elem,), and at the
    # girder nodes (1 + e kappa), (n_spans, n_e + 1): the slopes of the girder's DOFs per
    # metre of girder, times these, are slopes per metre of track station
    element_stretch: np.ndarray
    node_stretch: np.ndarray


def curved_frame(fa: FrameAssembler, cfg: BridgeConfig, girder: BeamProperties,
                 pier: BeamProperties, z_axis: float, n_spans: int,
                 supports) -> CurvedLayout:
    """Add the curved bridge's nodes, elements and constraints to ``fa``; ``supports``: the
    support numbers (0 the first abutment) that stand on piers."""
    knots = cfg.plan_curvature
    n_e = cfg.elements_per_span
    le = cfg.span_length / n_e
    e = cfg.track_eccentricity
    stations = le * np.arange(n_spans * n_e + 1)
    plan, frames = girder_points(knots, stations, e)
    pier_tops, pier_nodes = {}, []
    n_p = cfg.pier.n_elements
    for j in supports:
        k = j * n_e
        nodes = [fa.add_node((plan[k, 0], plan[k, 1], cfg.pier.height * i / n_p),
                             frame=frames[k] if i == n_p else None) for i in range(n_p + 1)]
        for a, b in zip(nodes[:-1], nodes[1:], strict=True):
            fa.add_element(a, b, pier, ref=frames[k][1])
        fa.fix(nodes[0], range(6))
        pier_tops[j] = nodes[-1]
        pier_nodes += nodes
    girder_nodes, stretch = [], []
    for s in range(n_spans):
        ks = range(s * n_e, (s + 1) * n_e + 1)
        nodes = [fa.add_node((plan[k, 0], plan[k, 1], z_axis), frame=frames[k]) for k in ks]
        for a, b in zip(nodes[:-1], nodes[1:], strict=True):
            d = fa.coords[b] - fa.coords[a]
            fa.add_element(a, b, girder, ref=(-d[1], d[0], 0.0))  # y: the chord's left normal
            stretch.append(float(np.linalg.norm(d)) / le)
        girder_nodes.append(nodes)
        span_bearings(fa, nodes, s, pier_tops)  # in the nodal frames
    node_stretch = np.array([[1.0 + e * curvature(knots, stations[k]) for k in
                              range(s * n_e, (s + 1) * n_e + 1)] for s in range(n_spans)])
    return CurvedLayout(girder_nodes, pier_nodes, np.array(stretch), node_stretch)
