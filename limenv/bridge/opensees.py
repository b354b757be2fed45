"""Modal bridges from OpenSeesPy models (optional extra ``opensees``;
docs/BRIDGES.md "Your own bridge").

``from_opensees(track_nodes, ...)`` reads, from the OpenSeesPy model the user's own script
has built in this process (3-D, 6 DOF per node, x along the track from the first abutment,
y lateral toward the track side, z up), the lowest ``n_modes`` frequencies (``eigen``), the
mode shapes at the track-line nodes (``nodeEigenvector``: u_y, u_z, theta_x and the slopes
theta_z = dY/dx, -theta_y = dZ/dx) and the generalized masses (``modalProperties``:
participation mass over the squared participation factor, in the direction with the
largest factor), and builds the ``ModalBridge`` through ``modal_bridge`` as a modes file
would. The track-line nodes lie on the deck axis (the girder's shear-centre line), one
list per span from its first support to its second.
"""

from __future__ import annotations

import contextlib
import io

import numpy as np

from limenv import validation as v
from limenv.bridge.modal import ModalBridge, modal_bridge

DIRECTIONS = ("MX", "MY", "MZ", "RMX", "RMY", "RMZ")


def _ops(ops):
    if ops is not None:
        return ops
    try:
        import openseespy.opensees as ops
    except (ImportError, RuntimeError) as exc:
        raise ImportError("from_opensees needs OpenSeesPy: pip install 'limenv[opensees]' "
                          f"({exc})") from None
    return ops


def generalized_masses(ops, n_modes: int) -> np.ndarray:
    """phi^T M phi of each of the first ``n_modes`` eigenvectors, from ``modalProperties``
    (participation mass / participation factor^2 = phi^T M phi in any direction with a
    nonzero factor; the largest factor is used)."""
    with contextlib.redirect_stdout(io.StringIO()):
        props = ops.modalProperties("-return")
    factor = np.array([props[f"partiFactor{d}"][:n_modes] for d in DIRECTIONS], dtype=float)
    mass = np.array([props[f"partiMass{d}"][:n_modes] for d in DIRECTIONS], dtype=float)
    best = np.argmax(np.abs(factor), axis=0)
    cols = np.arange(n_modes)
    f, m = factor[best, cols], mass[best, cols]
    if np.any(f == 0.0):
        k = int(np.flatnonzero(f == 0.0)[0])
        raise ValueError(f"from_opensees: mode {k + 1} has no participation in any direction, "
                         f"so its generalized mass is unknown; pass modal_mass")
    return m / f**2


def from_opensees(track_nodes, *, track_eccentricity: float, rail_height: float,
                  n_modes: int, damping_ratio=0.02, solver: str = "-genBandArpack",
                  modal_mass=None, ops=None, **kwargs) -> ModalBridge:
    """The ``ModalBridge`` of the OpenSeesPy model in this process (module docstring).

    track_nodes: one list of node tags per span, in x order from support to support.
    track_eccentricity, rail_height: e and h4 of the track over the deck axis [m].
    n_modes: the lowest modes solved and kept; damping_ratio: one per mode or for all.
    modal_mass: the generalized masses, if not from ``modalProperties``; ``ops``: the
    OpenSeesPy module (default ``openseespy.opensees``). Other keywords
    (``mass_per_length``, ``polar_inertia``, ``mass_offset_z``, ``labels``, ``name``) go
    to ``modal_bridge``; with ``mass_per_length`` the normalisation is checked.
    """
    ops = _ops(ops)
    n = v.integer("n_modes", n_modes, 1)
    spans = [list(s) for s in track_nodes]
    if not spans or any(len(s) < 2 for s in spans):
        raise ValueError("track_nodes must list the track-line nodes of each span (at least "
                         "its two support nodes), one list per span")
    with contextlib.redirect_stdout(io.StringIO()):
        w2 = np.asarray(ops.eigen(solver, n), dtype=float)
    if w2.size != n or np.any(w2 <= 0.0):
        raise ValueError(f"from_opensees: eigen gave {w2.size} eigenvalues {w2.tolist()} for "
                         f"{n} modes; the model must be stable with mass on its free DOFs")
    nodes = [tag for s in spans for tag in s]
    x = np.array([ops.nodeCoord(tag)[0] for tag in nodes], dtype=float)
    span = np.repeat(np.arange(1, len(spans) + 1), [len(s) for s in spans])

    def dof(d: int, sign: float = 1.0) -> np.ndarray:
        return sign * np.array([[ops.nodeEigenvector(tag, k + 1, d) for k in range(n)]
                                for tag in nodes], dtype=float)

    masses = generalized_masses(ops, n) if modal_mass is None else modal_mass
    kwargs.setdefault("name", "opensees")
    return modal_bridge(x=x, span=span, lateral=dof(2), vertical=dof(3), twist=dof(4),
                        lateral_slope=dof(6), vertical_slope=dof(5, -1.0),
                        frequencies_hz=np.sqrt(w2) / (2 * np.pi), damping_ratio=damping_ratio,
                        track_eccentricity=track_eccentricity, rail_height=rail_height,
                        modal_mass=masses, **kwargs)
