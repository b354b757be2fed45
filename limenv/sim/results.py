"""Time histories and summary indices of a passage."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from limenv import metrics
from limenv.metrics.peaks import peak
from limenv.metrics.sperling import BAND_HZ as SPERLING_BAND_HZ
from limenv.sim.indices import filtered_indices
from limenv.sim.outputs import OUTPUT_SERIES, OutputSchema, label_index

LATERAL = label_index("direction", "lateral")
VERTICAL = label_index("direction", "vertical")
# car-body points: the vertical ones, then the lateral ones at the same places
CENTRE_V = label_index("point", "vertical_centre")
CENTRE_L = label_index("point", "lateral_centre")


@dataclass(frozen=True)
class PassageConstants:
    """What the indices and the drawing of one passage need from the models beyond its
    output rows and scenario (built by ``BatchSimulator.passage_constants``; arrays and
    numbers only, so it travels to other processes without the models)."""

    bridge_length: float  # [m]
    span_length: float  # [m]
    train_axle_span: float  # front to rear axle of the train [m]
    car_offsets: np.ndarray  # (n_cars,) car centre - front axle [m]
    static_wheel_loads: np.ndarray  # (wheelsets of a car, 2) P_static of the passage [N]
    deck_cutoffs_hz: tuple[tuple[str, float], ...]  # EN 1990 deck filter per direction
    kept_mode_numbers: tuple[int, ...]  # bridge modes the solver keeps (1-based)
    track_eccentricity: float  # track line from the girder centre, + to the left [m]
    rail_height: float  # rail top above the shear centre [m]
    shear_centre_height: float  # above the girder bottom [m]
    irregularity_x0: float  # x of the first irregularity sample [m]
    irregularity_dx: float  # irregularity grid [m]
    irregularity: np.ndarray  # (n_grid, 3) lateral, roll, vertical irregularity [m, rad, m]
    # (n_grid, 5) the reaction plate's table on the same grid (limenv.sim.assembly.plate_table:
    # its least-squares height, slope and mean roll under a motor centred there, its profile)
    plate: np.ndarray | None = None


# A record on the bridge shorter than one period of the Sperling band's lower edge
# (0.5 Hz) has no spectral line there: the index is then reported as NaN.
SPERLING_MIN_RECORD = 1.0 / SPERLING_BAND_HZ[0]  # [s]

# One line per signal (meaning [unit] (axes)), from the output schema.
SIGNAL_DOC = {s.name: s.doc for s in OUTPUT_SERIES}


class _Signals:
    """Named, shaped views of a block of output rows."""

    def __init__(self, rows: np.ndarray, schema: OutputSchema):
        self.rows = rows
        self.schema = schema

    def __getitem__(self, name: str) -> np.ndarray:
        return self.schema.view(self.rows, name)

    def names(self) -> list[str]:
        return list(self.schema.signals)


class StepView(_Signals):
    """Outputs of the physics steps taken by one ``Simulator.step`` call."""

    def __init__(self, rows: np.ndarray, schema: OutputSchema, status: int):
        super().__init__(rows, schema)
        self.status = status


@dataclass
class Results:
    """Time histories of a passage (every physics step) and their summary indices: the
    output rows, named by their ``OutputSchema``, of the passage of ``scenario``."""

    rows: np.ndarray
    schema: OutputSchema
    scenario: object
    status: int
    passage: PassageConstants

    @cached_property
    def signals(self) -> _Signals:
        return _Signals(self.rows, self.schema)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    @property
    def time(self) -> np.ndarray:
        return self.signals["t"]

    def to_frame(self, rate_hz: float | None = None):
        """The time histories as a pandas DataFrame (pandas needed): one row per physics
        step (or at ``rate_hz``), the columns of ``limenv.sim.outputs.columns``; the
        file metadata of ``write_history`` is in ``frame.attrs['limenv.history']``."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Results.to_frame needs pandas (pip install pandas)") from None
        from limenv.sim import history

        stride = history.history_stride(self.scenario.dt, rate_hz)
        frame = pd.DataFrame(history.history_arrays(self, stride), copy=True)
        frame.attrs[history.METADATA_KEY] = history.history_metadata(self, stride)
        return frame

    def write_history(self, path, *, rate_hz: float | None = None,
                      seed: int | None = None, preset: str | None = None):
        """Write the time histories to ``path`` (Parquet for .parquet, CSV for .csv); see
        ``limenv.sim.history``."""
        from limenv.sim.history import write_history

        return write_history(self, path, rate_hz=rate_hz, seed=seed, preset=preset)

    def on_bridge(self) -> np.ndarray:
        """Steps during which some axle of the train is on the bridge."""
        x = self.signals["x_front"]
        p = self.passage
        return (x >= 0.0) & (x <= p.bridge_length + p.train_axle_span)

    def paper_maxima(self) -> dict[str, float]:
        """The quantities of paper Tables 2 and 3 (maxima of absolute values; vehicle
        quantities while the train is on the bridge), in the paper's units.

        The deck lateral displacement is the vibration amplitude about the quasi-static
        position (``deck_disp - deck_static``): the eccentric track twists the girders and
        the piers sway under that torque by a quasi-static offset that the paper's value
        and the code's amplitude limit do not contain (see docs/PAPER-CASE.md). The total lateral
        displacement is in ``extra_indices``.
        """
        s = self.signals
        on = self.on_bridge()
        cb = s["carbody_acc"][on]
        lateral_vibration = s["deck_disp"][..., LATERAL] - s["deck_static"][..., LATERAL]
        return {
            "deck_vertical_displacement_mm": 1e3 * float(np.abs(s["deck_disp"][..., VERTICAL]).max()),
            "deck_lateral_displacement_mm": 1e3 * float(np.abs(lateral_vibration).max()),
            "deck_vertical_acceleration_cms2": 1e2 * float(np.abs(s["deck_acc"][..., VERTICAL]).max()),
            "deck_lateral_acceleration_cms2": 1e2 * float(np.abs(s["deck_acc"][..., LATERAL]).max()),
            "carbody_vertical_acceleration_cms2": 1e2 * peak(np.abs(cb[..., :CENTRE_L])),
            "carbody_lateral_acceleration_cms2": 1e2 * peak(np.abs(cb[..., CENTRE_L:])),
            "derailment_factor": peak(s["qp_flange"][on]),
            "offload_factor": peak(s["dpp"][on]),
        }

    def extra_indices(self) -> dict[str, float]:
        """Beyond the paper: ride comfort and lateral-force safety, worst car."""
        s = self.signals
        on = self.on_bridge()
        dt = self.scenario.dt
        cb = s["carbody_acc"][on]
        if cb.shape[0] * dt >= SPERLING_MIN_RECORD:
            sp_v = max(metrics.sperling_index(cb[:, c, CENTRE_V], dt, direction="vertical")
                       for c in range(cb.shape[1]))
            sp_l = max(metrics.sperling_index(cb[:, c, CENTRE_L], dt, direction="lateral")
                       for c in range(cb.shape[1]))
        else:  # too short a record for the 0.5 Hz band edge
            sp_v = sp_l = float("nan")
        if cb.shape[0] >= 2:
            iso_v = max(metrics.iso2631_weighted_rms(cb[:, c, CENTRE_V], dt, weighting="Wk")
                        for c in range(cb.shape[1]))
            iso_l = max(metrics.iso2631_weighted_rms(cb[:, c, CENTRE_L], dt, weighting="Wd")
                        for c in range(cb.shape[1]))
        else:  # the train never reached the bridge
            iso_v = iso_l = float("nan")
        axle = float(self.passage.static_wheel_loads.sum(axis=1).max())
        h_max = peak(np.abs(s["lateral_force"][on]))
        gap = s["gap_min"]
        return {
            "deck_lateral_displacement_total_mm":
                1e3 * float(np.abs(s["deck_disp"][..., LATERAL]).max()),
            "sperling_vertical": float(sp_v),
            "sperling_lateral": float(sp_l),
            "iso2631_vertical_ms2": float(iso_v),
            "iso2631_lateral_ms2": float(iso_l),
            "lateral_wheelset_force_kN": 1e-3 * h_max,
            "prudhomme_limit_kN": 1e-3 * float(metrics.prudhomme_limit(axle)),
            "derailment_factor_proportional": peak(s["qp_prop"][on]),
            "derailment_factor_wheel": peak(s["qp_wheel"][on]),
            "gap_min_mm": 1e3 * float(gap.min()),
            "gap_max_mm": 1e3 * float(s["gap"].max()),
            # contact='hertz': steps with a wheel off its rail (the passage goes on, P = 0)
            "contact_loss_steps": float(np.any(s["contact_loss"].reshape(len(gap), -1) > 0,
                                               axis=1).sum()),
        }

    def filtered_indices(self) -> dict[str, float]:
        """The paper's indices after the standards' filters (``limenv.sim.indices``)."""
        return filtered_indices(self)
