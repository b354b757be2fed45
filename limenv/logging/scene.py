"""Geometry of the 3-D scene: the bridge, the track and the train's rigid-body poses.

Everything here is plain numpy and knows nothing of rerun. Coordinates follow the
project axes (x along the track from the first abutment, y to the left, z up) with
z = 0 at the girder's shear centre and y = 0 on the girder axis, so the track (rail
head and reaction plate) runs at y = e, z = h4 (``BridgeModel.track_eccentricity``,
``rail_height``).

Poses are reconstructed from the per-step signals of ``limenv.sim.Results``:

- the deck line along x is a half sine per simply supported span scaled by that span's
  midspan displacement (``deck_disp``, lateral and vertical of the girder axis);
- the track under an axle or motor = deck line + rail irregularity (the sample table the
  solver used, ``batch.passages.irr``);
- bogie vertical = reaction plate + (gap - design gap), which is paper Eq. 2 solved for the
  bogie; bogie roll, pitch, yaw and lateral follow the track under its two wheelsets (the
  primary suspension is 7 to 50 times stiffer than the secondary one);
- car body = bogie + secondary suspension stroke at the four secondary points (``stroke`` is
  the car-body point minus the bogie point, along each actuator), fitted to the car body's
  (y, z, roll, pitch, yaw).

Displacements are measured from the static position (the deck at rest without the train,
the cars in static equilibrium on a perfect track) and drawn magnified by one factor, so
a car still sits on its drawn track.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Drawing-only dimensions (not model parameters) [m].
WHEEL_RADIUS = 0.42  # rail head to axle centre
CAR_BODY_HALF_WIDTH = 1.4
CAR_BODY_HALF_HEIGHT = 1.6
CAR_END_CLEARANCE = 0.25  # gap drawn between neighbouring car bodies
BOGIE_HALF_SIZE = (1.6, 1.1, 0.25)
WHEELSET_HALF_SIZE = (0.42, 0.8, 0.42)
MOTOR_HALF_HEIGHT = 0.1
MOTOR_CLEARANCE = 0.15  # drawn motor-to-plate clearance (the real one, 10 mm, is invisible)
PIER_TOP_GAP = 0.0  # piers touch the girder bottoms

# Pose columns of a rigid body: displacements from the static position.
POSE = ("y", "z", "roll", "pitch", "yaw")


@dataclass(frozen=True)
class Layout:
    """Positions and sizes of everything drawn, from the models of one passage."""

    span_length: float  # [m]
    n_spans: int
    girder_depth: float  # [m]
    girder_width: float  # top width [m]
    shear_centre_height: float  # above the girder bottom [m]
    pier_height: float  # [m]
    pier_size: tuple[float, float]  # along x, along y [m]
    track_y: float  # e [m]
    rail_z: float  # h4 [m]
    car_length: float  # [m]
    car_offsets: np.ndarray  # (n_cars,) car centre - front axle [m]
    bogie_x: np.ndarray  # (2,) bogie centres from the car centre, front first [m]
    axle_x: np.ndarray  # (4,) wheelsets from the car centre, front to rear [m]
    secondary_b: float  # secondary springs at y = +-b [m]
    h1: float  # car-body CG above the secondary suspension [m]
    h2: float  # secondary suspension above the bogie CG [m]
    h3: float  # bogie CG above the axle [m]
    motor_half_size: tuple[float, float]  # along x, along y [m]
    design_gap: float  # [m]
    plate_follows_track: bool
    irr_x0: float  # x of the first irregularity sample [m]
    irr_dx: float  # irregularity grid [m]
    irr: np.ndarray  # (n_grid, 3) lateral, roll, vertical irregularity values [m, rad, m]
    plate: np.ndarray | None = None  # (n_grid, 5) plate table (PassageConstants.plate)

    @property
    def length(self) -> float:
        return self.n_spans * self.span_length

    @property
    def n_cars(self) -> int:
        return self.car_offsets.shape[0]

    @property
    def bogie_z(self) -> float:
        """Static height of the bogie CG [m]."""
        return self.rail_z + WHEEL_RADIUS + self.h3

    @property
    def car_body_z(self) -> float:
        """Static height of the car-body CG [m]."""
        return self.bogie_z + self.h2 + self.h1


def layout_of(scenario, passage) -> Layout:
    """The drawing layout of a passage of ``scenario`` from its
    ``limenv.sim.PassageConstants`` (``BatchSimulator.passage_constants(b)``, taken after
    the reset: the irregularity table changes at every reset)."""
    cfg = scenario.bridge
    veh = scenario.vehicle
    return Layout(
        span_length=float(passage.span_length), n_spans=int(cfg.n_spans),
        girder_depth=float(cfg.section.height), girder_width=float(cfg.section.top_width),
        shear_centre_height=float(passage.shear_centre_height),
        pier_height=float(cfg.pier.height), pier_size=(cfg.pier.depth, cfg.pier.width),
        track_y=float(passage.track_eccentricity), rail_z=float(passage.rail_height),
        car_length=float(veh.length), car_offsets=np.asarray(passage.car_offsets, dtype=float),
        bogie_x=veh.bogie_offsets(), axle_x=veh.axle_offsets(),
        secondary_b=float(veh.secondary_half_spacing), h1=float(veh.h1), h2=float(veh.h2),
        h3=float(veh.h3),
        motor_half_size=(0.5 * veh.lim.motor_length, 0.5 * veh.lim.motor_width),
        design_gap=float(veh.lim.design_gap),
        plate_follows_track=bool(scenario.plate_follows_track),
        irr_x0=float(passage.irregularity_x0), irr_dx=float(passage.irregularity_dx),
        irr=np.asarray(passage.irregularity),
        plate=None if passage.plate is None else np.asarray(passage.plate),
    )


def girder_boxes(lay: Layout) -> tuple[np.ndarray, np.ndarray]:
    """Centres and half sizes (n_spans, 3) of the undeformed girders."""
    bottom = -lay.shear_centre_height
    x = (np.arange(lay.n_spans) + 0.5) * lay.span_length
    centres = np.column_stack([x, np.zeros_like(x), np.full_like(x, bottom + 0.5 * lay.girder_depth)])
    half = np.tile([0.5 * lay.span_length - 0.05, 0.5 * lay.girder_width, 0.5 * lay.girder_depth],
                   (lay.n_spans, 1))
    return centres, half


def pier_boxes(lay: Layout) -> tuple[np.ndarray, np.ndarray]:
    """Centres and half sizes (n_spans - 1, 3) of the piers under the span joints."""
    bottom = -lay.shear_centre_height - PIER_TOP_GAP
    x = np.arange(1, lay.n_spans) * lay.span_length
    centres = np.column_stack([x, np.zeros_like(x), np.full_like(x, bottom - 0.5 * lay.pier_height)])
    half = np.tile([0.5 * lay.pier_size[0], 0.5 * lay.pier_size[1], 0.5 * lay.pier_height],
                   (x.size, 1))
    return centres, half


def deck_line(lay: Layout, x: np.ndarray, deck_disp: np.ndarray) -> np.ndarray:
    """Girder-axis (lateral, vertical) displacement at ``x`` [m] from the midspan values.

    deck_disp: (n_frames, n_spans, 2); x: (k,) shared by the frames or (n_frames, k).
    Returns (n_frames, k, 2); zero off the bridge. Each span deflects as a half sine
    through its midspan value (its first bending mode on simple supports).
    """
    x = np.asarray(x, dtype=float)
    span = np.clip(np.floor(x / lay.span_length).astype(np.int64), 0, lay.n_spans - 1)
    on = (x >= 0.0) & (x <= lay.length)
    shape = np.where(on, np.sin(np.pi * (x - span * lay.span_length) / lay.span_length), 0.0)
    if x.ndim == 1:
        return deck_disp[:, span, :] * shape[None, :, None]
    return np.take_along_axis(deck_disp, span[..., None], axis=1) * shape[..., None]


def irregularity(lay: Layout, x: np.ndarray) -> np.ndarray:
    """Rail irregularity (lateral, roll, vertical) at ``x``, shape x.shape + (3,)."""
    pos = (np.asarray(x, dtype=float) - lay.irr_x0) / lay.irr_dx
    i = np.clip(np.floor(pos).astype(np.int64), 0, lay.irr.shape[0] - 2)
    f = np.clip(pos - i, 0.0, 1.0)[..., None]
    return (1.0 - f) * lay.irr[i] + f * lay.irr[i + 1]


def plate_under(lay: Layout, x: np.ndarray) -> np.ndarray:
    """The reaction plate's mean roll and height (its least-squares plane,
    ``limenv.sim.assembly.plate_table``) under a motor centred at ``x``, shape
    x.shape + (2,): roll [rad], vertical [m]."""
    pos = (np.asarray(x, dtype=float) - lay.irr_x0) / lay.irr_dx
    i = np.clip(np.floor(pos).astype(np.int64), 0, lay.plate.shape[0] - 2)
    f = np.clip(pos - i, 0.0, 1.0)[..., None]
    cols = lay.plate[:, [2, 0]]  # thetabar, zbar
    return (1.0 - f) * cols[i] + f * cols[i + 1]


def track_at(lay: Layout, x: np.ndarray, deck_disp: np.ndarray, irregular: bool = True
             ) -> np.ndarray:
    """Track (lateral, roll, vertical) displacement at positions ``x`` (n_frames, k):
    deck line plus (if ``irregular``) the rail irregularity. Returns (n_frames, k, 3)."""
    d = deck_line(lay, x, deck_disp)
    out = np.zeros(x.shape + (3,))
    out[..., 0] = d[..., 0]
    out[..., 2] = d[..., 1]
    if irregular:
        out += irregularity(lay, x)
    return out


def train_poses(lay: Layout, x_front: np.ndarray, gap: np.ndarray, stroke: np.ndarray,
                deck_disp: np.ndarray) -> dict[str, np.ndarray]:
    """Rigid-body displacements of the train from the signals of ``n_frames`` steps.

    x_front (n_frames,), gap (n_frames, n_cars, 2), stroke (n_frames, n_cars, 6),
    deck_disp (n_frames, n_spans, 2). Returns arrays with the last axis ``POSE``:
    'car_body' (n_frames, n_cars, 5), 'bogie' (n_frames, n_cars, 2, 5), and the car
    centres 'car_x' (n_frames, n_cars), bogie centres 'bogie_x' (n_frames, n_cars, 2),
    wheelset positions 'axle_x' (n_frames, n_cars, 4) with their track displacement
    'axle_track' (n_frames, n_cars, 4, 3: lateral, roll, vertical).
    """
    n_frames = x_front.shape[0]
    nc = lay.n_cars
    car_x = x_front[:, None] + lay.car_offsets[None, :]
    bogie_x = car_x[:, :, None] + lay.bogie_x[None, None, :]
    axle_x = car_x[:, :, None] + lay.axle_x[None, None, :]
    axle_track = track_at(lay, axle_x.reshape(n_frames, -1), deck_disp).reshape(
        n_frames, nc, 4, 3)
    plate = track_at(lay, bogie_x.reshape(n_frames, -1), deck_disp,
                     irregular=lay.plate_follows_track and lay.plate is None).reshape(
        n_frames, nc, 2, 3)
    if lay.plate_follows_track and lay.plate is not None:
        # the plate under a motor as the force law sees it: its least-squares plane there
        plate[..., 1:] += plate_under(lay, bogie_x.reshape(n_frames, -1)).reshape(
            n_frames, nc, 2, 2)
    d = 0.5 * (lay.axle_x[0] - lay.axle_x[1])  # half wheelbase

    bogie = np.zeros((n_frames, nc, 2, 5))
    front, rear = axle_track[:, :, 0::2], axle_track[:, :, 1::2]  # leading / trailing axle
    bogie[..., 0] = 0.5 * (front[..., 0] + rear[..., 0])
    bogie[..., 1] = plate[..., 2] + gap - lay.design_gap  # paper Eq. 2: gap = Z0 + z_b - z_p
    bogie[..., 2] = 0.5 * (front[..., 1] + rear[..., 1])
    # a point ahead by x moves vertically by -x*pitch and laterally by +x*yaw
    bogie[..., 3] = (rear[..., 2] - front[..., 2]) / (2 * d)
    bogie[..., 4] = (front[..., 0] - rear[..., 0]) / (2 * d)

    b = lay.secondary_b
    s = stroke.reshape(n_frames, nc, 2, 3)  # per bogie: left vertical, right vertical, lateral
    z_left = bogie[..., 1] + b * bogie[..., 2] + s[..., 0]
    z_right = bogie[..., 1] - b * bogie[..., 2] + s[..., 1]
    roll = np.mean((z_left - z_right) / (2 * b), axis=2)
    z_mid = 0.5 * (z_left + z_right)  # car body at (x_k, 0, -h1): z - x_k*pitch
    half_s = 0.5 * (lay.bogie_x[0] - lay.bogie_x[1])
    # lateral of the car-body point at -h1: y + h1*roll + x_k*yaw = bogie point at +h2 + stroke
    y_point = bogie[..., 0] - lay.h2 * bogie[..., 2] + s[..., 2] - lay.h1 * roll[..., None]
    car = np.zeros((n_frames, nc, 5))
    car[..., 0] = y_point.mean(axis=2)
    car[..., 1] = z_mid.mean(axis=2)
    car[..., 2] = roll
    car[..., 3] = (z_mid[..., 1] - z_mid[..., 0]) / (2 * half_s)
    car[..., 4] = (y_point[..., 0] - y_point[..., 1]) / (2 * half_s)
    return {"car_body": car, "bogie": bogie, "car_x": car_x, "bogie_x": bogie_x,
            "axle_x": axle_x, "axle_track": axle_track}


def quaternions(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Quaternions (..., 4) in (x, y, z, w) order of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = np.cos(0.5 * roll), np.sin(0.5 * roll)
    cp, sp = np.cos(0.5 * pitch), np.sin(0.5 * pitch)
    cy, sy = np.cos(0.5 * yaw), np.sin(0.5 * yaw)
    return np.stack([sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy,
                     cr * cp * sy - sr * sp * cy,
                     cr * cp * cy + sr * sp * sy], axis=-1)


def body_z_axis(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Third column (..., 3) of R = Rz(yaw) Ry(pitch) Rx(roll): the body's up axis."""
    cr, sr, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    return np.stack([cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr], axis=-1)
