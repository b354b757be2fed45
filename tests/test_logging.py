"""Rerun recordings of passive passages: round trip through rerun's reader, scene geometry."""

import numpy as np
import pyarrow as pa
import pytest

pytest.importorskip("rerun")

from rerun.chunk import RrdReader  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

from limenv.logging import read_series, record_results, scene  # noqa: E402
from limenv.logging.recording import DEFAULT_SIGNALS, scene_stride  # noqa: E402
from limenv.sim import Simulator  # noqa: E402
from limenv.sim.passage import scenario_from  # noqa: E402

MAGNIFY = 150.0


@pytest.fixture(scope="module")
def simulator():
    return Simulator(scenario_from(n_cars=2, n_modes=10, run_in=5.0, run_out=5.0,
                                   speed_kmh=120.0))


@pytest.fixture(scope="module")
def passage(simulator):
    return simulator.run(seed=3)


@pytest.fixture(scope="module")
def recorded(passage, tmp_path_factory):
    path = tmp_path_factory.mktemp("rrd") / "passage.rrd"
    record_results(passage, path, magnify=MAGNIFY, scene_rate=50.0)
    return path


def _entities(path, is_static=None):
    return {c.entity_path for c in RrdReader(str(path)).stream()
            .filter(is_static=is_static).to_chunks()}


def _column(path, entity, component):
    chunks = RrdReader(str(path)).stream().filter(content=entity, is_static=False).to_chunks()
    batches = [c.to_record_batch() for c in chunks]
    steps = np.concatenate([b.column("step").to_numpy() for b in batches])
    cells = [cell for b in batches for cell in b.column(component).to_pylist()]
    order = np.argsort(steps, kind="stable")
    return steps[order], [cells[i] for i in order]


def test_series_equal_the_passage_step_by_step(passage, recorded):
    n = passage.rows.shape[0]
    for name in ("gap", "carbody_acc", "qp_wheel", "dpp", "deck_disp", "deck_acc",
                 "actuator_force"):
        t, vals = read_series(recorded, f"/metrics/{name}")
        assert vals.shape == (n, passage[name][0].size)
        np.testing.assert_array_equal(vals, passage[name].reshape(n, -1))
        np.testing.assert_allclose(t, passage.time, rtol=0, atol=1e-9)
    # series order: car 2, rear motor is the last gap column; span 2 vertical the 4th deck one
    np.testing.assert_array_equal(read_series(recorded, "/metrics/gap")[1][:, -1],
                                  passage["gap"][:, 1, 1])
    np.testing.assert_array_equal(read_series(recorded, "/metrics/deck_disp")[1][:, 3],
                                  passage["deck_disp"][:, 1, 1])
    steps, _ = read_series(recorded, "/metrics/dpp", timeline="step")
    np.testing.assert_array_equal(steps, np.arange(1, n + 1))


def test_scene_entities_and_blueprint_exist(passage, recorded):
    reader = RrdReader(str(recorded))
    assert [r.recording_id for r in reader.recordings()] == ["passage"]
    assert len(list(reader.blueprints())) == 1
    static = _entities(recorded, is_static=True)
    trains = ("/world/train/car_bodies", "/world/train/bogies", "/world/train/motors",
              "/world/train/wheelsets")
    for e in ("/world/bridge/girders", "/world/bridge/piers", "/world/track/approach", "/docs",
              *trains):
        assert e in static
    moving = _entities(recorded, is_static=False)
    for e in ("/world/bridge/deck", "/world/track/reaction_plate", *trains):
        assert e in moving
    stride = scene_stride(passage.scenario.dt, 50.0)
    assert stride == 20
    steps, quat = _column(recorded, "/world/train/car_bodies", "Boxes3D:quaternions")
    np.testing.assert_array_equal(steps, 1 + np.arange(0, passage.rows.shape[0], stride))
    assert len(quat) == steps.size and all(len(q) == passage.scenario.n_cars for q in quat)
    _, wheelsets = _column(recorded, "/world/train/wheelsets", "Boxes3D:centers")
    assert all(len(c) == 4 * passage.scenario.n_cars for c in wheelsets)


def test_motors_hang_below_their_bogies(passage, recorded):
    """Motor centre - bogie centre is the drawn offset turned by the bogie's rotation."""
    lay = scene.layout_of(passage.scenario, passage.passage)
    _, bogies = _column(recorded, "/world/train/bogies", "Boxes3D:centers")
    _, quats = _column(recorded, "/world/train/bogies", "Boxes3D:quaternions")
    _, motors = _column(recorded, "/world/train/motors", "Boxes3D:centers")
    drop = lay.rail_z + scene.MOTOR_CLEARANCE + scene.MOTOR_HALF_HEIGHT - lay.bogie_z
    for f in (0, len(bogies) // 2, len(bogies) - 1):
        offset = Rotation.from_quat(np.asarray(quats[f])).apply([0.0, 0.0, drop])
        np.testing.assert_allclose(np.asarray(motors[f]) - np.asarray(bogies[f]), offset,
                                   atol=1e-5)


def test_deck_is_drawn_magnified(passage, recorded):
    """Midspan point of the drawn deck edge = top + magnify * midspan deflection."""
    lay = scene.layout_of(passage.scenario, passage.passage)
    steps, strips = _column(recorded, "/world/bridge/deck", "LineStrips3D:strips")
    f = int(np.argmax(np.abs(passage["deck_disp"][steps - 1, 0, 1])))
    mid = np.asarray(strips[f][0])[len(strips[f][0]) // 2]  # span 1, left edge, midspan
    assert mid[0] == pytest.approx(0.5 * lay.span_length, abs=1e-4)
    top = lay.girder_depth - lay.shear_centre_height
    expected = top + MAGNIFY * passage["deck_disp"][steps[f] - 1, 0, 1]
    assert mid[2] == pytest.approx(expected, abs=1e-5)
    assert abs(mid[2] - top) > 0.1  # a visible sag


def test_pose_reconstruction_matches_the_solver_state(simulator, passage):
    """Off the bridge (last step) bogie and car-body heights and car-body pitch from the
    gap and the stroke equal the solver's car DOF."""
    lay = scene.layout_of(passage.scenario, passage.passage)
    last = slice(-1, None)
    poses = scene.train_poses(lay, passage["x_front"][last], passage["gap"][last],
                              passage["stroke"][last], passage["deck_disp"][last])
    assert poses["axle_x"][0].min() > lay.length  # whole train past the bridge
    u = simulator.batch.state.u[0]  # per body (y, roll, yaw, z, pitch) at 5*body + j
    for car in range(lay.n_cars):
        np.testing.assert_allclose(poses["car_body"][0, car, 1], u[car, 3], atol=2e-6)
        np.testing.assert_allclose(poses["car_body"][0, car, 3], u[car, 4], atol=2e-6 / 5.57)
        for k in range(2):
            np.testing.assert_allclose(poses["bogie"][0, car, k, 1], u[car, 5 * (1 + k) + 3],
                                       atol=2e-6)
    assert np.abs(u[:, 3]).max() > 1e-4  # the cars do move


def test_quaternions_compose_yaw_pitch_roll():
    rng = np.random.default_rng(0)
    roll, pitch, yaw = rng.uniform(-0.4, 0.4, (3, 20))
    q = scene.quaternions(roll, pitch, yaw)
    expected = Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll])).as_quat()
    np.testing.assert_allclose(q * np.sign(q[:, 3:]), expected * np.sign(expected[:, 3:]),
                               atol=1e-12)


def test_default_signals(recorded):
    metrics = {e for e in _entities(recorded, is_static=False) if e.startswith("/metrics")}
    assert metrics == {f"/metrics/{n}" for n in DEFAULT_SIGNALS}


def test_rrd_has_no_per_step_log_calls(recorded):
    """Each series entity arrives in few chunks (columns), not one per step."""
    chunks = RrdReader(str(recorded)).stream().filter(content="/metrics/gap",
                                                      is_static=False).to_chunks()
    assert 1 <= len(chunks) <= 4
    assert pa.types.is_duration(chunks[0].to_record_batch().column("sim_time").type)


def test_signal_selection(passage, tmp_path):
    path = record_results(passage, tmp_path / "all.rrd", signals="all", scene_rate=5.0)
    _, vals = read_series(path, "/metrics/wheel_load")
    np.testing.assert_array_equal(vals, passage["wheel_load"].reshape(vals.shape[0], -1))
    path = record_results(passage, tmp_path / "two.rrd", signals=["gap", "dpp"], scene_rate=5.0)
    metrics = {e for e in _entities(path, is_static=False) if e.startswith("/metrics")}
    assert metrics == {"/metrics/gap", "/metrics/dpp"}
    with pytest.raises(ValueError, match="nope"):
        record_results(passage, tmp_path / "bad.rrd", signals=["gap", "nope"])
