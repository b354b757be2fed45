"""contact='linear': the Hertz contact linearised about the static load, through every
entry point, against its dense twin and against the Hertz contact it linearises."""

import json
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from test_sim_kernel import _against_dense_twin

import limenv  # noqa: F401  (registers LimBridge-v0)
from limenv.sim import Scenario, Simulator
from limenv.sim.contacts import CONTACT_MODES, CONTACTS
from limenv.track import MeasuredProfile
from limenv.vehicle.contact import HertzContact


def test_linear_kernel_equals_dense_twin():
    """The kernel (the excitation k_H0 r outside the condensed car matrices) and the dense
    twin (full matrices, a spring k_H0 per wheel) agree to 1e-9 relative on a rough
    short-wave track with the cars on the bridge, wheel loads included (the runner of the
    Hertz and creep twins, ``test_sim_kernel``)."""
    worst = {"diff": 0.0, "scale": 0.0}

    def wheel_loads(out, b, twin):
        got = out[0, 0, b.layout.wheel_load:b.layout.wheel_load + 16]
        worst["diff"] = max(worst["diff"], np.abs(got - twin.ct_P.ravel()).max())
        worst["scale"] = max(worst["scale"], np.abs(twin.ct_P).max())

    _against_dense_twin("linear", {(0, 1): 2e3}, wheel_loads)
    assert worst["diff"] < 1e-9 * worst["scale"]


def _wheel_loads(contact: str, scale: float) -> np.ndarray:
    """Wheel loads of one car at 60 km/h over a cosine dip of depth ``scale`` x 1 mm and
    length 2 m on the rigid approach (x = -35 m; a measured profile, so every contact sees
    the same track), until the front axle is 5 m short of the bridge."""
    x = np.arange(-200.0, 300.0, 0.05)
    dip = np.where(np.abs(x + 35.0) < 1.0, -0.5e-3 * (1 + np.cos(np.pi * (x + 35.0))), 0.0)
    z = scale * dip
    profile = MeasuredProfile(x, np.stack([z, 0.5 * z, 0 * x, 0 * x]))
    sc = Scenario(speed_kmh=60.0, n_cars=1, contact=contact, irregularity=profile, taper=0.0)
    sim = Simulator(sc)
    sim.reset(0)
    view = sim.step(int(55.0 / sc.speed / sc.dt))
    return view["wheel_load"].reshape(view.rows.shape[0], -1)


def test_linear_is_the_first_order_of_the_hertz_contact():
    """Over a dip on rigid ground, the Hertz contact's wheel-load response minus the linear
    one is second order in the amplitude: with the responses measured from the passage
    without the dip, halving the dip halves their relative difference (order 1.0 +- 0.15)."""
    base = {c: _wheel_loads(c, 0.0) for c in ("hertz", "linear")}
    rel = []
    for scale in (1.0, 0.5):
        h = _wheel_loads("hertz", scale) - base["hertz"]
        lin = _wheel_loads("linear", scale) - base["linear"]
        rel.append(np.abs(h - lin).max() / np.abs(lin).max())
    order = np.log2(rel[0] / rel[1])
    assert 0.85 < order < 1.15, (rel, order)
    assert 1e-4 < rel[0] < 0.2


def test_linear_static_loads_and_tension_flag():
    """A perfect track keeps every wheel at its static load (the equilibrium of the Hertz
    car); a wheel whose linear spring goes into tension keeps it (no loss of contact in the
    model) and is flagged in contact_loss."""
    sim = Simulator(Scenario(n_cars=1, irregularity="none", contact="linear", run_in=20.0))
    sim.reset(0)
    view = sim.step(200)
    P0 = sim.batch.contact_passages.P0[0].ravel()
    np.testing.assert_allclose(view["wheel_load"][-1].ravel(), P0, rtol=1e-9)
    assert not view["contact_loss"].any()
    # a 20 mm step down: the linear wheel loads go below zero and stay finite
    x = np.arange(-200.0, 300.0, 0.05)
    z = np.where(x > -45.0, -20e-3, 0.0)  # a step down on the approach
    profile = MeasuredProfile(x, np.stack([z, z, 0 * x, 0 * x]))
    sim = Simulator(Scenario(n_cars=1, irregularity=profile, contact="linear", taper=0.0,
                             speed_kmh=40.0))
    sim.reset(0)
    view = sim.step(2500)
    P = view["wheel_load"]
    assert np.isfinite(P).all() and P.min() < 0.0
    np.testing.assert_array_equal(view["contact_loss"] == 1.0, (P <= 0.0)[..., :, :])


def test_linear_contact_through_the_entry_points(tmp_path):
    """The registry's fourth contact works through Scenario, gym.make (single and vector),
    the sweeps' parameter check, the CLI and the history file."""
    from limenv.sweep.spec import check_value

    assert "linear" in CONTACT_MODES and CONTACTS["linear"].name == "linear"
    env = gym.make("LimBridge-v0", contact="linear", n_cars=1, n_modes=8)
    env.reset(seed=1)
    _, reward, *_ = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    assert np.isfinite(reward)
    env.close()
    venv = gym.make_vec("LimBridge-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        contact="linear", n_cars=1, n_modes=8)
    venv.reset(seed=1)
    _, rewards, *_ = venv.step(np.zeros(venv.action_space.shape, dtype=np.float32))
    assert np.isfinite(rewards).all()
    venv.close()
    assert check_value("parameters.contact", "contact", "linear") == "linear"
    hist = tmp_path / "linear.csv"
    cmd = [sys.executable, "-m", "limenv.cli", "simulate", "--contact", "linear", "--cars", "1",
           "--modes", "8", "--speed", "80", "--json", "--history", str(hist)]
    done = subprocess.run(cmd, capture_output=True, text=True, check=True)
    summary = json.loads(done.stdout)
    assert np.isfinite(summary["deck_vertical_displacement_mm"])
    from limenv.sim.history import read_history

    columns, meta = read_history(hist)
    assert any(name.startswith("contact_loss.") for name in columns)
    assert any(name.startswith("wheelset_z.") for name in columns)
    assert "linear" in json.dumps(meta)


def test_hertz_tolerance_of_the_linear_contact_is_not_needed():
    """The linear contact converges with the LIM alone: a contact tolerance that the Hertz
    contact could never meet changes nothing."""
    rows = []
    for tol in (1e-3, 1e-14):
        sim = Simulator(Scenario(n_cars=1, contact="linear", run_in=5.0,
                                 hertz=HertzContact(tol=tol)))
        sim.reset(2)
        view = sim.step(400)
        assert view.status == 0
        rows.append(view.rows)
    np.testing.assert_array_equal(rows[0], rows[1])


@pytest.mark.parametrize("contact", CONTACT_MODES)
def test_every_registered_contact_builds_and_steps(contact):
    """Every registry entry runs a short passage to its end state without a failure."""
    sim = Simulator(Scenario(n_cars=1, contact=contact, run_in=3.0, speed_kmh=90.0))
    sim.reset(1)
    assert sim.step(300).status == 0


@pytest.mark.parametrize("contact", ["rigid", "hertz", "creep"])
def test_qp_series_keep_their_meaning_under_every_contact(contact):
    """qp_flange is all of H on the flange-side wheel under every contact (recomputed here
    from the H and P series), qp_wheel the per-wheel |Q| / P from wheel_lateral_force; where
    the wheelsets follow the track the per-wheel force is H on the flange-side wheel, so the
    two agree."""
    from limenv.metrics import derailment_factor, wheel_derailment_factor

    sim = Simulator(Scenario(n_cars=1, contact=contact, run_in=5.0, speed_kmh=80.0,
                             irregularity="german_high"))
    sim.reset(4)
    view = sim.step(600)
    H, P = view["lateral_force"], view["wheel_load"]
    np.testing.assert_array_equal(view["qp_flange"],
                                  derailment_factor(H, P[..., 0], P[..., 1], split="flange"))
    per_wheel = wheel_derailment_factor(view["wheel_lateral_force"], P).max(axis=-1)
    np.testing.assert_array_equal(view["qp_wheel"], per_wheel)
    if contact == "creep":
        assert np.abs(view["qp_wheel"] - view["qp_flange"]).max() > 1e-3
    else:
        np.testing.assert_array_equal(view["qp_wheel"], view["qp_flange"])


def test_filtered_qp_is_the_per_wheel_index():
    """On a perfect track each creep wheel carries an almost constant lateral force (the
    cone's normal-force component less the spin creep force, about 1.2 % of its load; the
    deck's deflection modulates it slowly), so the filtered per-wheel index (DC gain 1, a
    2 m mean) is the raw one within a few per cent; the wheelset's H, which the flange split
    puts on one wheel, is zero there."""
    res = Simulator(Scenario(n_cars=1, contact="creep", irregularity="none",
                             speed_kmh=60.0)).run(seed=0)
    raw = res.extra_indices()["derailment_factor_wheel"]
    filtered = res.filtered_indices()["derailment_factor_filtered"]
    assert 0.005 < raw < 0.03
    assert filtered == pytest.approx(raw, rel=3e-2) and filtered <= raw
    assert res.paper_maxima()["derailment_factor"] < 0.2 * raw


@pytest.mark.parametrize("contact", ["hertz", "creep", "linear"])
def test_wheelset_series_are_the_free_wheelsets_motion(contact):
    """The history's wheelset and rail series are the car's DOF of those names; with creep
    the lateral displacement at the contacts (y + r0 roll) and the yaw relative to the
    perfect track of the approach, with a lateral actuator force moving the wheelsets."""
    sim = Simulator(Scenario(n_cars=1, contact=contact, irregularity="none", run_in=40.0))
    sim.reset(0)
    force = np.zeros(sim.batch.n_actuators)
    force[2] = 5e3  # the front bogie's lateral actuator
    view = sim.step(400, actuator_force=force)
    names = list(sim.batch.car.dof_names)
    u = sim.batch.state.u[0, 0]
    for w in range(4):
        assert view["wheelset_z"][-1, 0, w] == u[names.index(f"wheelset {w} z")]
        assert view["wheelset_roll"][-1, 0, w] == u[names.index(f"wheelset {w} roll")]
        for s, side in enumerate(("left", "right")):
            assert view["rail_z"][-1, 0, w, s] == u[names.index(f"rail {w} {side} z")]
    if contact == "creep":
        r0 = sim.scenario.hertz.wheel_radius
        for w in range(4):
            y = u[names.index(f"wheelset {w} y")] + r0 * u[names.index(f"wheelset {w} roll")]
            assert view["wheelset_y"][-1, 0, w] == pytest.approx(y, rel=1e-9, abs=1e-15)
            assert view["wheelset_yaw"][-1, 0, w] == pytest.approx(
                u[names.index(f"wheelset {w} yaw")], rel=1e-9, abs=1e-15)
        assert np.abs(view["wheelset_y"][-1]).max() > 1e-6
    else:
        assert view["wheelset_y"].shape[-1] == 0
