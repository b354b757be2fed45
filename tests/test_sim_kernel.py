"""The compiled coupled step against its dense reference twin, and its invariants."""

import numpy as np
import pytest
from naive import DenseTwin, irregularity_at, model_view

from limenv.sim import BatchSimulator, Scenario, Simulator


@pytest.fixture(scope="module")
def paper_batch():
    # the paper case, the front axle 3 m before the bridge so cars run onto it at once
    return BatchSimulator([Scenario(speed_kmh=70.0, run_in=3.0)])


def test_kernel_equals_dense_twin(paper_batch):
    """Random irregularity, a changed motor current and active forces: the condensed
    kernel and the dense full-matrix twin agree to 1e-9 relative."""
    b = paper_batch
    b.reset(0, np.random.default_rng(3))
    twin = DenseTwin(b)
    n_cars = b.scenarios[0].n_cars
    currents = np.ones(b.n_motors)
    currents[2] = 1.1
    act = np.zeros((n_cars, b.n_actuators // n_cars))
    act[0, 0] = 3e3
    act[1, 2] = -2e3
    diff_q = diff_u = scale_q = scale_u = 0.0
    for _ in range(400):
        out, _ = b.step(1, currents[None], act.reshape(1, -1))
        twin.step(currents, act)
        diff_q = max(diff_q, np.abs(b.state.q[0] - twin.q).max())
        diff_u = max(diff_u, max(np.abs(b.state.u[0, c] - twin.u(c)).max()
                                 for c in range(n_cars)))
        scale_q = max(scale_q, np.abs(twin.q).max())
        scale_u = max(scale_u, np.abs(twin.X[: -twin.n]).max())
    assert b.state.status[0] == 0
    assert out[0, 0, b.schema.column("x_front")] > 4.0  # the front car is well on the bridge
    assert scale_q > 0.0 and scale_u > 0.0
    assert diff_q < 1e-9 * scale_q
    assert diff_u < 1e-9 * scale_u


def _against_dense_twin(contact: str, forces: dict, compare, steps: int = 300,
                        rel: float = 1e-9, **scenario):
    """Steps the kernel and its dense twin side by side on a rough short-wave track (2 cars,
    tight tolerances on every iteration), ``compare(out, batch, twin)`` after each step;
    asserts the states agree to 1e-9 relative and the first car's axles reached the bridge;
    returns the last step's output rows and the batch. ``forces`` {(car, actuator): force [N]} holds the actuator forces."""
    from limenv.vehicle.contact import HertzContact

    b = BatchSimulator([Scenario(speed_kmh=80.0, run_in=3.0, n_cars=2, contact=contact,
                                 band=(0.3, 80.0), short_wave="sato_rough", lim_tol=1e-12,
                                 hertz=HertzContact(tol=1e-12), **scenario)])
    b.reset(0, np.random.default_rng(3))
    twin = DenseTwin(b)
    currents = np.ones(b.n_motors)
    act = np.zeros((2, b.n_actuators // 2))
    for where, force in forces.items():
        act[where] = force
    diff_q = diff_u = scale_q = scale_u = 0.0
    for _ in range(steps):
        out, _ = b.step(1, currents[None], act.reshape(1, -1))
        twin.step(currents, act)
        diff_q = max(diff_q, np.abs(b.state.q[0] - twin.q).max())
        diff_u = max(diff_u, max(np.abs(b.state.u[0, c] - twin.u(c)).max() for c in range(2)))
        scale_q = max(scale_q, np.abs(twin.q).max())
        scale_u = max(scale_u, np.abs(twin.X[: -twin.n]).max())
        compare(out, b, twin)
    assert b.state.status[0] == 0
    assert out[0, 0, b.layout.x_front] > 3.0  # the front car's axles are on the bridge
    assert diff_q < rel * scale_q
    assert diff_u < rel * scale_u
    return out, b


def test_hertz_kernel_equals_dense_twin():
    """contact='hertz': the kernel (Newton on the contact forces inside the condensed step)
    and the dense twin (plain fixed point on the full matrices) agree to 1e-9 relative, on a
    rough short-wave track, with tight tolerances on both iterations."""
    worst = {"diff": 0.0, "scale": 0.0}

    def wheel_loads(out, b, twin):
        got = out[0, 0, b.layout.wheel_load:b.layout.wheel_load + 16]
        worst["diff"] = max(worst["diff"], np.abs(got - twin.ct_P.ravel()).max())
        worst["scale"] = max(worst["scale"], np.abs(twin.ct_P).max())

    _against_dense_twin("hertz", {}, wheel_loads)
    assert worst["diff"] < 1e-9 * worst["scale"]


def test_step_chunking_is_bitwise_irrelevant():
    """Stepping 1 + 99 steps or 100 at once gives identical states (determinism)."""
    sc = Scenario(speed_kmh=80.0, run_in=2.0, n_cars=2)
    a, c = Simulator(sc), Simulator(sc)
    a.reset(5)
    c.reset(5)
    ra = np.vstack([a.step(1).rows, a.step(99).rows])
    rc = c.step(100).rows
    np.testing.assert_array_equal(ra, rc)


def test_static_loads_balance_the_train_weight():
    """On a perfect rigid track the wheels carry weight + LIM attraction and the plates
    carry the attraction back: the track receives exactly the train weight."""
    sc = Scenario(speed_kmh=60.0, irregularity="none", run_in=40.0, n_cars=2)
    sim = Simulator(sc)
    sim.reset(0)
    view = sim.step(50)
    car = sim.batch.car
    g = sc.vehicle.gravity
    weight = sc.vehicle.car_mass(sc.load) * g
    wheels = view["wheel_load"][-1].sum()
    lim = view["lim_force"][-1].sum()
    assert wheels == pytest.approx(sc.n_cars * weight + lim, rel=1e-12)
    assert lim == pytest.approx(sc.n_cars * 2 * sc.lim.design_force, rel=1e-12)
    np.testing.assert_allclose(view["wheel_load"][-1], np.broadcast_to(
        car.static_wheel_loads, view["wheel_load"][-1].shape), rtol=1e-12)
    np.testing.assert_allclose(view["gap"], sc.lim.design_gap, rtol=1e-12)


def test_batch_members_are_independent():
    """A batch of two equals two single simulations (the parallel kernel too)."""
    s1 = Scenario(speed_kmh=60.0, run_in=2.0, n_cars=1)
    s2 = Scenario(speed_kmh=85.0, run_in=2.0, n_cars=1, load="AW0")
    for parallel in (False, True):
        batch = BatchSimulator([s1, s2], parallel=parallel)
        batch.reset(0, np.random.default_rng(1))
        batch.reset(1, np.random.default_rng(2))
        out, _ = batch.step(200)
        for i, (sc, seed) in enumerate(((s1, 1), (s2, 2))):
            single = Simulator(sc)
            single.reset(seed)
            np.testing.assert_array_equal(single.step(200).rows, out[i])


def test_physical_failure_stops_with_a_clear_error_and_keeps_the_history():
    """A rough track (FRA class 4) at 90 km/h under a flat reaction plate (one that does
    not follow the track) closes a motor gap to the clearance: the run stops with the
    status named and the steps so far kept (never garbage)."""
    from limenv.sim import SimulationError

    sim = Simulator(Scenario(speed_kmh=90.0, irregularity="fra4", n_cars=1, load="AW0",
                             plate_follows_track=False))
    with pytest.raises(SimulationError, match="struck the reaction plate") as info:
        sim.run(seed=3)
    res = info.value.results
    assert 0 < res.rows.shape[0] < sim.n_steps
    assert np.isfinite(res.rows).all()
    assert res["gap_min"][-1].min() <= sim.scenario.lim.min_clearance


def test_bad_scenarios_name_the_parameter():
    for kwargs, name in [({"speed_kmh": 0.0}, "speed_kmh"), ({"load": "AW1"}, "load"),
                         ({"run_in": -1.0}, "run_in"), ({"dt": -1e-3}, "dt"),
                         ({"n_cars": 0}, "n_cars"), ({"band": (5.0, 2.0)}, "band")]:
        with pytest.raises(ValueError, match=name):
            Scenario(**kwargs)
    with pytest.raises(ValueError, match="irregularity"):
        Scenario(irregularity="fra9")


def test_creep_kernel_equals_dense_twin():
    """contact='creep': the kernel and the dense twin (full matrices, plain fixed point on
    the Hertz and the guidance forces) agree to 1e-9 relative on a rough track with the
    first car's axles on the bridge, where the deck's lateral motion and slope enter the
    creepages and the contact forces load the deck."""
    worst = {"diff": 0.0, "scale": 0.0}

    def wheel_forces(out, b, twin):
        Q = twin.cr_Q.reshape(2, 4, 2)
        worst["diff"] = max(worst["diff"], np.abs(b.contact_scratch.Q[0] - twin.cr_Q).max())
        worst["scale"] = max(worst["scale"], np.abs(Q).max())
        # the outputs are in the plane of the rails (tilt_gravity): the wheel's force on its
        # rail -Q less theta P, theta the deck's roll plus the cross-level at the wheelset
        m = worst.setdefault("m", model_view(b))
        P = twin.ct_P.reshape(2, 4, 2)
        xf = out[0, 0, b.layout.x_front]
        theta = np.array([[b.ws.w1[0, c, k] + irregularity_at(
            m.irr[0], m.irr_x0[0], m.irr_dx, xf + m.car_off[c] + m.iface_off[k], 1, 1.0)[0]
            for k in m.ws_iface[:, 1]] for c in range(2)])
        plane = -Q - theta[:, :, None] * P
        # Q/P per wheel, the worse wheel of each wheelset
        want = (np.abs(plane) / P).max(axis=2).ravel()
        np.testing.assert_allclose(out[0, 0, b.layout.qp_wheel:b.layout.qp_wheel + 8], want,
                                   rtol=1e-8)
        # each wheel's force on its rail is the reverse of the rail's on it
        got_q = out[0, 0, b.layout.wheel_lateral_force:b.layout.wheel_lateral_force + 16]
        np.testing.assert_allclose(got_q, plane.ravel(), rtol=1e-8, atol=1e-9 * np.abs(Q).max())

    out, b = _against_dense_twin("creep", {(0, 2): 2e3}, wheel_forces)  # lateral actuator force
    assert np.abs(out[0, 0, b.layout.lateral_force:b.layout.lateral_force + 8]).max() > 0.0
    assert worst["diff"] < 1e-9 * worst["scale"]
