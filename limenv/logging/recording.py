"""Writing passages to rerun recordings (.rrd): time series, 3-D scene, blueprint.

Every time series is sent once as columns (``RecordingStream.send_columns``) on the
``sim_time`` timeline (simulation time, seconds) and a step counter, never one log call
per step. Entity paths (``i`` counts from 1):

- ``/metrics/<signal>``: the per-step signals of ``limenv.sim.SIGNAL_DOC`` (SI units), one
  series per car and motor, wheelset, wheel, point or actuator ('car 1 front motor'), or
  per span and direction ('span 2 vertical'); ``/metrics/x_front`` the front axle position;
- ``/world/bridge/girders``, ``/world/bridge/piers``: undeformed geometry (static);
  ``/world/bridge/deck``: the girder top edges, deflected; ``/world/track/reaction_plate``
  on the bridge (deflected, with the rail irregularity) and ``/world/track/approach``;
- ``/world/train/car_bodies``, ``bogies``, ``motors``, ``wheelsets``: one box per body
  (cars front to rear; per car front then rear bogie or motor, wheelsets front to rear);
- ``/docs``: what is shown and the magnification factor.

Displacements in the 3-D scene are drawn ``magnify`` times their size (the x positions
along the track are true); the scene is written at ``scene_rate`` frames per second.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from limenv import validation as v
from limenv.logging import scene
from limenv.sim.results import SIGNAL_DOC

APPLICATION_ID = "limenv"
TIMELINE = "sim_time"  # simulation time [s]
DEFAULT_MAGNIFY = 100.0  # drawn / true displacement in the 3-D scene
DEFAULT_SCENE_RATE = 25.0  # 3-D frames per simulated second [Hz]
TRACK_POINT_SPACING = 0.5  # reaction-plate polyline resolution [m]
DECK_POINTS_PER_SPAN = 31

COLORS = {
    "girder": (150, 150, 155, 90), "pier": (110, 110, 115, 255), "deck": (60, 60, 70, 255),
    "plate": (230, 140, 30, 255), "approach": (170, 120, 60, 255),
    "body": (60, 120, 200, 200), "bogie": (50, 50, 60, 255), "motor": (210, 40, 40, 255),
    "wheelset": (20, 20, 20, 255),
}

OBS_POINTS = ("vertical centre", "vertical front bogie", "vertical rear bogie",
              "lateral centre", "lateral front bogie", "lateral rear bogie")

# Signals drawn in the time-series panes of the default blueprint, in that order.
PLOTTED = ("gap", "carbody_acc", "qp_wheel", "dpp", "deck_disp", "deck_acc", "actuator_force")
# Signals recorded by default (``signals="all"``: every one of ``SIGNAL_DOC`` but time).
DEFAULT_SIGNALS = ("x_front", *PLOTTED)


def signal_names(results, signals) -> list[str]:
    """The signals of ``results`` to record: ``DEFAULT_SIGNALS``, "all", or a sequence of
    names."""
    return choose_signals(signals, results.signals.names())


def choose_signals(signals, names) -> list[str]:
    """``signals`` (None: ``DEFAULT_SIGNALS``, "all", or a sequence) checked against the
    signal ``names`` there are (time is always recorded, never a series)."""
    available = [n for n in names if n != "t"]
    if signals == "all":
        return available
    chosen = list(DEFAULT_SIGNALS if signals is None else signals)
    unknown = sorted(set(chosen) - set(available))
    if unknown:
        raise ValueError(f"signals must be names of {', '.join(available)} or 'all'; "
                         f"got unknown {', '.join(unknown)}")
    return chosen


def series_labels(name: str, shape: tuple[int, ...], actuator_names: Sequence[str]
                  ) -> list[str]:
    """Series names of signal ``name`` with per-step ``shape`` (C order over the shape)."""
    if not shape:
        return [name]
    if name.startswith("deck"):
        return [f"span {s + 1} {d}" for s in range(shape[0]) for d in ("lateral", "vertical")]
    rest = shape[1:]
    if name in ("gap", "gap_min", "lim_force"):
        labels = ["front motor", "rear motor"] if rest == (2,) else [
            f"motor {k + 1}" for k in range(rest[0])]
    elif name == "carbody_acc" and rest == (len(OBS_POINTS),):
        labels = list(OBS_POINTS)
    elif name in ("wheel_load", "dpp", "wheel_lateral_force"):
        labels = [f"wheelset {w + 1} {side}" for w in range(rest[0]) for side in ("left", "right")]
    elif name in ("lateral_force", "qp_flange", "qp_prop", "qp_wheel"):
        labels = [f"wheelset {w + 1}" for w in range(rest[0])]
    elif name in ("stroke", "actuator_force") and len(actuator_names) == rest[0]:
        labels = list(actuator_names)
    else:
        labels = [" ".join(map(str, i)) for i in np.ndindex(*rest)]
    return [f"car {c + 1} {lab}" for c in range(shape[0]) for lab in labels]


def open_recording(path: str | Path, recording_id: str, blueprint: rrb.Blueprint
                   ) -> rr.RecordingStream:
    """A recording stream saving to ``path`` (parent folders created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
    rec.save(path, default_blueprint=blueprint)
    return rec


def close_recording(rec: rr.RecordingStream) -> None:
    rec.flush()
    rec.disconnect()


def time_columns(times: np.ndarray, steps: np.ndarray, step_timeline: str) -> list:
    return [rr.TimeColumn(TIMELINE, duration=np.asarray(times, dtype=float)),
            rr.TimeColumn(step_timeline, sequence=np.asarray(steps, dtype=np.int64))]


def send_series(rec: rr.RecordingStream, entity: str, indexes: list, values: np.ndarray,
                labels: Sequence[str], named: set | None = None) -> None:
    """One entity of ``len(labels)`` series: ``values`` (n_rows, n_series). The series
    names are logged once per entity (``named`` holds the entities done already)."""
    if named is None or entity not in named:
        rec.log(entity, rr.SeriesLines(names=list(labels)), static=True)
        if named is not None:
            named.add(entity)
    rec.send_columns(entity, indexes=indexes,
                     columns=rr.Scalars.columns(scalars=np.ascontiguousarray(values, dtype=float)))


def send_signal(rec: rr.RecordingStream, root: str, name: str, values: np.ndarray,
                indexes: list, actuator_names: Sequence[str], named: set | None = None) -> None:
    """Signal ``values`` (n_rows, *shape) as the entity ``root/name``, one series per entry."""
    labels = series_labels(name, values.shape[1:], actuator_names)
    send_series(rec, f"{root}/{name}", indexes, values.reshape(values.shape[0], -1), labels,
                named)


def send_static_scene(rec: rr.RecordingStream, lay: scene.Layout) -> None:
    """Undeformed bridge, the approach tracks and the shapes of the train's bodies."""
    c, h = scene.girder_boxes(lay)
    rec.log("/world/bridge/girders", rr.Boxes3D(
        centers=c, half_sizes=h, colors=COLORS["girder"],
        fill_mode=rr.components.FillMode.TransparentFillMajorWireframe), static=True)
    if lay.n_spans > 1:
        c, h = scene.pier_boxes(lay)
        rec.log("/world/bridge/piers", rr.Boxes3D(centers=c, half_sizes=h, colors=COLORS["pier"],
                                                  fill_mode=rr.components.FillMode.Solid),
                static=True)
    x0 = lay.irr_x0
    x1 = lay.irr_x0 + lay.irr_dx * (lay.irr.shape[0] - 1)
    strips = []
    for a, b in ((x0, 0.0), (lay.length, x1)):
        if b > a:
            x = np.linspace(a, b, max(2, int((b - a) / TRACK_POINT_SPACING) + 1))
            strips.append(track_polyline(lay, x, np.zeros((1, lay.n_spans, 2)), 1.0)[0])
    if strips:
        rec.log("/world/track/approach", rr.LineStrips3D(strips, radii=0.08,
                                                         colors=COLORS["approach"]), static=True)
    rec.log("/world/bridge/deck", rr.LineStrips3D.from_fields(radii=0.04, colors=COLORS["deck"]),
            static=True)
    rec.log("/world/track/reaction_plate",
            rr.LineStrips3D.from_fields(radii=0.1, colors=COLORS["plate"]), static=True)
    body_half = (0.5 * lay.car_length - scene.CAR_END_CLEARANCE, scene.CAR_BODY_HALF_WIDTH,
                 scene.CAR_BODY_HALF_HEIGHT)
    motor_half = (*lay.motor_half_size, scene.MOTOR_HALF_HEIGHT)
    for name, color, half, count in (("car_bodies", "body", body_half, 1),
                                     ("bogies", "bogie", scene.BOGIE_HALF_SIZE, 2),
                                     ("motors", "motor", motor_half, 2),
                                     ("wheelsets", "wheelset", scene.WHEELSET_HALF_SIZE, 4)):
        rec.log(f"/world/train/{name}", rr.Boxes3D(
            half_sizes=[half] * (count * lay.n_cars), colors=COLORS[color],
            fill_mode=rr.components.FillMode.Solid), static=True)


def track_polyline(lay: scene.Layout, x: np.ndarray, deck_disp: np.ndarray,
                   magnify: float) -> np.ndarray:
    """Drawn reaction-plate line (n_frames, len(x), 3) over ``x``."""
    d = scene.deck_line(lay, x, deck_disp)  # (n_frames, k, 2)
    irr = scene.irregularity(lay, x) if lay.plate_follows_track else np.zeros((x.size, 3))
    out = np.empty(d.shape[:2] + (3,))
    out[..., 0] = x
    out[..., 1] = lay.track_y + magnify * (d[..., 0] + irr[None, :, 0])
    out[..., 2] = lay.rail_z + magnify * (d[..., 1] + irr[None, :, 2])
    return out


def _strips_column(strips: np.ndarray) -> rr.ComponentColumnList:
    """Line strips (n_frames, n_strips, n_points, 3) as one partitioned column."""
    n_frames, n_strips = strips.shape[:2]
    flat = strips.reshape(n_frames * n_strips, strips.shape[2], 3).astype(np.float32)
    return rr.LineStrips3D.columns(strips=flat).partition(np.full(n_frames, n_strips))


def send_scene(rec: rr.RecordingStream, lay: scene.Layout, indexes: list, x_front: np.ndarray,
               gap: np.ndarray, stroke: np.ndarray, deck_disp: np.ndarray,
               magnify: float) -> None:
    """The moving part of the 3-D scene for ``n_frames`` frames (all arrays per frame)."""
    n_frames = x_front.shape[0]
    m = magnify
    # deck: top edges of each span's girder, and the reaction plate on it
    top = lay.girder_depth - lay.shear_centre_height
    xs = [s * lay.span_length + np.linspace(0.0, lay.span_length, DECK_POINTS_PER_SPAN)
          for s in range(lay.n_spans)]
    edges = np.empty((n_frames, 2 * lay.n_spans, DECK_POINTS_PER_SPAN, 3))
    plate = []
    for s, x in enumerate(xs):
        d = scene.deck_line(lay, np.clip(x, s * lay.span_length + 1e-9,
                                         (s + 1) * lay.span_length - 1e-9), deck_disp)
        d[:, [0, -1]] = 0.0  # supports
        for e, y in enumerate((0.5 * lay.girder_width, -0.5 * lay.girder_width)):
            k = 2 * s + e
            edges[:, k, :, 0] = x
            edges[:, k, :, 1] = y + m * d[..., 0]
            edges[:, k, :, 2] = top + m * d[..., 1]
        xp = np.linspace(s * lay.span_length, (s + 1) * lay.span_length,
                         int(lay.span_length / TRACK_POINT_SPACING) + 1)
        plate.append(track_polyline(lay, xp, deck_disp, m))
    rec.send_columns("/world/bridge/deck", indexes=indexes, columns=_strips_column(edges))
    rec.send_columns("/world/track/reaction_plate", indexes=indexes,
                     columns=_strips_column(np.stack(plate, axis=1)))

    poses = scene.train_poses(lay, x_front, gap, stroke, deck_disp)
    car = poses["car_body"]
    bogie = poses["bogie"].reshape(n_frames, -1, 5)
    car_c = np.stack([poses["car_x"], lay.track_y + m * car[..., 0],
                      lay.car_body_z + m * car[..., 1]], axis=-1)
    bogie_c = np.stack([poses["bogie_x"].reshape(n_frames, -1), lay.track_y + m * bogie[..., 0],
                        lay.bogie_z + m * bogie[..., 1]], axis=-1)
    car_q = scene.quaternions(m * car[..., 2], m * car[..., 3], m * car[..., 4])
    bogie_q = scene.quaternions(m * bogie[..., 2], m * bogie[..., 3], m * bogie[..., 4])
    # each motor hangs below its bogie's centre and turns with it
    motor_z = (lay.rail_z + scene.MOTOR_CLEARANCE + scene.MOTOR_HALF_HEIGHT) - lay.bogie_z
    motor_c = bogie_c + motor_z * scene.body_z_axis(m * bogie[..., 2], m * bogie[..., 3],
                                                    m * bogie[..., 4])
    track = poses["axle_track"].reshape(n_frames, -1, 3)
    axle_c = np.stack([poses["axle_x"].reshape(n_frames, -1), lay.track_y + m * track[..., 0],
                       lay.rail_z + scene.WHEEL_RADIUS + m * track[..., 2]], axis=-1)
    for name, centres, quats in (("car_bodies", car_c, car_q), ("bogies", bogie_c, bogie_q),
                                 ("motors", motor_c, bogie_q), ("wheelsets", axle_c, None)):
        k = centres.shape[1]
        fields = {"centers": centres.reshape(-1, 3)}
        if quats is not None:
            fields["quaternions"] = quats.reshape(-1, 4)
        rec.send_columns(f"/world/train/{name}", indexes=indexes,
                         columns=rr.Boxes3D.columns(**fields).partition(np.full(n_frames, k)))


def docs_text(magnify: float, scene_rate: float, extra: str = "") -> str:
    lines = [
        "# limenv recording",
        "",
        f"3-D scene: displacements drawn **{magnify:g} times** their size (deck deflection, "
        "rail irregularity, car-body and bogie motions); positions along the track are true. "
        f"Written at {scene_rate:g} frames per simulated second.",
        "The deck line is a half sine per span through the midspan displacement; bogie height "
        "comes from the magnetic gap, car-body height, pitch and roll from the secondary "
        "suspension stroke; lateral motions and roll are approximate.",
        "",
        "Time series on the `sim_time` timeline (simulation time, s), SI units:",
        "",
    ]
    lines += [f"- `{k}`: {doc}" for k, doc in SIGNAL_DOC.items() if k != "t"]
    lines += ["", f"Recorded by default: {', '.join(DEFAULT_SIGNALS)} (all with `signals='all'`)."]
    if extra:
        lines += ["", extra]
    return "\n".join(lines)


def blueprint(magnify: float, panes: Sequence[str] = PLOTTED, root: str = "/metrics",
              extra_panes: Sequence[tuple[str, str]] = ()) -> rrb.Blueprint:
    """3-D view on the left, the time-series panes on the right (tabs of two per row)."""
    views = [rrb.TimeSeriesView(origin=f"{root}/{p}", name=p) for p in panes]
    views += [rrb.TimeSeriesView(origin=origin, name=name) for name, origin in extra_panes]
    rows = [rrb.Tabs(*views[i:i + 2]) for i in range(0, len(views), 2)]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(rrb.Spatial3DView(origin="/world", name=f"bridge and train (x{magnify:g})"),
                         rrb.TextDocumentView(origin="/docs", name="about"), row_shares=[5, 1]),
            rrb.Vertical(*rows),
            column_shares=[3, 2]),
        collapse_panels=False)


def read_series(path: str | Path, entity: str, timeline: str = TIMELINE
                ) -> tuple[np.ndarray, np.ndarray]:
    """Read one time-series entity back with rerun's reader: (times [s] or sequence
    numbers, values (n_rows, n_series)), sorted by time."""
    import pyarrow as pa
    from rerun.chunk import RrdReader

    chunks = RrdReader(str(path)).stream().filter(content=entity, is_static=False).to_chunks()
    times, values = [], []
    for chunk in chunks:
        batch = chunk.to_record_batch()
        col = batch.column(timeline)
        t = col.cast(pa.int64()).to_numpy() if pa.types.is_duration(col.type) else col.to_numpy()
        times.append(t)
        scalars = batch.column("Scalars:scalars")
        values.append(scalars.flatten().to_numpy(zero_copy_only=False).reshape(len(scalars), -1))
    if not times:
        return np.zeros(0), np.zeros((0, 0))
    t = np.concatenate(times)
    vals = np.concatenate(values)
    order = np.argsort(t, kind="stable")
    col_type = chunks[0].to_record_batch().column(timeline).type
    t = t[order] * 1e-9 if pa.types.is_duration(col_type) else t[order]
    return t, vals[order]


def series_names(path: str | Path, entity: str) -> list[str]:
    """The series names logged for a time-series entity."""
    from rerun.chunk import RrdReader

    for chunk in RrdReader(str(path)).stream().filter(content=entity, is_static=True).to_chunks():
        batch = chunk.to_record_batch()
        if "SeriesLines:names" in batch.schema.names:
            return list(batch.column("SeriesLines:names").to_pylist()[0])
    return []


def scene_stride(dt: float, scene_rate: float) -> int:
    """Steps between two 3-D frames for the step ``dt`` [s]."""
    return max(1, int(round(1.0 / (scene_rate * dt))))


def record_results(results, path: str | Path, *, magnify: float = DEFAULT_MAGNIFY,
                   scene_rate: float = DEFAULT_SCENE_RATE, recording_id: str | None = None,
                   signals=None) -> Path:
    """Write a passive passage (``limenv.sim.Results``) to the rerun file ``path``.

    Time series at every physics step (``signals``: None for ``DEFAULT_SIGNALS``, "all",
    or a sequence of ``SIGNAL_DOC`` names); the 3-D scene at ``scene_rate`` Hz with
    displacements drawn ``magnify`` times. The recording id is the file stem unless
    given. Open it with ``rerun PATH``. Returns the path.
    """
    v.positive("magnify", magnify)
    v.positive("scene_rate", scene_rate)
    path = Path(path)
    rows = results.rows.shape[0]
    names = signal_names(results, signals)
    rec = open_recording(path, recording_id or path.stem, blueprint(magnify))
    try:
        rec.log("/docs", rr.TextDocument(docs_text(magnify, scene_rate),
                                         media_type=rr.MediaType.MARKDOWN), static=True)
        if rows:
            t = results.time
            steps = np.arange(1, rows + 1)
            idx = time_columns(t, steps, "step")
            actuators = results.schema.actuator_names
            for name in names:
                send_signal(rec, "/metrics", name, results[name], idx, actuators)
        lay = scene.layout_of(results.scenario, results.passage)
        send_static_scene(rec, lay)
        if rows:
            k = np.arange(0, rows, scene_stride(results.scenario.dt, scene_rate))
            send_scene(rec, lay, time_columns(t[k], steps[k], "step"), results["x_front"][k],
                       results["gap"][k], results["stroke"][k], results["deck_disp"][k],
                       magnify)
    finally:
        close_recording(rec)
    return path
