"""Track preview: the irregularity ahead of the train and under its following wheelsets.

A line with recorded track geometry (a track recording car's survey, located by the
train's odometry) can give a controller the irregularity before the wheels reach it. Two
options add it to the observation, after the sensor entries:

- ``preview_distance = D`` [m] with ``preview_spacing = s`` [m]: the irregularity at the
  front wheelset and ``s, 2 s, ...`` metres ahead of it, up to ``D``
  (``floor(D / s) + 1`` points);
- ``wheelbase_preview=True``: the irregularity under each wheelset behind the front one
  (per car, front to rear; car 0's wheelsets 1-3, then every wheelset of the cars behind),
  which is what the front wheelset felt at that place.

Each point gives the vertical (mean of the rails, m), lateral (alignment, m) and roll
(cross-level over the contact spacing, rad) irregularity, in that block order (all points'
vertical values, then lateral, then roll), scaled by ``IRR_SCALE`` (1 mm, 1 mrad) and
clipped to the observation bound. The values are the solver's own: its wheelset
irregularity table (faded in over ``taper``, with the short waves when they are on),
interpolated as the solver interpolates it (cubic Hermite of value and slope,
``limenv.sim.stages.track``), held at the table's last point beyond its end (track no axle
of the passage reaches).
"""

from __future__ import annotations

import numpy as np

from limenv.env.observation import OBS_BOUND
from limenv.env.realism import preview_points
from limenv.sim.handle import table_values as table_values  # the solver's interpolation

COMPONENTS = (("vertical", 2), ("lateral", 0), ("roll", 1))  # name, wheelset table column
IRR_SCALE = 1e-3  # irregularity scale of a preview entry [m], [rad]


class TrackPreview:
    """The preview entries of a ``PassageBatch``'s passages."""

    def __init__(self, cfg, engine):
        sim = engine.sim
        # x of each wheelset from the train's front position: car centre, then axle offset
        axle = engine.base.vehicle.axle_offsets()
        wheelset = np.asarray(sim.car_offsets)[:, None] + axle[None, :]
        ahead = preview_points(cfg.preview_distance, cfg.preview_spacing)
        distances = cfg.preview_spacing * np.arange(ahead)
        names = [f"track {{}} {d:g} m ahead" for d in distances]
        offsets = list(wheelset[0, 0] + distances)
        if cfg.wheelbase_preview:
            for c in range(cfg.scenario.n_cars):
                for w in range(axle.size):
                    if c or w:
                        offsets.append(float(wheelset[c, w]))
                        names.append(f"car {c} wheelset {w} track {{}}")
        self.offsets = np.array(offsets)
        self.labels = tuple(name.format(comp) for comp, _ in COMPONENTS for name in names)
        self.columns = [col for _, col in COMPONENTS]
        self._x_col = sim.schema.column("x_front")
        self._solver = engine.solver

    @property
    def size(self) -> int:
        return len(self.labels)

    def observe(self, last_row: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Preview entries (len(rows), size) float32 of passages ``rows`` with the front axle
        where their ``last_row`` says."""
        x = last_row[rows, self._x_col][:, None] + self.offsets[None, :]
        values = self._solver.track_irregularity(x, rows)
        out = values[:, :, self.columns].transpose(0, 2, 1).reshape(len(rows), self.size)
        return np.clip(out / IRR_SCALE, -OBS_BOUND, OBS_BOUND).astype(np.float32)
