"""Observation vectors of LimBridge-v0: which solver quantities, in which order, how scaled.

Every entry is ``(source value - offset) * scale`` of one element of a flat per-passage
source vector (the last output row of the step, then the mechanical state and the
controls, in the order of ``SourceLayout``; ``limenv.env._kernels.observe_passages`` reads
its elements in place from the solver's arrays, through ``limenv.sim.handle``'s named
views). Scales make the entries of order one on the paper case;
values are clipped to ``[-OBS_BOUND, OBS_BOUND]`` (non-finite ones after a numerical
failure become 0 or the bound) so that the observation space always contains them.
"""

from __future__ import annotations

import numpy as np

from limenv.sim.outputs import label_index
from limenv.vehicle import BODY_NAMES, MOTIONS

OBS_BOUND = 10.0  # bound of every scaled observation entry [-]

ACC_CARBODY = 1.0  # car-body acceleration scale [m/s^2]
ACC_BOGIE = 5.0  # bogie acceleration scale [m/s^2]
RATE_CARBODY = 0.01  # car-body roll and pitch rate scale [rad/s]
STROKE = 0.01  # secondary suspension stroke scale [m]
GAP = 0.004  # magnetic gap deviation scale [m] (half the 6-14 mm fit range)
SPEED = 100.0 / 3.6  # train speed scale [m/s] (100 km/h)
DISP = 0.01  # vehicle displacement scale [m] and rotation scale [rad]
VEL = 0.1  # vehicle velocity scale [m/s] and rate scale [rad/s]
DECK_DISP = 1e-3  # peak track-line displacement of a bridge mode [m]
DECK_VEL = 1e-2  # peak track-line velocity of a bridge mode [m/s]
POSITION_LABEL = "front axle position / bridge length"

N_DOF = len(BODY_NAMES) * len(MOTIONS)  # DOF of a car


class SourceLayout:
    """Offsets of the blocks of the flat source vector of one passage: the last output row
    (width), u, u', u'' (per car, ``n_dof`` each: 15 with rigid contact, 31 with 'hertz', 39 with 'creep'),
    actuator forces, motor current factors, q, q' (bridge modes) and the speed [m/s]."""

    BLOCKS = ("row", "u", "ud", "udd", "f_act", "current", "q", "qd", "speed")

    def __init__(self, width: int, n_cars: int, n_act: int, n_motors: int, n_modes: int,
                 n_dof: int = N_DOF):
        sizes = [("row", width), ("u", n_cars * n_dof), ("ud", n_cars * n_dof),
                 ("udd", n_cars * n_dof), ("f_act", n_act), ("current", n_motors),
                 ("q", n_modes), ("qd", n_modes), ("speed", 1)]
        self.offset = {}
        pos = 0
        for name, size in sizes:
            self.offset[name] = pos
            pos += size
        self.size = pos


class ObservationMap:
    """Selection, offsets and scales of the observation entries of one configuration
    (``sim`` the ``BatchSimulator``, ``solver`` its ``limenv.sim.SolverHandle``)."""

    def __init__(self, sim, solver, cfg, act_limits: np.ndarray):
        sc = sim.schema
        n_cars = cfg.scenario.n_cars
        nm = solver.motors_per_car
        na = solver.actuators_per_car
        n_modes = solver.n_modes
        # position of "<body> <motion>" among a car's DOF, in the solver's order
        index = {name: i for i, name in enumerate(sim.car.dof_names)}
        n_dof = len(index)  # the car's DOF: each car's block of u, u', u'' is this long

        def dof(body: str, motion: str) -> int:
            return index[f"{body} {motion}"]

        self.src = SourceLayout(sc.width, n_cars, n_cars * na, n_cars * nm, n_modes, n_dof)
        o = self.src.offset
        z0 = solver.design_gap
        entries: list[tuple[str, int, float, float]] = []

        def add(label, index, scale, offset=0.0):
            entries.append((label, index, offset, scale))

        def actuators(c):
            if cfg.controls_suspension:
                for a in range(na):
                    add(f"car {c} actuator force {a}", o["f_act"] + c * na + a,
                        1.0 / act_limits[c * na + a])
            if cfg.controls_motors:
                for k in range(nm):
                    add(f"car {c} motor {k} current", o["current"] + c * nm + k,
                        1.0 / cfg.current_delta, 1.0)

        if cfg.observation == "sensors":
            for c in range(n_cars):
                for direction in ("vertical", "lateral"):
                    for where in ("front", "rear"):
                        p = label_index("point", f"{direction}_{where}")
                        add(f"car {c} body {direction} acc {where}",
                            sc.column("carbody_acc", c, p), 1.0 / ACC_CARBODY)
                for motion in ("roll", "pitch"):
                    add(f"car {c} body {motion} rate",
                        o["ud"] + c * n_dof + dof("car body", motion), 1.0 / RATE_CARBODY)
                for where in ("front", "rear"):
                    for direction, motion in (("vertical", "z"), ("lateral", "y")):
                        add(f"car {c} {where} bogie {direction} acc",
                            o["udd"] + c * n_dof + dof(f"{where} bogie", motion), 1.0 / ACC_BOGIE)
                for a in range(na):
                    add(f"car {c} stroke {a}", sc.column("stroke", c, a), 1.0 / STROKE)
                for k in range(nm):
                    add(f"car {c} motor {k} gap", sc.column("gap", c, k), 1.0 / GAP, z0)
                actuators(c)
        else:
            for c in range(n_cars):
                for name, scale in (("u", DISP), ("ud", VEL)):
                    for body in BODY_NAMES:
                        for motion in MOTIONS:
                            add(f"car {c} {body} {motion} {name}",
                                o[name] + c * n_dof + dof(body, motion), 1.0 / scale)
                actuators(c)
            peak = self.mode_peaks(solver.mode_shape_coefficients, solver.element_length)
            # the solver's modal vector holds the kept modes in its own order: list them by
            # their number in the structure (as ``limenv bridge`` prints it), ascending
            number = np.asarray(sim.kept_modes) + 1
            by_number = np.argsort(number)
            for n in by_number:
                add(f"bridge mode {number[n]} q", o["q"] + n, peak[n] / DECK_DISP)
            for n in by_number:
                add(f"bridge mode {number[n]} qd", o["qd"] + n, peak[n] / DECK_VEL)
        add("speed", o["speed"], 1.0 / SPEED)
        add(POSITION_LABEL, sc.column("x_front"),
            1.0 / float(sim.bridge.length))
        self.labels = tuple(e[0] for e in entries)
        self.index = np.array([e[1] for e in entries], dtype=np.int64)
        self.offset = np.array([e[2] for e in entries])
        self.scale = np.array([e[3] for e in entries])
        # for the compiled reader: the block (SourceLayout.BLOCKS order) of each entry and
        # its position in the block
        starts = np.array([self.src.offset[k] for k in SourceLayout.BLOCKS], dtype=np.int64)
        self.block = np.searchsorted(starts, self.index, side="right") - 1
        self.pos = self.index - starts[self.block]

    @staticmethod
    def mode_peaks(coef: np.ndarray, elem_len: float) -> np.ndarray:
        """Largest lateral or vertical track-line amplitude of each mode, over the element
        ends (coefficients (n_elem, 3, 4, n_modes) of the cubic in the local coordinate)."""
        powers = elem_len ** np.arange(4)
        trans = coef[:, [0, 2]]
        at_end = np.einsum("ecpn,p->ecn", trans, powers)
        ends = np.maximum(np.abs(trans[:, :, 0]), np.abs(at_end)).max(axis=(0, 1))
        return np.where(ends > 0.0, ends, 1.0)

    @property
    def size(self) -> int:
        return self.index.size

