"""The solver as the environment sees it: an opaque handle, one compiled advance call and
named views of the state.

``SolverHandle(batch)`` owns a ``BatchSimulator``'s solver tuples (``tuples``, handed as
they are to compiled code, which passes them on to the accessors below) and offers:

- named read-only views of the state: the car DOF displacements, velocities and
  accelerations, the actuator forces, the bridge modal coordinates and velocities, the
  train speeds and the status of every passage;
- the constants an environment scales by: the LIM's design gap and force-law parameters,
  the static wheel loads, the track-line mode shapes, the passages' start position;
- the track ahead (``track_irregularity``: the solver's own irregularity table,
  interpolated as the solver interpolates it);
- the one mutation an environment needs beside the controls, a passage's vehicle
  (``set_vehicle_parameters``);
- the physics steps: ``advance`` (compiled, serial, called from the environment's own
  compiled step with ``tuples``) and ``advance_parallel`` (from Python, over the CPU
  cores).

The compiled accessors (``advance``, ``observation_sources``, ``passage_status``) are the
only code outside ``limenv.sim`` that the solver's field names reach: a compiled caller
holds the solver tuples as one argument and reads nothing of them itself.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from limenv.compiled import FastCall
from limenv.sim.kernel import STATUS_OK, advance_passage, step_batch_parallel

__all__ = ["STATUS_OK", "SolverHandle", "advance", "observation_sources", "passage_status",
           "table_values"]

# the sparse patterns of the compiled car matrices: (matrices, count and column fields)
CAR_PATTERNS = ((("T0", "T1"), "t_count", "t_cols"), (("T2",), "t2_count", "t2_cols"),
                (("M", "C"), "uu_count", "uu_cols"), (("K_uw", "C_uw"), "uw_count", "uw_cols"),
                (("Q", "C_wu"), "wu_count", "wu_cols"),
                (("K_ww", "C_ww", "M_ww"), "ww_count", "ww_cols"))


# -- compiled accessors (the solver tuples as one argument) --------------------------------

@njit(cache=True, inline="always")
def advance(solver, currents, forces, n_steps, out, done):
    """Every passage ``b`` of the batch ``n_steps[b]`` physics steps on, serially
    (``limenv.sim.kernel.advance_passage``): ``solver`` the handle's ``tuples``; currents
    (B, n_motors) I/I0, forces (B, n_actuators) actuator commands [N], out (B, R, width)
    the output rows, done (B,) the steps taken."""
    m, p, st, ws, lay, cs, cp, cst, cw = solver
    for b in range(done.shape[0]):
        done[b] = advance_passage(m, p, st, ws, (cs, cp, cst, cw), b, currents[b], forces[b],
                                  n_steps[b], out[b], lay)


@njit(cache=True, inline="always")
def observation_sources(solver):
    """(displacements, velocities, accelerations of the car DOF (B, n_cars, nf), actuator
    forces (B, n_cars, na), modal coordinates and velocities (B, n), train speeds (B,)) of
    the handle's ``tuples``, the arrays themselves."""
    st = solver.state
    return st.u, st.ud, st.udd, st.f_act, st.q, st.qd, solver.passages.speed


@njit(cache=True, inline="always")
def passage_status(solver, b):
    """Status code of passage ``b`` (``limenv.sim.STATUS_TEXT``)."""
    return solver.state.status[b]


# -- the track ahead -----------------------------------------------------------------------

def table_values(irr: np.ndarray, x0: np.ndarray, dx: float, x: np.ndarray,
                 rows: np.ndarray | None = None) -> np.ndarray:
    """Irregularity values (R, P, 3 table components) at positions ``x`` (R, P) from the
    tables ``irr[rows]`` (of ``irr`` (B, n_grid, 3, 3); default every row) starting at
    ``x0[rows]`` with spacing ``dx``: the solver's cubic Hermite interpolation of (value,
    slope), clamped at the table ends."""
    rows = np.arange(irr.shape[0]) if rows is None else rows
    n = irr.shape[1]
    p = np.clip((x - x0[rows, None]) / dx, 0.0, n - 1.0)
    i = np.minimum(p.astype(np.int64), n - 2)  # p >= 0: the floor
    s = (p - i)[..., None]
    s2 = s * s
    b = rows[:, None]
    lo, hi = irr[b, i], irr[b, i + 1]  # (B, P, 3 components, value / slope / curvature)
    return ((2 * s2 * s - 3 * s2 + 1) * lo[..., 0] + (s2 * s - 2 * s2 + s) * dx * lo[..., 1]
            + (3 * s2 - 2 * s2 * s) * hi[..., 0] + (s2 * s - s2) * dx * hi[..., 1])


def _read_only(a: np.ndarray) -> np.ndarray:
    view = a.view()
    view.flags.writeable = False
    return view


class SolverHandle:
    """The solver of a ``BatchSimulator`` behind a small contract (module docstring)."""

    def __init__(self, batch):
        self._batch = batch
        self.tuples = batch.solver  # opaque: for compiled code and this module's accessors
        self._parallel = FastCall(step_batch_parallel)
        self._patterns = None

    # -- sizes and constants -------------------------------------------------------------

    @property
    def motors_per_car(self) -> int:
        return int(self.tuples.shared.motor_dofs.shape[0])

    @property
    def actuators_per_car(self) -> int:
        return int(self.tuples.passages.B_act.shape[2])

    @property
    def n_modes(self) -> int:
        """Bridge modes the solver keeps."""
        return int(self.tuples.shared.diag_a.shape[0])

    @property
    def design_gap(self) -> float:
        """The LIM's design gap [m]."""
        return float(self.tuples.shared.lim_z0)

    @property
    def lim_parameters(self) -> np.ndarray:
        """The LIM force law's parameters (``limenv.lim``), read-only."""
        return _read_only(self.tuples.shared.lim_params)

    @property
    def start_position(self) -> float:
        """Front-axle position at the start of a passage [m]."""
        return float(self._batch.x_front0)

    @property
    def irregularity_step(self) -> float:
        """Spacing of the irregularity table [m]."""
        return float(self.tuples.shared.irr_dx)

    @property
    def mode_shape_coefficients(self) -> np.ndarray:
        """(n_elem, 3, 4, n_modes) cubic coefficients of the modes' track-line shapes in
        each element's local coordinate, read-only."""
        return _read_only(self.tuples.shared.shape)

    @property
    def element_length(self) -> float:
        """Length of a track-line element of the mode shapes [m]."""
        return float(self.tuples.shared.elem_len)

    @property
    def static_wheel_loads(self) -> np.ndarray:
        """(B, n_wheelsets, 2) static wheel loads of each passage [N], read-only."""
        return _read_only(self.tuples.passages.P_static)

    # -- the state (read-only views; the arrays the solver steps) --------------------------

    @property
    def displacements(self) -> np.ndarray:
        """(B, n_cars, nf) car DOF displacements from static equilibrium."""
        return _read_only(self.tuples.state.u)

    @property
    def velocities(self) -> np.ndarray:
        return _read_only(self.tuples.state.ud)

    @property
    def accelerations(self) -> np.ndarray:
        return _read_only(self.tuples.state.udd)

    @property
    def actuator_forces(self) -> np.ndarray:
        """(B, n_cars, na) actuator forces after the lag [N]."""
        return _read_only(self.tuples.state.f_act)

    @property
    def modal_displacements(self) -> np.ndarray:
        """(B, n_modes) bridge modal coordinates."""
        return _read_only(self.tuples.state.q)

    @property
    def modal_velocities(self) -> np.ndarray:
        return _read_only(self.tuples.state.qd)

    @property
    def train_speeds(self) -> np.ndarray:
        """(B,) train speed of each passage [m/s]."""
        return _read_only(self.tuples.passages.speed)

    @property
    def status(self) -> np.ndarray:
        """(B,) int64 status code of each passage."""
        return _read_only(self.tuples.state.status)

    # -- the track ahead -------------------------------------------------------------------

    def track_irregularity(self, x: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """(len(rows), P, 3) wheelset irregularity table values (lateral, roll, vertical
        components) of passages ``rows`` at positions ``x`` (len(rows), P) [m]
        (``table_values``)."""
        p = self.tuples.passages
        return table_values(p.irr, p.irr_x0, self.irregularity_step, x, rows)

    # -- mutation --------------------------------------------------------------------------

    def set_vehicle_parameters(self, b: int, scenario) -> None:
        """Passage ``b`` takes ``scenario``'s vehicle (the batch's scenario with other
        vehicle parameters; ``BatchSimulator.load_car``). RuntimeError when the vehicle
        fills an entry of the car matrices outside the sparse pattern the batch was built
        with (the car must stay symmetric)."""
        if self._patterns is None:
            self._patterns = self._allowed()
        self._batch.load_car(b, scenario)
        model = self.tuples.passages
        for names, mask in self._patterns:
            for name in names:
                if np.any((getattr(model, name)[b] != 0.0) & ~mask):
                    raise RuntimeError(f"the drawn vehicle fills entries of {name} outside "
                                       "the sparse pattern the batch was built with")

    def _allowed(self) -> list[tuple[tuple[str, ...], np.ndarray]]:
        shared, passages = self.tuples.shared, self.tuples.passages
        out = []
        for names, count_field, cols_field in CAR_PATTERNS:
            count, cols = getattr(shared, count_field), getattr(shared, cols_field)
            mask = np.zeros(getattr(passages, names[0]).shape[1:], dtype=bool)
            for k in range(count.size):
                mask[k, cols[k, :count[k]]] = True
            out.append((names, mask))
        return out

    # -- stepping --------------------------------------------------------------------------

    def advance_parallel(self, currents: np.ndarray, forces: np.ndarray, n_steps: np.ndarray,
                         out: np.ndarray, done: np.ndarray) -> None:
        """``advance`` with the passages spread over the CPU cores
        (``limenv.sim.kernel.step_batch_parallel``); the arrays as ``advance`` takes them."""
        self._parallel(*self.tuples, currents, forces, n_steps, out, done)
