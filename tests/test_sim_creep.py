"""contact='creep' in the coupled step: the guided wheelsets against the lateral models of
limenv.vehicle.lateral (hunting on rigid straight track), force balance, bad input."""

import numpy as np
import pytest

from limenv.sim import BatchSimulator, Scenario, Simulator
from limenv.vehicle.creep_car import build_creep_car, rigid_track_lateral_model
from limenv.vehicle.guidance import CreepContact, guidance_model
from limenv.vehicle.lateral import (
    LateralRun,
    critical_speed_eigen,
    growth_rate,
    lateral_car,
    simulate,
)

R0 = 0.365  # HertzContact's wheel radius
WHEELSET_Y = [31, 33, 35, 37]  # the guided wheelsets' lateral DOF


@pytest.mark.parametrize("load", ["AW2", "AW0"])
def test_linearised_creep_car_has_the_lateral_cars_critical_speed(load):
    """The coupled car (39 DOF: vertical, Hertz contacts and rail masses included) linearised
    on rigid track loses stability where the 17-DOF lateral car does (277.3 km/h AW2,
    230.5 km/h AW0, both with gravity on the tilted bodies), within 1 %: the vertical DOF
    do not shift the hunting onset."""
    car = build_creep_car(load=load, speed=20.0)
    model = rigid_track_lateral_model(car)
    speeds = np.arange(150.0, 400.0, 10.0) / 3.6
    coupled = critical_speed_eigen(model, guidance_model(CreepContact(), R0, model.wheel_loads),
                                   speeds)
    ref = lateral_car(load=load)
    lateral = critical_speed_eigen(ref, guidance_model(CreepContact(), R0, ref.wheel_loads),
                                   speeds)
    assert coupled == pytest.approx(lateral, rel=0.01)


def _coupled_run(kmh: float, duration: float, y0: float = 2e-3) -> LateralRun:
    """The coupled step on the rigid approach track (no irregularity), every wheelset
    displaced ``y0`` at the start."""
    V = kmh / 3.6
    sc = Scenario(n_cars=1, contact="creep", speed_kmh=kmh, irregularity="none",
                  run_in=V * duration + 5.0, run_out=1.0)
    sim = Simulator(sc)
    sim.reset(0)
    st = sim.batch.state
    st.u[0, 0, WHEELSET_Y] = y0
    q = [st.u[0, 0].copy()]
    n = int(round(duration / sc.dt))
    for _ in range(n):
        sim.step(1)
        q.append(st.u[0, 0].copy())
    assert st.status[0] == 0
    return LateralRun(time=sc.dt * np.arange(n + 1), q=np.array(q), speed=V, iterations=0)


@pytest.mark.slow
@pytest.mark.parametrize("kmh", [270.0, 300.0])
def test_coupled_step_hunts_as_its_rigid_track_twin(kmh):
    """A 2 mm lateral disturbance: the coupled step (nonlinear LIM, Hertz loads, guidance
    forces iterated in the condensed step) and the lateral integrator of
    limenv.vehicle.lateral on the same car's matrices (``rigid_track_lateral_model``) grow or
    decay at the same rate, within 0.1 1/s, on either side of the onset."""
    duration = 6.0
    coupled = _coupled_run(kmh, duration)
    car = build_creep_car(speed=kmh / 3.6)
    model = rigid_track_lateral_model(car, Scenario().vehicle)
    q0 = coupled.q[0]
    twin = simulate(model, guidance_model(CreepContact(), R0, model.wheel_loads), kmh / 3.6, q0,
                    duration)
    g_step, g_twin = growth_rate(coupled, WHEELSET_Y), growth_rate(twin, WHEELSET_Y)
    assert abs(g_step - g_twin) < 0.1
    if kmh < 280.0:
        assert g_step < -0.3 and g_twin < -0.3  # well below the onset: decays


def test_creep_static_equilibrium_balances_the_weight_without_lateral_force():
    """On a perfect track the guided wheelsets stay centred: the wheels carry weight + LIM
    attraction, the lateral forces on the track vanish (the spin and gravitational parts
    of the two wheels cancel) and Q/P is the same on every wheel."""
    sc = Scenario(speed_kmh=60.0, irregularity="none", run_in=40.0, n_cars=2, contact="creep")
    sim = Simulator(sc)
    sim.reset(0)
    view = sim.step(200)
    weight = sc.vehicle.car_mass(sc.load) * sc.vehicle.gravity
    lim = view["lim_force"][-1].sum()
    assert view["wheel_load"][-1].sum() == pytest.approx(sc.n_cars * weight + lim, rel=1e-9)
    assert np.abs(view["lateral_force"][-1]).max() < 1e-6 * weight
    qp = view["qp_wheel"][-1]
    assert np.ptp(qp) < 1e-9 and qp.min() > 0.0
    assert np.abs(sim.batch.state.u[0][:, WHEELSET_Y]).max() < 1e-9


def test_creep_bad_input_names_the_parameter():
    with pytest.raises(TypeError, match="creep"):
        Scenario(contact="creep", creep="dry")
    with pytest.raises(ValueError, match="speed"):
        build_creep_car(speed=0.0)
    with pytest.raises(ValueError, match="contact"):
        Scenario(contact="kalker")
    # a batch's passages share the creep data
    with pytest.raises(ValueError, match="creep"):
        BatchSimulator([Scenario(contact="creep"),
                        Scenario(contact="creep", creep=CreepContact(friction=0.2))])


def test_creep_passage_speed_rebuilds_the_car():
    """The creep damping is f/V: a reset to another speed condenses the car built for it
    (the same as a batch built at that speed from the start)."""
    a = BatchSimulator([Scenario(contact="creep", speed_kmh=60.0, n_cars=1, run_in=5.0)])
    a.reset(0, np.random.default_rng(1), Scenario(contact="creep", speed_kmh=90.0, n_cars=1,
                                                  run_in=5.0))
    c = BatchSimulator([Scenario(contact="creep", speed_kmh=90.0, n_cars=1, run_in=5.0)])
    np.testing.assert_array_equal(a.passages.C[0], c.passages.C[0])
    np.testing.assert_array_equal(a.contact_passages.damp[0], c.contact_passages.damp[0])
