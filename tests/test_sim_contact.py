"""Elastic wheel-rail contact (contact='hertz'): oracles of docs/CONTACT.md.

- static: each wheel compressed by G P0^(2/3), the static deck load as on the rigid track;
- P2 force of a dipped joint against the Jenkins formula with the track layer's Mt, Kt, Ct;
- long waves: 'hertz' and 'rigid' agree for wavelengths of 10 m and more;
- loss of contact reported, the passage goes on.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import butter, filtfilt

from limenv.sim import Scenario, Simulator
from limenv.track import MeasuredProfile
from limenv.vehicle import VehicleConfig, build_car
from limenv.vehicle.contact import HertzContact, jenkins_p2, zhai_hertz_constant
from limenv.vehicle.hertz_car import build_hertz_car

JOINT_X = -20.0  # dipped joint on the approach track (rigid ground) [m]


def _joint_profile(angle: float, ramp: float = 2.0, depth_step: float = 0.0):
    """Both rails dip linearly by ``angle / 2`` into the joint at JOINT_X and rise out of
    it (total angle ``angle``), or, with ``depth_step``, drop by that step there."""
    x = np.arange(-120.0, 260.0, 0.002)
    d = np.abs(x - JOINT_X)
    z = np.where(d < ramp, -0.5 * angle * (ramp - d), 0.0)
    if depth_step:
        z = np.where(x >= JOINT_X, -depth_step, 0.0)
    return MeasuredProfile(x, np.vstack([z, z, 0.0 * z, 0.0 * z]), "dipped joint")


def test_hertz_constant_and_track_layer_follow_their_formulas():
    c = HertzContact()
    assert c.G == pytest.approx(4.57e-8 * 0.365 ** -0.149, rel=1e-12)
    assert zhai_hertz_constant(0.5) == pytest.approx(4.57e-8 * 0.5 ** -0.149, rel=1e-12)
    # docs/CONTACT.md: about 0.08 mm and 1.0 GN/m at 55 kN
    assert c.compression(55e3) == pytest.approx(0.077e-3, rel=0.05)
    assert c.tangent_stiffness(55e3) == pytest.approx(1.07e9, rel=0.05)
    assert c.force(c.compression(61e3)) == pytest.approx(61e3, rel=1e-12)
    assert c.force(-1e-5) == 0.0
    k = 40e6 / 0.6
    beta = (k / (4 * 206e9 * 3217e-8)) ** 0.25
    assert c.track_stiffness == pytest.approx(2 * k / beta, rel=1e-12)
    assert c.track_mass == pytest.approx(1.5 * 60.64 / beta, rel=1e-12)
    assert c.track_damping == pytest.approx(1.5 * 50e3 / 0.6 / beta, rel=1e-12)


def test_rail_receptance_is_the_beam_on_winkler_foundation():
    """The closed form against the Fourier integral of EI w'''' + s w = F delta(x),
    w(0) / F = (1 / pi) int_0^inf dxi / (EI xi^4 + s), at rest, near the rail-on-pad
    frequency and above it."""
    c = HertzContact()
    ei = c.rail_modulus * c.rail_inertia
    k, damp = c.fastener_stiffness / c.fastener_spacing, c.fastener_damping / c.fastener_spacing
    xi = np.linspace(0.0, 60.0, 600_001)
    for f in (0.0, 100.0, 167.0, 400.0):
        w = 2 * np.pi * f
        s = k + 1j * w * damp - c.rail_mass * w ** 2
        ref = np.trapezoid(1.0 / (ei * xi ** 4 + s), xi) / np.pi
        assert c.rail_receptance(w) == pytest.approx(ref, rel=1e-6), f
    assert c.rail_receptance(0.0).real == pytest.approx(1.0 / c.track_stiffness, rel=1e-12)


def test_track_layer_follows_the_continuous_rail_up_to_300_hz():
    """The one-DOF layer (Rayleigh-Ritz with the static shape) has the rail's exact static
    point stiffness, and its receptance stays within 0-23 % of the continuous rail's up to
    300 Hz, which 0.1 m waves reach at 108 km/h (docs/CONTACT.md: the band of the short waves)."""
    c = HertzContact()
    w = 2 * np.pi * np.linspace(0.0, 300.0, 3001)
    ratio = np.abs(c.layer_receptance(w)) / np.abs(c.rail_receptance(w))
    assert ratio[0] == pytest.approx(1.0, rel=1e-12)
    assert ratio.min() >= 1.0 - 1e-9
    assert ratio.max() == pytest.approx(1.224, abs=0.005)


@pytest.mark.parametrize("bad", [{"wheel_radius": 0.0}, {"fastener_stiffness": -1.0},
                                 {"tol": 0.0}, {"hertz_constant": 1.0}])
def test_bad_contact_data_is_refused(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        HertzContact(**bad)


def test_bad_contact_mode_is_refused():
    with pytest.raises(ValueError, match="contact"):
        Scenario(contact="elastic")
    with pytest.raises(TypeError, match="contact"):
        Scenario(contact=1)
    with pytest.raises(TypeError, match="hertz"):
        Scenario(contact="hertz", hertz="stiff")


@pytest.mark.parametrize("load", ["AW0", "AW2"])
def test_static_deck_load_is_that_of_the_rigid_track(load):
    rigid, hertz = build_car(load=load), build_hertz_car(load=load)
    scale = np.abs(rigid.f_static).max()
    np.testing.assert_allclose(hertz.f_static, rigid.f_static, rtol=0, atol=1e-12 * scale)
    # the wheel loads carry the whole car (the LIM attraction is internal to car + deck)
    g = VehicleConfig().gravity
    assert rigid.static_wheel_loads.sum() - 2 * VehicleConfig().lim.design_force == \
        pytest.approx(rigid.mass * g, rel=1e-12)
    assert hertz.n_free == 31


def test_static_state_is_each_wheels_hertz_compression():
    """On a perfect rigid track the free wheelsets stay at the static equilibrium: every
    wheel carries its static load with the compression G P0^(2/3)."""
    sc = Scenario(n_cars=1, irregularity="none", contact="hertz")
    sim = Simulator(sc)
    sim.reset(0)
    view = sim.step(300)  # 0.3 s on the approach track, before the bridge
    assert view.status == 0
    m = sim.batch.contact_passages
    P0 = sim.batch.car.static_wheel_loads
    np.testing.assert_allclose(m.d0[0], sc.hertz.G * P0 ** (2.0 / 3.0), rtol=1e-12)
    loads = view["wheel_load"][:, 0]
    np.testing.assert_allclose(loads, np.broadcast_to(P0, loads.shape), rtol=1e-9)
    assert np.all(view["contact_loss"] == 0)


def _joint_passage(kmh, dt, angle=4e-3, depth_step=0.0, vehicle=None, after=0.03):
    """A car over the joint. The reaction plate shares the rails' profile (the magnetic gap
    does not see the dip), except under a step, where the plate's slope would strike the
    motor: there it stays on the deck."""
    prof = _joint_profile(angle, depth_step=depth_step)
    sc = Scenario(speed_kmh=kmh, n_cars=1, irregularity=prof, band=(0.06, 1e4), run_in=30.0,
                  taper=5.0, dt=dt, contact="hertz", plate_follows_track=not depth_step,
                  vehicle=vehicle if vehicle is not None else VehicleConfig())
    sim = Simulator(sc)
    sim.reset(0)
    n = int(((30.0 + JOINT_X + 2.0) / sc.speed + after) / dt)
    return sc, sim, sim.step(n)


@pytest.mark.parametrize("kmh", [30.0, 60.0, 90.0])
def test_dipped_joint_p2_force_matches_jenkins(kmh):
    """Jenkins et al. (1974): an unsprung mass Mu on the track's Mt, Kt, Ct at a joint of
    total angle 2 alpha. The formula has no primary suspension: its damper is switched off
    (its spring, 2 MN/m, is 2 % of Kt). P2 is the peak of the wheel load low-passed at
    150 Hz (P2 mode at 64 Hz; the P1 peak of the Hertz spring on the rail mass is near
    600 Hz)."""
    veh = VehicleConfig(primary_vertical_damping=0.0)
    dt = 1e-4
    sc, sim, view = _joint_passage(kmh, dt, vehicle=veh)
    assert view.status == 0
    P = view["wheel_load"][:, 0, 0, 0]
    b, a = butter(4, 150.0 * 2 * dt)
    Pf = filtfilt(b, a, P)
    xf = view["x_front"]
    win = (xf >= JOINT_X) & (xf <= JOINT_X + 0.03 * sc.speed)
    P0 = sim.batch.car.static_wheel_loads[0, 0]
    ref = jenkins_p2(P0, 4e-3, sc.speed, veh.wheelset_mass / 2, sc.hertz)
    assert (Pf[win].max() - P0) == pytest.approx(ref - P0, rel=0.10)


def test_step_down_lifts_the_wheel_and_the_passage_goes_on():
    sc, sim, view = _joint_passage(90.0, 2.5e-4, angle=0.0, depth_step=2e-3, after=0.05)
    assert view.status == 0
    lost = view["contact_loss"][:, 0, 0]  # front wheelset of the car
    assert lost.max() == 1.0
    off = lost == 1.0
    np.testing.assert_array_equal(view["wheel_load"][:, 0, 0][off], 0.0)
    np.testing.assert_array_equal(view["dpp"][:, 0, 0][off], 1.0)
    # in contact ahead of the step (its band-filtered edge is a few cm wide)
    assert not np.any(off[view["x_front"] < JOINT_X - 0.1])
    assert lost[-1].max() == 0.0  # back on the rail


def test_rigid_passage_ignores_the_contact_data():
    """The Hertz data does not reach the rigid model (which the rest of the suite checks
    against its oracles): any HertzContact gives the same rows bit for bit."""
    base = Scenario(n_cars=1, speed_kmh=80.0, band=(0.5, 80.0))
    other = Scenario(n_cars=1, speed_kmh=80.0, band=(0.5, 80.0),
                     hertz=HertzContact(wheel_radius=0.42, fastener_stiffness=25e6))
    a = Simulator(base).run(seed=2)
    b = Simulator(other).run(seed=2)
    assert np.array_equal(a.rows, b.rows)
    assert a["contact_loss"].size == 0


def test_long_waves_give_the_rigid_response():
    """For wavelengths of 10 m and more (band 10-80 m) the elastic contact changes the
    car-body accelerations and the deck's response by less than 2 %.

    The car-body vertical acceleration is compared after the ride filter (band-pass
    0.4-10 Hz, EN 14363; ``limenv.sim.indices``): its raw peak comes from the wheelsets crossing the angle break
    of the deck at a pier (two simply supported spans), a short-wave input the elastic
    contact answers with its P2 mode (about 60 Hz), the rigid wheelset kinematically; raw,
    it differs by about 7 %."""
    out = {}
    for contact in ("rigid", "hertz"):
        sc = Scenario(speed_kmh=70.0, n_cars=2, band=(10.0, 80.0), contact=contact)
        res = Simulator(sc).run(seed=4)
        out[contact] = {**res.paper_maxima(), **res.filtered_indices()}
    for key in ("carbody_vertical_acceleration_cms2_filtered",
                "carbody_lateral_acceleration_cms2", "carbody_lateral_acceleration_cms2_filtered",
                "deck_vertical_displacement_mm", "deck_vertical_acceleration_cms2_filtered"):
        assert out["hertz"][key] == pytest.approx(out["rigid"][key], rel=0.02), key


@pytest.mark.slow
def test_wheel_loads_converge_with_the_band_edge_only_on_elastic_contacts():
    """Band independence (docs/CONTACT.md): moving the short band edge from 0.3 m to 0.1 m (Sato
    short waves, 70 km/h, the paper's 4-car tare train, mean over seeds 1-5 of each
    passage's largest dP/P) changes the elastic contact's dP/P, raw and filtered, by less
    than 15 %, and the rigid wheelsets' raw dP/P by more: the waves of 0.1-0.3 m (65-194 Hz)
    reach the wheel load through the Hertz spring and the track layer, not as the imposed
    acceleration of the wheelset's mass. (Measured over seeds 1-10: hertz +6.2 % raw,
    +0.7 % filtered, rigid +195 % raw; docs/CONTACT.md.)"""
    seeds = range(1, 6)
    mean = {}
    for contact in ("hertz", "rigid"):
        for edge in (0.3, 0.1):
            sim = Simulator(Scenario(load="AW0", band=(edge, 80.0), short_wave="sato",
                                     contact=contact))
            rows = [sim.run(seed=s) for s in seeds]
            assert all(r.status == 0 for r in rows)
            idx = [r.filtered_indices() for r in rows]
            mean[contact, edge] = (np.mean([r.paper_maxima()["offload_factor"] for r in rows]),
                                   np.mean([i["offload_factor_filtered"] for i in idx]))
    for k, what in enumerate(("raw", "filtered")):
        change = mean["hertz", 0.1][k] / mean["hertz", 0.3][k] - 1.0
        assert abs(change) < 0.15, (what, change)
    assert mean["rigid", 0.1][0] / mean["rigid", 0.3][0] - 1.0 > 0.15


def test_env_and_sweep_take_the_contact_mode():
    import gymnasium as gym

    import limenv  # noqa: F401  (registers LimBridge-v0)
    from limenv.sweep.spec import check_value

    env = gym.make("LimBridge-v0", contact="hertz", n_cars=1)
    env.reset(seed=1)
    env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    assert env.unwrapped.last_outputs.shape[1] == sim_width_with_contact(1)
    env.close()
    with pytest.raises(ValueError, match="contact"):
        gym.make("LimBridge-v0", contact="soft")
    assert check_value("parameters.contact", "contact", "hertz") == "hertz"
    with pytest.raises(ValueError, match="parameters.contact"):
        check_value("parameters.contact", "contact", "soft")


def sim_width_with_contact(n_cars: int) -> int:
    """Output row width of a 'hertz' passage: the rigid one plus, per car, a loss-of-contact
    flag and a rail displacement per wheel (8 + 8) and the vertical displacement and roll of
    each free wheelset (4 + 4)."""
    return Simulator(Scenario(n_cars=n_cars)).batch.layout.width + 24 * n_cars
