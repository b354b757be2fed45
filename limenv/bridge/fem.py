"""3-D frame finite elements: 12-DOF Euler-Bernoulli beams, assembly, constraints.

Nodal DOFs (global axes, docs/MODEL.md conventions): (u_x, u_y, u_z, theta_x,
theta_y, theta_z), or, at a node given its own frame (``add_node(..., frame=R)``, the rows
of R its axes in the global axes), the same six in that nodal frame: an element's local
12x12 matrices then go to its nodes through R_e R_node^T per node block (R_e the
element's axes), and fixed DOFs, ties and rigid links read the nodal axes (a curved
girder: limenv.bridge.plan). Along an element, axial displacement and twist are linear,
bending deflections are cubic Hermite with theta_z = dv/dx and theta_y = -dw/dx
in the element's local axes. Stiffness and consistent mass come from 4-point
Gauss integration of these shape functions (exact for the cubic products).

The mass of a section is that of a rigid cross-section moving in its plane: mass
per length m with its centre offset (c_y, c_z) from the beam axis and polar
inertia J_o about the axis, so a mass above the axis moves laterally by
-c_z*theta_x (Euler-Bernoulli: no rotary inertia of bending).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(4)
GAUSS_XI = 0.5 * (_GAUSS_X + 1.0)  # points on [0, 1]
GAUSS_W = 0.5 * _GAUSS_W


@dataclass(frozen=True)
class BeamProperties:
    """Stiffness and mass of a uniform beam element (local axes)."""

    EA: float  # N
    EI_y: float  # N m^2, bending in the local x-z plane (w)
    EI_z: float  # N m^2, bending in the local x-y plane (v)
    GJ: float  # N m^2
    mass: float  # kg/m
    polar_inertia: float  # kg m^2/m, about the beam axis
    mass_offset_y: float = 0.0  # m, centre of mass from the axis along local y
    mass_offset_z: float = 0.0  # m, centre of mass from the axis along local z


def hermite(xi: np.ndarray | float, length: float, deriv: int = 0) -> np.ndarray:
    """Cubic Hermite functions (H1, H2, H3, H4) on [0, L] and their s-derivatives.

    f(s) = H1 f1 + H2 f1' + H3 f2 + H4 f2', xi = s / L.
    """
    xi = np.asarray(xi, dtype=float)
    L = length
    if deriv == 0:
        return np.array([1 - 3 * xi**2 + 2 * xi**3, L * (xi - 2 * xi**2 + xi**3),
                         3 * xi**2 - 2 * xi**3, L * (-(xi**2) + xi**3)])
    if deriv == 1:
        return np.array([(-6 * xi + 6 * xi**2) / L, 1 - 4 * xi + 3 * xi**2,
                         (6 * xi - 6 * xi**2) / L, -2 * xi + 3 * xi**2])
    if deriv == 2:
        return np.array([(-6 + 12 * xi) / L**2, (-4 + 6 * xi) / L,
                         (6 - 12 * xi) / L**2, (-2 + 6 * xi) / L])
    raise ValueError(f"deriv must be 0, 1 or 2, got {deriv!r}")


def _interpolation(xi: float, L: float) -> np.ndarray:
    """Rows (u, v, w, theta_x) of the local displacement field at xi, shape (4, 12)."""
    h = hermite(xi, L)
    N = np.zeros((4, 12))
    N[0, 0], N[0, 6] = 1 - xi, xi
    N[1, [1, 5, 7, 11]] = h
    N[2, [2, 4, 8, 10]] = h * np.array([1.0, -1.0, 1.0, -1.0])
    N[3, 3], N[3, 9] = 1 - xi, xi
    return N


def _strain(xi: float, L: float) -> np.ndarray:
    """Rows (u', v'', w'', theta_x') at xi, shape (4, 12)."""
    h2 = hermite(xi, L, 2)
    B = np.zeros((4, 12))
    B[0, 0], B[0, 6] = -1 / L, 1 / L
    B[1, [1, 5, 7, 11]] = h2
    B[2, [2, 4, 8, 10]] = h2 * np.array([1.0, -1.0, 1.0, -1.0])
    B[3, 3], B[3, 9] = -1 / L, 1 / L
    return B


def element_matrices(props: BeamProperties, length: float) -> tuple[np.ndarray, np.ndarray]:
    """Local 12x12 stiffness and consistent mass of a uniform beam element."""
    D_k = np.diag([props.EA, props.EI_z, props.EI_y, props.GJ])
    m, cy, cz = props.mass, props.mass_offset_y, props.mass_offset_z
    D_m = np.array([[m, 0, 0, 0],
                    [0, m, 0, -m * cz],
                    [0, 0, m, m * cy],
                    [0, -m * cz, m * cy, props.polar_inertia]])
    K = np.zeros((12, 12))
    M = np.zeros((12, 12))
    for xi, w in zip(GAUSS_XI, GAUSS_W, strict=True):
        B = _strain(xi, length)
        N = _interpolation(xi, length)
        K += w * length * B.T @ D_k @ B
        M += w * length * N.T @ D_m @ N
    return K, M


def rotation(axis: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """3x3 matrix whose rows are the local axes (x along ``axis``, y toward ``ref``)."""
    ex = axis / np.linalg.norm(axis)
    ey = ref - ex * (ref @ ex)
    ey /= np.linalg.norm(ey)
    return np.vstack([ex, ey, np.cross(ex, ey)])


@dataclass
class FrameAssembler:
    """Collects nodes, elements and constraints; returns reduced K, M and the DOF map.

    Constraints: a DOF is fixed (zero) or a linear combination of other DOFs
    (rigid links, bearings). The free coordinates are the remaining DOFs and the
    full displacement vector is ``T @ u_free``.
    """

    coords: list
    elements: list
    fixed: set
    slaves: dict
    frames: dict  # node -> 3x3 nodal frame (rows: its axes in global axes); absent: global

    def __init__(self) -> None:
        self.coords, self.elements, self.fixed, self.slaves = [], [], set(), {}
        self.frames = {}

    def add_node(self, xyz, frame=None) -> int:
        """A node at ``xyz``; ``frame``: the 3x3 rotation whose rows are the axes its DOFs
        are read in (None: the global axes)."""
        self.coords.append(np.asarray(xyz, dtype=float))
        node = len(self.coords) - 1
        if frame is not None:
            R = np.asarray(frame, dtype=float)
            if R.shape != (3, 3) or not np.allclose(R @ R.T, np.eye(3), atol=1e-12):
                raise ValueError(f"frame must be a 3x3 rotation matrix, got {frame!r}")
            self.frames[node] = R
        return node

    def add_element(self, a: int, b: int, props: BeamProperties, ref=(0.0, 1.0, 0.0)) -> None:
        self.elements.append((a, b, props, np.asarray(ref, dtype=float)))

    def fix(self, node: int, dofs) -> None:
        self.fixed.update(6 * node + d for d in dofs)

    def tie(self, node: int, dof: int, terms) -> None:
        """DOF ``dof`` of ``node`` = sum of coeff * DOF(master_node, master_dof)."""
        self.slaves[6 * node + dof] = [(6 * n + d, c) for n, d, c in terms]

    def rigid_link(self, slave: int, master: int, dofs) -> None:
        """Tie the listed DOFs of ``slave`` to ``master`` through a rigid arm (small rotations)."""
        if slave in self.frames or master in self.frames:
            self._rigid_link_framed(slave, master, dofs)
            return
        r = self.coords[slave] - self.coords[master]
        for d in dofs:
            if d < 3:
                terms = [(master, d, 1.0)]
                # u_slave = u_master + theta_master x r
                e = np.zeros(3)
                e[d] = 1.0
                lever = np.cross(r, e)  # (theta x r)_d = theta . (r x e_d)
                terms += [(master, 3 + j, lever[j]) for j in range(3) if lever[j] != 0.0]
            else:
                terms = [(master, d, 1.0)]
            self.tie(slave, d, terms)

    def _rigid_link_framed(self, slave: int, master: int, dofs) -> None:
        """``rigid_link`` between nodes with their own frames: with Q = R_s R_m^T, the
        slave's translation d is Q[d] u_m + (R_m (r x c_d)) . theta_m (c_d the slave's
        axis d in global axes), its rotation d is Q[d] theta_m."""
        eye = np.eye(3)
        Rs, Rm = self.frames.get(slave, eye), self.frames.get(master, eye)
        Q = Rs @ Rm.T
        r = self.coords[slave] - self.coords[master]
        for d in dofs:
            row = Q[d % 3]
            terms = [(master, j + (0 if d < 3 else 3), row[j]) for j in range(3)
                     if row[j] != 0.0]
            if d < 3:
                lever = Rm @ np.cross(r, Rs[d])
                terms += [(master, 3 + j, lever[j]) for j in range(3) if lever[j] != 0.0]
            self.tie(slave, d, terms)

    def _framed_element(self, a: int, b: int, props: BeamProperties, ref: np.ndarray,
                        d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Stiffness and mass of an element on nodes with their own frames, in those frames."""
        Re = rotation(d, ref)
        eye = np.eye(3)
        Qa, Qb = Re @ self.frames.get(a, eye).T, Re @ self.frames.get(b, eye).T
        T = scipy.linalg.block_diag(Qa, Qa, Qb, Qb)
        k, m = element_matrices(props, float(np.linalg.norm(d)))
        return T.T @ k @ T, T.T @ m @ T

    @property
    def n_full(self) -> int:
        return 6 * len(self.coords)

    def assemble(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Full stiffness and mass, and the sparse map T (n_full, n_free)."""
        n = self.n_full
        K = np.zeros((n, n))
        M = np.zeros((n, n))
        cache = {}  # identical elements (same properties, length, direction) share matrices
        for a, b, props, ref in self.elements:
            d = self.coords[b] - self.coords[a]
            if a in self.frames or b in self.frames:
                k, m = self._framed_element(a, b, props, ref, d)
            else:
                key = (props, *np.round(d, 12), *ref)
                if key not in cache:
                    T = np.kron(np.eye(4), rotation(d, ref))
                    k, m = element_matrices(props, float(np.linalg.norm(d)))
                    cache[key] = (T.T @ k @ T, T.T @ m @ T)
                k, m = cache[key]
            idx = np.r_[6 * a:6 * a + 6, 6 * b:6 * b + 6]
            K[np.ix_(idx, idx)] += k
            M[np.ix_(idx, idx)] += m
        free = [i for i in range(n) if i not in self.fixed and i not in self.slaves]
        col = {dof: j for j, dof in enumerate(free)}
        rows, cols, vals = list(col), list(col.values()), [1.0] * len(col)
        for dof, terms in self.slaves.items():
            for master, c in terms:
                if master in self.slaves:
                    raise ValueError("a constraint master must not itself be constrained")
                if master in col:
                    rows.append(dof)
                    cols.append(col[master])
                    vals.append(c)
        Tmap = scipy.sparse.csr_matrix((vals, (rows, cols)), shape=(n, len(free)))
        return K, M, Tmap
