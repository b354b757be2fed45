"""Long viaducts of simply supported spans: per-span modal groups, integrated in a window.

A viaduct of ``n_spans`` equal simply supported spans on equal piers
(``BridgeConfig(modal_basis='span')``) is modelled span by span: every span has the same
modes, those of one span on a half pier at each end (``frame_model(cfg, unit=True)``: the
girder on its bearings as in the frame of ``limenv.bridge.model``, each pier with half its
stiffness and mass, the other half carrying the neighbouring span). The calibration tunes
that span's first vertical and lateral frequencies to the targets.

What the piers' coupling keeps and neglects: a span's own bearings, the half piers'
axial, bending and torsional flexibility and mass under its two ends, i.e. the spans'
in-phase motion (every pier top moved by the two spans it carries alike). Neglected: the
spans' relative motion through a shared pier top (a pier loaded by one span sways the
next), which spreads the frame's lateral modes into a band above the in-phase frequency
(3.05 to 4.35 Hz on the paper's three spans) and splits the vertical ones by about 0.5 %
(the piers' axial stiffness); ``tests/test_viaduct.py`` checks the deck response of a
passage against the whole frame's.

A span's modes carry load only from the coordinates on that span, so the step
(``limenv.sim.stages.modal``) integrates only a window of ``slots`` spans: those under the
train and the next ones ahead, which are at rest until the train arrives. A span the
whole train has left is parked: its modes then vibrate freely, and their state at any
later step follows in closed form from the integrator's free-vibration map (``free_map``,
``parked_state``); the spans listed in ``monitor_spans`` are advanced by that map each
step for their midspan outputs. The kernel's memory is a few arrays per span (the parked
states, the shape table), not per span and step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from limenv.bridge.config import BridgeConfig
from limenv.bridge.model import BridgeModel, frame_model


@dataclass(frozen=True)
class ViaductModel:
    """The viaduct of ``n_spans`` spans with the modes of ``unit`` (one span) in each.

    Read like a ``BridgeModel`` where the solver needs it (length, span length, section,
    track geometry); the modal quantities (frequencies, labels) are one span's.
    """

    unit: BridgeModel
    n_spans: int
    monitor_spans: tuple[int, ...]  # 0-based spans with midspan outputs, in output order
    window: bool  # integrate a window of spans (False: every span at every step)

    @property
    def span_length(self) -> float:
        return float(self.unit.span_length)

    @property
    def length(self) -> float:
        return self.n_spans * self.span_length

    @property
    def midspan_x(self) -> np.ndarray:
        return (np.asarray(self.monitor_spans) + 0.5) * self.span_length

    def __getattr__(self, name):  # frequencies_hz, mode_labels, section, track geometry, ...
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.unit, name)

    def summary(self, n_modes: int | None = None) -> dict:
        out = self.unit.summary(n_modes)
        out.update(n_spans=self.n_spans, length_m=self.length, modal_basis="span",
                   modes_per_span=True)
        return out


def check_viaduct(cfg: BridgeConfig) -> None:
    """Refuse what the per-span basis cannot hold."""
    if cfg.n_modes > 6 * cfg.elements_per_span - 1 + 2 * 6 * cfg.pier.n_elements:
        raise ValueError(f"n_modes = {cfg.n_modes}: with modal_basis='span' it counts the "
                         f"modes of one span on half piers, at most "
                         f"{6 * cfg.elements_per_span - 1 + 12 * cfg.pier.n_elements}")


@lru_cache(maxsize=16)
def viaduct_model(cfg: BridgeConfig) -> ViaductModel:
    """The ``ViaductModel`` of ``cfg`` (``modal_basis='span'``), cached per config."""
    check_viaduct(cfg)
    unit = frame_model(cfg, unit=True)
    mon = tuple(range(cfg.n_spans)) if cfg.monitor_spans is None else tuple(
        k - 1 for k in cfg.monitor_spans)
    return ViaductModel(unit=unit, n_spans=cfg.n_spans, monitor_spans=mon, window=cfg.window)


def window_slots(span_length: float, axle_span: float, step_travel: float, n_spans: int) -> int:
    """Spans the window holds: every span a coordinate is on, from the one the rearmost
    coordinate has not left yet to the one the front has reached, one step ahead."""
    need = int(math.floor((axle_span + step_travel) / span_length)) + 2
    return min(need, n_spans)


def free_map(omega: np.ndarray, cdamp: np.ndarray, dt: float) -> np.ndarray:
    """(n, 2, 2): the average-acceleration step of each free mode, (q, q') -> (q, q') one
    ``dt`` later (the trapezoidal rule on q' = v, v' = -c v - w^2 q)."""
    n = omega.size
    out = np.empty((n, 2, 2))
    eye = np.eye(2)
    for j in range(n):
        S = np.array([[0.0, 1.0], [-omega[j] ** 2, -cdamp[j]]])
        out[j] = np.linalg.solve(eye - 0.5 * dt * S, eye + 0.5 * dt * S)
    return out


def map_power(R: np.ndarray, k: int) -> np.ndarray:
    """``R[j]^k`` for each 2x2 map in closed form (Cayley-Hamilton: R^k = a_k R + b_k I
    with the powers of R's eigenvalues)."""
    out = np.empty_like(R)
    eye = np.eye(2)
    for j in range(R.shape[0]):
        tr = R[j, 0, 0] + R[j, 1, 1]
        det = R[j, 0, 0] * R[j, 1, 1] - R[j, 0, 1] * R[j, 1, 0]
        disc = complex(tr * tr - 4.0 * det)
        l1 = 0.5 * (tr + np.sqrt(disc))
        l2 = 0.5 * (tr - np.sqrt(disc))
        if abs(l1 - l2) > 1e-12 * max(abs(l1), 1e-300):
            a = (l1**k - l2**k) / (l1 - l2)
            b = -l1 * l2 * (l1 ** (k - 1) - l2 ** (k - 1)) / (l1 - l2)
        else:  # a double eigenvalue (critical damping)
            a = k * l1 ** (k - 1)
            b = -(k - 1) * l1**k
        out[j] = (a * R[j] + b * eye).real
    return out


def parked_state(q: np.ndarray, qd: np.ndarray, R: np.ndarray, k: int) -> tuple:
    """Modal displacement and velocity ``k`` steps after (q, qd) of free vibration."""
    P = map_power(R, k)
    return (P[:, 0, 0] * q + P[:, 0, 1] * qd, P[:, 1, 0] * q + P[:, 1, 1] * qd)


def no_window(n_grp: int) -> dict:
    """The kernel's window fields of a bridge without window (``limenv.sim.kernel``)."""
    return dict(win_slots=0, win_park=0, win_n_spans=0, win_span_len=1.0, win_rear=0.0,
                win_front=0.0, win_nv=0, win_cols=np.zeros((0, 0), dtype=np.int64),
                win_gvert=np.zeros(n_grp, dtype=np.int64), win_R=np.zeros((0, 2, 2)),
                win_cdamp=np.zeros(0), win_w2=np.zeros(0), win_mid=np.zeros((2, 0)),
                win_mon=np.zeros(0, dtype=np.int64))


def slot_columns(n_slots: int, nv: int, m: int) -> np.ndarray:
    """(W, m) columns of slot r's modes (one span's, its nv vertical-only ones first): the
    vertical-only modes of slots W-1 .. 0, then the others of slots W-1 .. 0, so that the
    modes of slots 0 .. k-1 end each block."""
    cols = np.empty((n_slots, m), dtype=np.int64)
    no = m - nv
    for r in range(n_slots):
        cols[r, :nv] = (n_slots - 1 - r) * nv + np.arange(nv)
        cols[r, nv:] = n_slots * nv + (n_slots - 1 - r) * no + np.arange(no)
    return cols


def kernel_window(bridge: ViaductModel, keep: np.ndarray, comp_start: np.ndarray,
                  rear: float, front: float, max_travel: float, dt: float, a0: float,
                  a1: float) -> dict:
    """The kernel's bridge fields of a viaduct (``limenv.sim.kernel.SharedModel``): the modal
    vector of the window's slots, the shape table of the window's spans (positions from the
    window's start) and the window.

    ``keep``, ``comp_start``: one span's modes the solver keeps (vertical-only ones first)
    and each track component's first one; ``rear``, ``front``: the train's rearmost and
    foremost coordinate from the front axle [m]; ``max_travel``: the longest step [m].
    """
    unit = bridge.unit
    n_spans = bridge.n_spans
    L = bridge.span_length
    m = keep.size
    nv = int(comp_start[0])
    W = (window_slots(L, front - rear, max_travel, n_spans) if bridge.window else n_spans)
    cols = slot_columns(W, nv, m)
    n = W * m
    omega = np.asarray(unit.omega)[keep]
    cdamp = np.asarray(unit.modal_damping)[keep]
    unit_shape = np.asarray(unit.track_table.coef)[:, :, keep, :].transpose(0, 1, 3, 2)
    n_e = unit_shape.shape[0]
    shape = np.zeros((W * n_e, 3, 4, n))
    for r in range(W):
        shape[r * n_e:(r + 1) * n_e, :, :, cols[r]] = unit_shape
    mid1 = np.asarray(unit.midspan_shapes)[0][:, keep]
    mon = np.asarray(bridge.monitor_spans, dtype=np.int64)
    tile = np.empty(n)
    tile_c = np.empty(n)
    for r in range(W):
        tile[cols[r]] = omega
        tile_c[cols[r]] = cdamp
    return dict(
        diag_a=a0 + a1 * tile_c + tile**2, cdamp=tile_c, omega2=tile**2,
        shape=np.ascontiguousarray(shape), elem_len=float(unit.track_table.element_length),
        bridge_len=float(bridge.length), midspan=np.zeros((mon.size, 2, n)),
        comp_start=np.array([W * nv, W * nv, 0], dtype=np.int64),
        win_slots=W, win_park=int(bridge.window), win_n_spans=n_spans, win_span_len=L,
        win_rear=float(rear), win_front=float(front), win_nv=nv, win_cols=cols,
        win_R=free_map(omega, cdamp, dt), win_cdamp=cdamp.copy(), win_w2=omega**2,
        win_mid=np.ascontiguousarray(mid1), win_mon=mon)


def span_states(shared, state, b: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Modal displacement and velocity (n_spans, m) of every span of passage ``b`` at its
    current time, from the kernel's arrays (``BatchSimulator.shared``, ``.state``): the
    window's slots as integrated, a parked span's state carried from its parking to now in
    closed form (``parked_state``), the spans ahead at rest."""
    if shared.win_slots == 0:
        raise ValueError("span_states needs a viaduct of per-span modes "
                         "(BridgeConfig(modal_basis='span'))")
    n_spans, m = shared.win_n_spans, shared.win_R.shape[0]
    q = np.zeros((n_spans, m))
    qd = np.zeros((n_spans, m))
    lo = int(state.win_lo[b, 0])
    t = float(state.t[b])
    for s in range(n_spans):
        if s < lo:
            k = int(round((t - float(state.park_t[b, s])) / shared.dt))
            q[s], qd[s] = parked_state(state.park_q[b, s], state.park_qd[b, s],
                                       shared.win_R, k)
        elif s < lo + shared.win_slots:
            cols = shared.win_cols[s - lo]
            q[s], qd[s] = state.q[b, cols], state.qd[b, cols]
    return q, qd
