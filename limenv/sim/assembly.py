"""Arrays of the compiled step, assembled once from the bridge, car and LIM models.

This is the only place where the condensation constants of ``limenv.sim.kernel`` are
formed; see that module's docstring for the symbols.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from limenv.bridge.model import track_coupling
from limenv.bridge.viaduct import ViaductModel, kernel_window, no_window
from limenv.sim.config import LIM_TOL, MAX_SPEED_KMH
from limenv.sim.contacts import ContactModel
from limenv.sim.curve import CurveGrid, curve_table
from limenv.sim.kernel import KernelState, PassageModel, SharedModel, Workspace, make_workspace


@dataclass(frozen=True)
class Newmark:
    """Average-acceleration constants for the step ``dt`` [s]."""

    dt: float

    @property
    def a0(self) -> float:
        return 4.0 / self.dt**2

    @property
    def a1(self) -> float:
        return 2.0 / self.dt

    @property
    def a2(self) -> float:
        return 4.0 / self.dt


def coupled_modes(track_coef: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The modes with amplitude on the track line, ordered with the purely vertical ones
    first, and for each track component the first of them with amplitude in it.

    Lateral and roll coordinates then touch only the tail of the modal vector, so the
    step skips the exactly-zero products of vertical modes with lateral coordinates.
    """
    coupled, lateral_or_roll = track_coupling(track_coef)
    vertical_only = np.flatnonzero(coupled & ~lateral_or_roll)
    others = np.flatnonzero(coupled & lateral_or_roll)
    keep = np.concatenate([vertical_only, others])
    nv = vertical_only.size
    comp_start = np.array([nv, nv, 0], dtype=np.int64)  # lateral, roll, vertical
    return keep, comp_start


def sparsity(mats) -> tuple[np.ndarray, np.ndarray]:
    """Column pattern of the union of the nonzeros of ``mats`` (arrays (..., rows, cols)
    whose leading axes, e.g. the batch, are merged): per row the count and the indices."""
    nz = np.zeros(mats[0].shape[-2:], dtype=bool)
    for a in mats:
        nz |= (np.asarray(a) != 0).reshape((-1,) + nz.shape).any(axis=0)
    rows, cols_n = nz.shape
    count = nz.sum(axis=1).astype(np.int64)
    cols = np.zeros((rows, cols_n), dtype=np.int64)
    for k in range(rows):
        idx = np.flatnonzero(nz[k])
        cols[k, :idx.size] = idx
    return count, cols


def coupling_groups(t_count, t_cols, t2_count, t2_cols, iface_comp, comp_start):
    """The coordinates coupled through T0, T1, T2 in groups of 4 with the same first mode,
    padded with -1, and per group the union of their coupled coordinates (T0|T1 and T2)
    and the first mode of those. The step adds the four rank-one terms of a group in one
    sweep over the modal matrix."""
    ni = len(t_count)
    start = np.asarray(comp_start)[np.asarray(iface_comp)]
    coupled = [k for k in range(ni) if t_count[k] + t2_count[k] > 0]
    groups = []
    for s in sorted({int(start[k]) for k in coupled}):
        members = [k for k in coupled if start[k] == s]
        groups += [members[i:i + 4] for i in range(0, len(members), 4)]
    n_grp = len(groups)
    grp = np.full((n_grp, 4), -1, dtype=np.int64)
    cols = np.zeros((n_grp, ni), dtype=np.int64)
    count = np.zeros(n_grp, dtype=np.int64)
    cols2 = np.zeros((n_grp, ni), dtype=np.int64)
    count2 = np.zeros(n_grp, dtype=np.int64)
    h0 = np.zeros(n_grp, dtype=np.int64)
    for g, members in enumerate(groups):
        grp[g, :len(members)] = members
        u01 = sorted({int(t_cols[k, p]) for k in members for p in range(t_count[k])})
        u2 = sorted({int(t2_cols[k, p]) for k in members for p in range(t2_count[k])})
        cols[g, :len(u01)] = u01
        count[g] = len(u01)
        cols2[g, :len(u2)] = u2
        count2[g] = len(u2)
        h0[g] = min(int(start[l]) for l in u01 + u2)
    return grp, cols, count, cols2, count2, h0


def carbody_observation_rows(car, bogie_x: float) -> np.ndarray:
    """Rows mapping u'' to car-body accelerations: vertical at (centre, front bogie,
    rear bogie), then lateral at the same points (car-body centre of gravity height).

    A point at offset x moves vertically by z - x*pitch and laterally by y + x*yaw.
    Vehicles without a car body of 5 DOF (test vehicles) get an empty map.
    """
    names = list(car.dof_names)
    needed = ["car body y", "car body yaw", "car body z", "car body pitch"]
    if not all(n in names for n in needed):
        return np.zeros((0, len(names)))
    iy, iyaw, iz, ip = (names.index(n) for n in needed)
    rows = np.zeros((6, len(names)))
    for p, x in enumerate((0.0, bogie_x, -bogie_x)):
        rows[p, iz] = 1.0
        rows[p, ip] = -x
        rows[3 + p, iy] = 1.0
        rows[3 + p, iyaw] = x
    return rows


PLATE_STATION_STEP = 0.05  # [m] largest spacing of the plate's stations along the motor
PLATE_COLUMNS = ("zbar", "sbar", "thetabar", "vertical", "roll")


def _irregular_coordinates(car, plate_follows_track: bool) -> np.ndarray:
    """Per interface coordinate: 1 the wheelset table, 2 the plate table, 0 neither."""
    flags = np.asarray(car.iface_irregular, dtype=np.int64).copy()
    if plate_follows_track and len(car.motor_iface):
        flags[np.asarray(car.motor_iface).ravel()] = 2
    return flags


def plate_stations(length: float, step: float = PLATE_STATION_STEP) -> np.ndarray:
    """Equally spaced stations over a motor of ``length`` [m], ends included, at most
    ``step`` apart (x from the motor centre)."""
    n = int(np.ceil(length / step - 1e-9)) + 1
    return np.linspace(-0.5 * length, 0.5 * length, max(n, 2))


def plate_table(track: np.ndarray, dx: float, length: float) -> np.ndarray:
    """The reaction plate's table on the grid of a wheelset table (``track``: (n, 3, 3),
    value and derivatives of lateral, roll and vertical; only the values are used).

    The plate lies on the sleepers: it takes the track's geometry, ``track`` being the
    irregularity without the railhead's short-wave component (``BatchSimulator``). The
    LIM force law (paper Eqs. 1-3) integrates a gap linear over the footprint; the plate's
    shape under the motor of ``length`` centred at x enters it as its least-squares plane,

        zbar(x) = (1/L) int r(x + xi) dxi,   sbar(x) = int xi r(x + xi) dxi / int xi^2 dxi

    over xi in [-L/2, L/2] (r the vertical profile), and the footprint's mean roll
    ``thetabar``. The plane keeps the gap's mean and first moment along the motor, so the
    force and the pitch moment of a density linear in the gap are exact and a quadratic
    density's error is f''/2 times the mean square of the profile's deviation from the plane
    (0.4 % of the force for 1 mm RMS, f of limenv.lim). A tangent plane at the centre
    instead extrapolates the local slope over +-L/2: a 0.05 mm wave of 0.3 m tilts it by
    1.0 mrad and lowers its end by 1.26 mm. The clearance is taken over the shape itself
    (``limenv.sim.stages.lim.plate_clearance``), so the table also holds the vertical
    profile and roll. Columns ``PLATE_COLUMNS``: zbar, sbar, thetabar, r, theta; the
    integrals by the trapezoidal rule on stations ``dx`` apart or closer, the profile linear
    between its grid points."""
    track = np.asarray(track, dtype=float)
    n = track.shape[0]
    x = np.arange(n) * dx
    xi = plate_stations(length, min(dx, PLATE_STATION_STEP))
    w = np.full(xi.size, xi[1] - xi[0])
    w[[0, -1]] *= 0.5  # trapezoid weights
    out = np.zeros((n, 5))
    out[:, 3] = track[:, 2, 0]
    out[:, 4] = track[:, 1, 0]
    for xij, wj in zip(xi, w, strict=True):
        z = np.interp(x + xij, x, out[:, 3])
        out[:, 0] += wj * z
        out[:, 1] += wj * xij * z
        out[:, 2] += wj * np.interp(x + xij, x, out[:, 4])
    out[:, 0] /= w.sum()
    out[:, 1] /= float(np.sum(w * xi * xi))
    out[:, 2] /= w.sum()
    return out


def condense_car(car, nm: Newmark, speed: float, contact: ContactModel) -> dict:
    """Constant condensation matrices of one car at one speed; under the key ``contact``
    the ``Passage`` fields of its wheel-rail ``contact`` model."""
    Khat = car.K + nm.a0 * car.M + nm.a1 * car.C
    Khat_inv = np.linalg.inv(Khat)
    P_K = Khat_inv @ car.K_uw
    P_C = Khat_inv @ car.C_uw
    Q = car.K_uw.T + nm.a1 * car.C_uw.T
    S_K = car.K_ww - Q @ P_K
    S_C = car.C_ww - Q @ P_C
    dofs = np.asarray(car.motor_dofs, dtype=np.int64).reshape(-1, 3)
    # the step applies these column by column (the loops then run along contiguous rows)
    QKB = (Q @ Khat_inv[:, dofs.ravel()]).T.reshape(dofs.shape[0], 3, Q.shape[0])
    KB = Khat_inv[:, dofs.ravel()].T.reshape(dofs.shape[0], 3, Khat.shape[0])
    return {
        "contact": contact.condense(car, Khat_inv, Q, speed),
        "QKB": QKB, "KB": KB,
        "Khat_inv": Khat_inv, "M": car.M, "C": car.C, "K_uw": car.K_uw, "C_uw": car.C_uw,
        "P_K": P_K.T, "P_C": P_C.T, "Q": Q, "C_wu": car.C_uw.T.copy(),
        "K_ww": car.K_ww, "C_ww": car.C_ww, "M_ww": car.M_ww,
        "T0": S_K + nm.a1 * S_C + nm.a0 * car.M_ww,
        "T1": speed * (S_C + 2.0 * nm.a1 * car.M_ww),
        "T2": speed**2 * car.M_ww,
        "f_static": car.f_static, "B_act": car.actuator_B,
        "P_static": np.asarray(car.static_wheel_loads, dtype=float).reshape(-1, 2),
    }


def build_kernel_model(
    bridge,
    cars: Sequence,
    speeds: Sequence[float],
    x_front0: Sequence[float],
    irr_tables: Sequence[np.ndarray],
    irr_x0: Sequence[float],
    irr_dx: float,
    car_offsets: np.ndarray,
    lim,
    dt: float,
    actuator_tau: float,
    contact: ContactModel,
    lim_tol: float = LIM_TOL,
    lim_maxit: int = 20,
    plate_follows_track: bool = True,
    curve: CurveGrid | None = None,
    vehicles: Sequence | None = None,
    tilt_gravity: bool = False,
    plate_tables: Sequence[np.ndarray] | None = None,
) -> tuple[SharedModel, PassageModel, np.ndarray, tuple]:
    """Kernel arrays for a batch of simulations (one entry per simulation in ``cars``,
    ``speeds``, ``x_front0``, ``irr_tables``) on the wheel-rail ``contact``. Returns what
    the passages share, what is their own, the indices of the bridge modes the solver
    keeps, and the contact's ``Shared`` and ``Passage`` tuples.

    ``plate_follows_track``: the reaction plate sits on the same sleepers as the rails, so
    it shares the track's vertical profile and cross-level; without it the plate moves with
    the deck only (paper Eq. 2 read literally) and the whole rail irregularity enters the
    magnetic gap. ``tilt_gravity``: the wheels' lateral forces are written in the plane of
    the rails (``limenv.sim.stages.outputs.track_plane_wheel_outputs``). ``plate_tables``:
    per simulation the reaction plate's table (``plate_table``, on the grid of its
    ``irr_tables``; default the plate tables of ``irr_tables``).

    ``curve``: the alignment and its grid of car-centre positions (``limenv.sim.curve``),
    with the ``vehicles`` (``VehicleConfig`` per passage) whose geometry it needs; None on
    straight track.
    """
    nm = Newmark(dt)
    keep, comp_start = coupled_modes(bridge.track_table.coef)
    omega = np.asarray(bridge.omega)[keep]
    cdamp = np.asarray(bridge.modal_damping)[keep]
    modal = dict(
        diag_a=nm.a0 + nm.a1 * cdamp + omega**2,
        cdamp=cdamp,
        omega2=omega**2,
        # coefficient index before the mode index: the step's loops run over modes
        shape=np.ascontiguousarray(bridge.track_table.coef[:, :, keep, :].transpose(0, 1, 3, 2)),
        elem_len=float(bridge.track_table.element_length),
        bridge_len=float(bridge.length),
        midspan=np.ascontiguousarray(np.asarray(bridge.midspan_shapes)[:, :, keep]),
        comp_start=comp_start)
    if isinstance(bridge, ViaductModel):
        iface = np.asarray(cars[0].iface_offset, dtype=float)
        offs = np.asarray(car_offsets, dtype=float)
        modal = kernel_window(bridge, keep, comp_start, float(offs.min() + iface.min()),
                              float(offs.max() + iface.max()), MAX_SPEED_KMH / 3.6 * dt,
                              dt, nm.a0, nm.a1)
        comp_start = modal["comp_start"]
    per = [condense_car(car, nm, v, contact) for car, v in zip(cars, speeds, strict=True)]
    stacked = {k: np.ascontiguousarray(np.stack([p[k] for p in per])) for k in per[0]
               if k != "contact"}
    # the step loops only over the nonzeros of the (sparse) car matrices
    t_count, t_cols = sparsity([stacked["T0"], stacked["T1"]])
    t2_count, t2_cols = sparsity([stacked["T2"]])
    iface_comp = np.asarray(cars[0].iface_component, dtype=np.int64)
    grp, grp_cols, grp_count, grp_cols2, grp_count2, grp_h0 = coupling_groups(
        t_count, t_cols, t2_count, t2_cols, iface_comp, comp_start)
    if "win_slots" not in modal:
        modal.update(no_window(grp.shape[0]))
    else:  # the groups whose coupled coordinates include vertical ones
        modal["win_gvert"] = np.array(
            [int(any(iface_comp[c] == 2 for c in (*grp_cols[g, :grp_count[g]],
                                                  *grp_cols2[g, :grp_count2[g]])))
             for g in range(grp.shape[0])], dtype=np.int64)
    uu_count, uu_cols = sparsity([stacked["M"], stacked["C"]])
    uw_count, uw_cols = sparsity([stacked["K_uw"], stacked["C_uw"]])
    wu_count, wu_cols = sparsity([stacked["Q"], stacked["C_wu"]])
    ww_count, ww_cols = sparsity([stacked["K_ww"], stacked["C_ww"], stacked["M_ww"]])
    car0 = cars[0]
    motor_x = float(np.max(np.abs(car0.iface_offset[car0.motor_iface[:, 0]]))) if len(
        car0.motor_iface) else 0.0
    kp = lim.kernel_params()
    shared = SharedModel(
        t_count=t_count,
        t_cols=t_cols,
        t2_count=t2_count,
        t2_cols=t2_cols,
        grp=grp, grp_cols=grp_cols, grp_count=grp_count, grp_cols2=grp_cols2,
        grp_count2=grp_count2, grp_h0=grp_h0,
        uu_count=uu_count, uu_cols=uu_cols, uw_count=uw_count, uw_cols=uw_cols,
        wu_count=wu_count, wu_cols=wu_cols, ww_count=ww_count, ww_cols=ww_cols,
        iface_comp=iface_comp,
        iface_off=np.asarray(car0.iface_offset, dtype=float),
        iface_irr=_irregular_coordinates(car0, plate_follows_track),
        car_off=np.asarray(car_offsets, dtype=float),
        motor_dofs=np.asarray(car0.motor_dofs, dtype=np.int64).reshape(-1, 3),
        motor_iface=np.asarray(car0.motor_iface, dtype=np.int64).reshape(-1, 2),
        ws_iface=np.asarray(car0.wheelset_iface, dtype=np.int64).reshape(-1, 3),
        obs_rows=carbody_observation_rows(car0, motor_x),
        half_spacing=float(car0.contact_half_spacing),
        lim_params=kp,
        lim_f0=float(lim.design_force),
        lim_z0=float(lim.design_gap),
        lim_half_len=0.5 * float(lim.motor_length),
        lim_half_wid=0.5 * float(lim.motor_width),
        min_clearance=float(lim.min_clearance),
        lim_tol=float(lim_tol),
        lim_maxit=int(lim_maxit),
        irr_dx=float(irr_dx),
        tilt_gravity=int(bool(tilt_gravity)),
        plate_xi=(plate_stations(float(lim.motor_length)) if plate_follows_track
                  and len(car0.motor_iface) else np.zeros(0)),
        dt=float(dt), a0=nm.a0, a1=nm.a1, a2=nm.a2,
        lag_coef=1.0 if actuator_tau <= 0.0 else float(-np.expm1(-dt / actuator_tau)),
        **modal,
        curved=int(curve is not None),
        curve_x0=0.0 if curve is None else float(curve.x0),
        curve_dx=1.0 if curve is None else float(curve.dx),
    )
    obs_rows = shared.obs_rows
    if curve is None:
        width = (car0.n_free + car0.n_iface + len(car0.wheelset_offset) + obs_rows.shape[0]
                 + car0.actuator_B.shape[1])
        tables = [np.zeros((2, width))] * len(cars)
    else:
        tables = [curve_table(car, cfg, curve, v, p["Khat_inv"], p["Q"], obs_rows)
                  for car, cfg, v, p in zip(cars, vehicles, speeds, per, strict=True)]
    passages = PassageModel(
        speed=np.asarray(speeds, dtype=float),
        x_front0=np.asarray(x_front0, dtype=float),
        irr=np.ascontiguousarray(np.stack(irr_tables)),
        irr_x0=np.asarray(irr_x0, dtype=float),
        curve=np.ascontiguousarray(np.stack(tables)),
        plate=np.ascontiguousarray(np.stack(
            [plate_table(t, irr_dx, float(lim.motor_length)) for t in irr_tables]
            if plate_tables is None else plate_tables)),
        **stacked,
    )
    contact_arrays = (contact.shared(car0), contact.stack([p["contact"] for p in per]))
    return shared, passages, keep, contact_arrays


def initial_state(shared: SharedModel, passages: PassageModel, n_cars: int) -> KernelState:
    """Cars in static equilibrium on the rigid approach track, bridge at rest."""
    B = passages.speed.shape[0]
    n = shared.diag_a.shape[0]
    nf = passages.M.shape[1]
    na = passages.B_act.shape[2]
    n_motor = shared.motor_dofs.shape[0]
    z = np.zeros
    lim_w = z((B, n_cars, n_motor, 2))
    lim_w[..., 0] = shared.lim_f0
    return KernelState(
        q=z((B, n)), qd=z((B, n)), qdd=z((B, n)),
        u=z((B, n_cars, nf)), ud=z((B, n_cars, nf)), udd=z((B, n_cars, nf)),
        t=z(B), f_act=z((B, n_cars, na)), lim_u=z((B, n_cars, n_motor, 3)), lim_w=lim_w,
        status=z(B, dtype=np.int64), win_lo=z((B, 1), dtype=np.int64),
        park_q=z((B, shared.win_n_spans, shared.win_R.shape[0])),
        park_qd=z((B, shared.win_n_spans, shared.win_R.shape[0])),
        park_t=z((B, shared.win_n_spans)),
        win_cs=np.tile(shared.comp_start, (B, 1)), win_h0=np.tile(shared.grp_h0, (B, 1)),
    )


def workspace_for(shared: SharedModel, passages: PassageModel, n_cars: int) -> Workspace:
    return make_workspace(passages.speed.shape[0], shared.diag_a.shape[0], n_cars,
                          passages.M.shape[1], shared.iface_comp.shape[0],
                          shared.ws_iface.shape[0])
