"""Linear multibody assembly: rigid bodies with small motions joined by spring-dampers.

Every body is described by the coordinates it has among (y, roll, yaw, z, pitch), each an
index into one vector q of all coordinates (free ones first, prescribed interface ones after).
A point p = (x, y, z) fixed in a body (relative to its centre of gravity) moves by the small
rotation theta = (roll, pitch, yaw) as d = t + theta x p (our axes, x forward, y left, z up):

    dx = pitch*z - yaw*y,   dy = y_b + yaw*x - roll*z,   dz = z_b + roll*y - pitch*x.

A spring-damper between point p_a of body a and point p_b of body b along the unit vector n
has the elongation e = r.q with the kinematic row r = n.(D_a(p_a) - D_b(p_b)), so it adds
k r r^T to the stiffness and c r r^T to the damping matrix. The mass matrix is diagonal:
coordinates sit at the centres of gravity along principal axes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from limenv import validation as v

MOTIONS = ("y", "roll", "yaw", "z", "pitch")


@dataclass(frozen=True)
class RigidBody:
    """A rigid body; ``coords`` gives the index in q of (y, roll, yaw, z, pitch), -1 if absent."""

    name: str
    mass: float  # [kg]
    inertia: tuple[float, float, float]  # (roll, pitch, yaw) about the CG [kg m^2]
    coords: tuple[int, int, int, int, int]

    def __post_init__(self) -> None:
        v.non_negative(f"{self.name}.mass", self.mass)
        for motion, j in zip(("roll", "pitch", "yaw"), self.inertia, strict=True):
            v.non_negative(f"{self.name}.inertia[{motion}]", j)
        if len(self.coords) != len(MOTIONS):
            raise ValueError(f"{self.name}.coords must have {len(MOTIONS)} entries (y, roll, yaw, "
                             f"z, pitch), got {self.coords!r}")

    def point_rows(self, point: Sequence[float], n_coords: int) -> np.ndarray:
        """(3, n_coords) map from q to the displacement (dx, dy, dz) of a body-fixed point."""
        px, py, pz = (float(c) for c in point)
        iy, iroll, iyaw, iz, ipitch = self.coords
        d = np.zeros((3, n_coords))
        for row, idx, coef in ((1, iy, 1.0), (2, iz, 1.0),
                               (1, iroll, -pz), (2, iroll, py),
                               (0, ipitch, pz), (2, ipitch, -px),
                               (0, iyaw, -py), (1, iyaw, px)):
            if idx >= 0:
                d[row, idx] += coef
        return d


@dataclass(frozen=True)
class SpringDamper:
    """Linear spring and viscous damper in parallel between two body-fixed points."""

    name: str
    body_a: RigidBody
    point_a: tuple[float, float, float]  # in body a, relative to its CG [m]
    body_b: RigidBody
    point_b: tuple[float, float, float]  # in body b, relative to its CG [m]
    direction: tuple[float, float, float]  # unit vector of the line of action
    stiffness: float  # [N/m]
    damping: float  # [N s/m]

    def __post_init__(self) -> None:
        if abs(float(np.linalg.norm(self.direction)) - 1.0) > 1e-12:
            raise ValueError(f"{self.name}.direction must be a unit vector, got {self.direction!r}")
        v.non_negative(f"{self.name}.stiffness", self.stiffness)
        v.non_negative(f"{self.name}.damping", self.damping)

    def row(self, n_coords: int) -> np.ndarray:
        """Kinematic row r: elongation (a relative to b along the direction) = r.q."""
        n = np.asarray(self.direction, dtype=float)
        return n @ (self.body_a.point_rows(self.point_a, n_coords)
                    - self.body_b.point_rows(self.point_b, n_coords))


@dataclass(frozen=True)
class CoordinateStiffness:
    """A stiffness G^T J G acting on the generalized strains G q (e.g. a linearised attraction)."""

    name: str
    rows: np.ndarray  # G, (m, n_coords)
    matrix: np.ndarray  # J, symmetric (m, m) [N/m, N, N m]


@dataclass(frozen=True)
class Assembly:
    """Mass, damping and stiffness over all coordinates q (free first, then prescribed)."""

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray

    def partition(self, n_free: int) -> dict[str, np.ndarray]:
        """Blocks of the free (u) / prescribed (w) split: M, C, K, K_uw, C_uw, K_ww, C_ww, M_ww."""
        u, w = slice(0, n_free), slice(n_free, None)
        return {"M": self.M[u, u], "C": self.C[u, u], "K": self.K[u, u],
                "K_uw": self.K[u, w], "C_uw": self.C[u, w], "K_ww": self.K[w, w],
                "C_ww": self.C[w, w], "M_ww": self.M[w, w]}


def assemble(bodies: Sequence[RigidBody], springs: Sequence[SpringDamper], n_coords: int,
             extra_stiffness: Sequence[CoordinateStiffness] = ()) -> Assembly:
    """Sum the body inertias and the k r r^T, c r r^T of every element."""
    n_coords = v.integer("n_coords", n_coords, 1)
    M = np.zeros((n_coords, n_coords))
    K = np.zeros((n_coords, n_coords))
    C = np.zeros((n_coords, n_coords))
    for body in bodies:
        iy, iroll, iyaw, iz, ipitch = body.coords
        j_roll, j_pitch, j_yaw = body.inertia
        for idx, value in ((iy, body.mass), (iz, body.mass), (iroll, j_roll),
                           (ipitch, j_pitch), (iyaw, j_yaw)):
            if idx >= n_coords:
                raise ValueError(f"{body.name}.coords index {idx} must be < n_coords={n_coords}")
            if idx >= 0:
                M[idx, idx] += value
    for spring in springs:
        r = spring.row(n_coords)
        K += spring.stiffness * np.outer(r, r)
        C += spring.damping * np.outer(r, r)
    for block in extra_stiffness:
        G = np.asarray(block.rows, dtype=float)
        K += G.T @ np.asarray(block.matrix, dtype=float) @ G
    return Assembly(M=M, C=C, K=K)
