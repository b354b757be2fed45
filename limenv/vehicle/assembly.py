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

import functools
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


def _rotation_rows(body: RigidBody, n_coords: int) -> np.ndarray:
    """(3, n_coords) map from q to the body's small rotation vector (roll, pitch, yaw)."""
    iy, iroll, iyaw, iz, ipitch = body.coords
    R = np.zeros((3, n_coords))
    for row, idx in ((0, iroll), (1, ipitch), (2, iyaw)):
        if idx >= 0:
            R[row, idx] = 1.0
    return R


def _translation_rows(body: RigidBody, n_coords: int) -> np.ndarray:
    """(3, n_coords) map from q to the displacement (dx, dy, dz) of the body's CG."""
    return body.point_rows((0.0, 0.0, 0.0), n_coords)


@functools.lru_cache(maxsize=4096)
def _double_cross(n: tuple, p: tuple) -> np.ndarray:
    """A with A[i, j] = n . (e_i x (e_j x p)): n . (u x (v x p)) = u^T A v (read-only; a
    spring's geometry repeats over the vehicles drawn, so it is kept per (n, p))."""
    e = np.eye(3)
    n, p = np.array(n), np.array(p)
    A = np.array([[n @ np.cross(e[i], np.cross(e[j], p)) for j in range(3)]
                  for i in range(3)])
    A.flags.writeable = False
    return A


@functools.lru_cache(maxsize=1024)
def _single_cross(n: tuple) -> np.ndarray:
    """X with X[i, j] = n . (e_i x e_j) (read-only, kept per n)."""
    e = np.eye(3)
    n = np.array(n)
    X = np.array([[n @ np.cross(e[i], e[j]) for j in range(3)] for i in range(3)])
    X.flags.writeable = False
    return X


def preload_stiffness(springs: Sequence[SpringDamper], tensions, n_coords: int) -> np.ndarray:
    """Geometric stiffness of spring-dampers carrying a static force (their preload).

    A spring measures its elongation in the frame of its body ``b`` (the body it stands
    on: the bogie for a secondary spring, the wheelset for a primary one), so that its
    preload turns with that body. With the small rotation vectors theta_a, theta_b
    (rotation matrices R = I + Theta + Theta^2/2, Theta v = theta x v), the CG displacements
    c_a, c_b and the attachment points coinciding in the static state, the exact elongation
    e = n . (R_b^T (x_a - x_b)) expands to second order as

        e = r . q + n . (Theta_a^2 p_a / 2 + Theta_b^2 p_b / 2 - Theta_b Theta_a p_a
                         - Theta_b (c_a - c_b)),

    r . q the linear elongation of ``SpringDamper.row``. With the static tension T (k times
    the static elongation; negative in compression), the spring's potential T e adds
    T * Hessian(e_2) to the stiffness; the first-order part T r . q balances gravity in the
    static state (gravity's potential m g z_CG is linear in the coordinates and adds no
    stiffness itself). For a vertical spring carrying a load P (T = -P) at h_a below the
    CG of the body above and h_b above the CG of the body below this gives:

    - roll and pitch of the body above: -P h_a (the destabilising "pendulum" term);
    - roll coupling of the two bodies: +P h_a; a body's own roll under a load from above
      is cancelled by the turning of the spring with it (no net term for b's roll alone
      besides +P h_b, the lowering of the load point);
    - lateral: the load turns with body b, so body a is pushed by -P theta_b,roll (the
      lateral component of the weight it carries on a tilted support) and body b by the
      opposite force, with the moment P (y_a - y_b) on b.

    The matrix is symmetric (the potential's Hessian). ``tensions`` [N] gives T per spring.
    """
    tensions = np.asarray(tensions, dtype=float)
    if tensions.shape != (len(springs),):
        raise ValueError(f"tensions must have shape ({len(springs)},), got {tensions.shape}")
    n_coords = v.integer("n_coords", n_coords, 1)
    K = np.zeros((n_coords, n_coords))
    for spring, T in zip(springs, tensions, strict=True):
        if T == 0.0:
            continue
        n = tuple(float(c) for c in spring.direction)
        pa = tuple(float(c) for c in spring.point_a)
        pb = tuple(float(c) for c in spring.point_b)
        Ra = _rotation_rows(spring.body_a, n_coords)
        Rb = _rotation_rows(spring.body_b, n_coords)
        dC = _translation_rows(spring.body_a, n_coords) - _translation_rows(spring.body_b,
                                                                            n_coords)
        X = _single_cross(n)
        P1 = Ra.T @ _double_cross(n, pa) @ Ra
        P2 = Rb.T @ _double_cross(n, pb) @ Rb
        P3 = Rb.T @ _double_cross(n, pa) @ Ra
        P4 = Rb.T @ X @ dC
        H = 0.5 * (P1 + P1.T) + 0.5 * (P2 + P2.T) - (P3 + P3.T) - (P4 + P4.T)
        K += T * H
    return K
