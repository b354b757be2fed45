"""Curves and cant (limenv.track.alignment, limenv.sim.curve): the alignment's geometry, its
inputs, and the vehicle on the curve against closed forms of quasi-static curving."""

import math

import numpy as np
import pytest

from limenv.sim import Scenario, Simulator
from limenv.track.alignment import Alignment, load_alignment_csv, single_curve
from limenv.vehicle import VehicleConfig
from limenv.vehicle.guidance import CreepContact, guidance_model
from limenv.vehicle.lateral import free_wheelset, simulate

G = 9.81
B0 = CreepContact().half_spacing  # the cant is over the contact-point distance 2 b0


# -- the alignment -------------------------------------------------------------------------

def test_clothoid_closed_forms():
    """A clothoid of length L into radius R: at its end the heading is L / (2R) and the
    offset from the tangent L^2 / (6R); on the arc the versine of a chord c is c^2 / (8R)."""
    R, L = 300.0, 40.0
    a = single_curve(R, 0.1, L, 0.0, 200.0, -100.0, 400.0)
    assert a.heading(0.0) - a.heading(-L) == pytest.approx(L / (2 * R), rel=1e-12)
    off = a.lateral(0.0) - a.lateral(-L) - L * a.heading(-L)
    assert off == pytest.approx(L ** 2 / (6 * R), rel=1e-12)
    c = 20.0
    mid = a.lateral(100.0) - 0.5 * (a.lateral(90.0) + a.lateral(110.0))
    assert mid == pytest.approx(-c ** 2 / (8 * R), rel=1e-9)  # bulging away from the centre
    assert a.cant_at(-L / 2) == pytest.approx(0.05) and a.curvature(-L / 2) == pytest.approx(
        0.5 / R)
    right = single_curve(-R, 0.1, L, 0.0, 200.0, -100.0, 400.0)
    assert right.curvature(50.0) == pytest.approx(-1 / R) and right.cant_at(50.0) == -0.1


def test_alignment_csv_and_its_errors(tmp_path):
    p = tmp_path / "a.csv"
    p.write_text("# recorded\nstation_m,curvature_1_per_m,cant_m\n-300,0,0\n0,0.002,0.05\n"
                 "900,0.002,0.05\n")
    a = load_alignment_csv(p)
    assert a.curvature(-150.0) == pytest.approx(0.001) and a.cant_at(450.0) == 0.05
    s = Scenario(alignment=str(p))
    assert s.track_alignment == a
    cases = {
        "station_m,curvature,cant_m\n": ":1: the header must be",
        "station_m,curvature_1_per_m,cant_m\n0,0,0\n-1,0,0\n": ":3: station -1 m must be",
        "station_m,curvature_1_per_m,cant_m\n0,0,0\n1,0.5,0\n": ":3: curvature 0.5 1/m outside",
        "station_m,curvature_1_per_m,cant_m\n0,0,0\n1,0,x\n": ":3: not a number",
        "station_m,curvature_1_per_m,cant_m\n0,0,0\n1,0,0.3\n": ":3: cant 0.3 m outside",
        "station_m,curvature_1_per_m,cant_m\n0,0,0\n": "at least two rows",
    }
    for k, (text, msg) in enumerate(cases.items()):
        bad = tmp_path / f"bad{k}.csv"
        bad.write_text(text)
        with pytest.raises(ValueError) as err:
            Scenario(alignment=str(bad))
        assert str(err.value).startswith(f"alignment: {bad}")
        assert msg in str(err.value)
    short = tmp_path / "short.csv"
    short.write_text("station_m,curvature_1_per_m,cant_m\n0,0,0\n10,0.001,0\n")
    with pytest.raises(ValueError, match="this passage needs"):
        Scenario(alignment=str(short))


@pytest.mark.parametrize("kwargs, message", [
    (dict(curve_radius=20.0), r"curve_radius must be inf .* \|R\| >= 50 m"),
    (dict(curve_radius="300"), "curve_radius must be a real number"),
    (dict(curve_radius=300.0, cant=250.0), r"cant must be in \[0.0, 200.0\]"),
    (dict(cant=50.0), "set curve_radius too"),
    (dict(curve_radius=300.0, transition=80.0), "transition = 80 m must be at most run_in"),
    (dict(curve_radius=300.0, alignment=Alignment(np.array([-500.0, 900.0]), np.zeros(2),
                                                  np.zeros(2))), "leave curve_radius"),
    (dict(alignment="track.txt"), r"alignment must be the path of an alignment CSV"),
])
def test_bad_curve_inputs(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Scenario(**kwargs)


# -- a free wheelset on a large radius -----------------------------------------------------

@pytest.mark.parametrize("radius", [1500.0, 3000.0])
def test_free_wheelset_rolls_at_the_pure_rolling_offset(radius):
    """A free wheelset (no suspension) at balanced cant on radius R oscillates kinematically
    about the offset where both wheels roll without slip, y = -r0 b0 / (lambda_e R) (towards
    the outer rail), lambda_e the profile pair's equivalent conicity (the 1:20 cone on the
    1:40-inclined rail: dr/dy / 2 at the centre). The centre of the oscillation, the mean
    over its whole cycles, is within 2 % of it, and inside the flangeway clearance."""
    contact = CreepContact()
    r0 = 0.365
    geo = contact.geometry(r0)
    lam = geo.derivative_at_centre()[0] / 2.0
    model = free_wheelset()
    guidance = guidance_model(contact, r0, model.wheel_loads)
    run = simulate(model, guidance, 2.0, np.zeros(2), 50.0, dt=5e-3, curvature=1.0 / radius)
    y = run.q[:, 0]
    c = y - y.mean()
    up = np.nonzero((c[:-1] < 0.0) & (c[1:] >= 0.0))[0]
    assert up.size >= 4
    centre = y[up[0]:up[-1]].mean()
    expected = -r0 * geo.half_spacing / (lam * radius)
    assert centre == pytest.approx(expected, rel=0.02)
    assert abs(centre) < contact.flangeway_clearance
    straight = simulate(model, guidance, 2.0, np.zeros(2), 5.0, dt=5e-3)
    assert np.abs(straight.q).max() < 1e-12  # on straight track it stays centred


# -- the car on a steady curve -------------------------------------------------------------

def _steady(contact: str, radius: float, cant: float, speed_kmh: float, load: str = "AW2"):
    """One car from the tangent through a 50 m transition onto an arc of ``radius`` with
    ``cant`` [m], run on 200 m of the arc; returns the results and the simulator."""
    al = Alignment(np.array([-400.0, -150.0, -100.0, 700.0]),
                   np.array([0.0, 0.0, 1.0 / radius, 1.0 / radius]),
                   np.array([0.0, 0.0, cant, cant]))
    sc = Scenario(speed_kmh=speed_kmh, n_cars=1, contact=contact, irregularity="none",
                  alignment=al, run_in=160.0, load=load)
    sim = Simulator(sc)
    return sim.run(seed=1), sim


def _heights(contact: str, cfg: VehicleConfig):
    """Masses and the heights of their centres of gravity above the line the lateral
    wheel-rail forces act on: the rail head on creep contacts; on the rigid contact the
    wheelset's lateral coordinate carries the primary forces at axle height (paper Eq. 12),
    so the heights are above the axle there."""
    r0 = 0.365 if contact == "creep" else 0.0
    return [(cfg.car_body_mass, r0 + cfg.h3 + cfg.h2 + cfg.h1),
            (2 * cfg.bogie_mass, r0 + cfg.h3), (4 * cfg.wheelset_mass, r0)]


@pytest.mark.parametrize("contact", ["rigid", "creep"])
def test_steady_curving_quasi_static(contact):
    """Steady curving on R = 300 m with 60 mm cant at 60 km/h (cant deficiency 64 mm).

    - The car-body lateral acceleration in the track plane (the outputs' frame) equals the
      uncompensated acceleration a_nc = V^2/R - g h/(2 b0) within 1 %: the car runs at a
      steady offset in the track frame, so its own acceleration there vanishes. (A sensor
      rolling with the body would read g phi_body more: the flexibility coefficient; without
      the gravitational stiffness of tilted bodies the roll comes from the suspension alone.)
    - The lateral forces of the wheelsets on the track sum to -M a_nc (M the car's mass)
      within 1 %.
    - Wheel-load transfer: the exact static roll balance of the whole car (bodies, wheelsets
      and reaction plates) about the x axis of the car centre's track frame, on the line of
      the lateral wheel-rail forces, with the external forces only (the suspension, its
      preloads and their geometric stiffness, and the LIM are internal). Every body's DOF
      is in its own track frame at its station s, which lies e(s) = s^2 / (2R) (the versine)
      to the side of the car centre's: its CG is at Y = e(s) + y (y its lateral DOF; the
      car body's e = 0; the rigid contact's wheelsets y = 0), at the height H of ``_heights``.
      The moments: the pseudo-force with gravity's in-plane part, -m a_nc at H, gives
      +m a_nc H; the weight -m g at Y gives -m g Y; the rail reactions of wheelset l, the
      loads P_L, P_R at Y_l +- B (the contact points turn with the wheelset), give
      B (P_L - P_R) + (P_L + P_R) Y_l; the track holds each plate m down against the
      attraction F_m, which acts at its motor, i.e. at the bogie's Y_m (the attraction's
      preload turning with the plate: the moment F_m (y_bogie - y_plate)), and against the
      LIM's roll moment M_m on the plate: -F_m Y_m - M_m. The sum vanishes:

          B sum_l (P_R - P_L) = a_nc sum_i m_i H_i - g sum_i m_i Y_i + sum_l P_l Y_l
                                - sum_m (F_m Y_m + M_m).

      The weights and the loads nearly cancel in the middle sums, leaving each weight times
      its offset from the bodies carrying it: the car body's CG sits e(l) - y_c (42 mm on
      the rigid contact) outboard of its bogies' frames, which is 20 kN of the 48 kN there.
      The simulated transfer is within 3 % of it (the balance is exact: to 0.05 %).
    - The plates' roll reaction: the car's force on each plate's roll coordinate (what loads
      the deck) is that moment, F_0 y_bogie + M_m (F_0 the static attraction the preload
      carries; the plate lies in its bogie's frame, so the frame's versine strains nothing).
    """
    R, h, kmh = 300.0, 0.06, 60.0
    res, sim = _steady(contact, R, h, kmh)
    assert res.status == 0
    V = kmh / 3.6
    a_nc = V ** 2 / R - G * h / (2 * B0)
    # the last 1.1 s: every axle off the bridge (the deck's lateral motion has its own)
    tail = res["x_front"] > sim.scenario.bridge.n_spans * sim.scenario.bridge.span_length + 15.0
    assert tail.sum() > 1000
    acc = res["carbody_acc"][tail, 0, 3:6]
    assert np.allclose(acc, a_nc, rtol=0.01)
    cfg = sim.scenario.vehicle
    mass = cfg.car_mass("AW2")
    H = res["lateral_force"][tail, 0].sum(axis=1)
    assert np.allclose(H, -mass * a_nc, rtol=0.01)
    P = res["wheel_load"][-1, 0]
    transfer = float((P[:, 1] - P[:, 0]).sum())
    B = sim.batch.car.contact_half_spacing
    assert transfer == pytest.approx(_roll_balance(sim, R, a_nc, P) / B, rel=0.03)
    car, u = sim.batch.car, sim.batch.state.u[0, 0]
    fk, lim = sim.batch.ws.fk[0, 0], sim.batch.state.lim_w[0, 0]
    for m, ((_, roll), bogie) in enumerate(zip(car.motor_iface, ("front", "rear"), strict=True)):
        y_bogie = u[list(car.dof_names).index(f"{bogie} bogie y")]
        expected = car.static_lim_force[m] * y_bogie + lim[m, 1]
        assert fk[roll] == pytest.approx(expected, rel=1e-4)


def _roll_balance(sim, radius: float, a_nc: float, P: np.ndarray) -> float:
    """The right-hand side of the roll balance of ``test_steady_curving_quasi_static`` from
    the final state of a single car on the arc of radius R (every body on it)."""
    cfg, car = sim.scenario.vehicle, sim.batch.car
    names = list(car.dof_names)
    u = sim.batch.state.u[0, 0]
    lim = sim.batch.state.lim_w[0, 0]  # per plate: attraction F, roll moment M

    def y(body: str) -> float:
        return float(u[names.index(f"{body} y")]) if f"{body} y" in names else 0.0

    def at(station: float, body: str) -> float:
        return station ** 2 / (2 * radius) + y(body)

    (m_c, h_c), (m_t2, h_t), (m_w4, h_w) = _heights(sim.scenario.contact, cfg)
    bogies = [at(x, f"{n} bogie") for x, n in zip(cfg.bogie_offsets(), ("front", "rear"),
                                                   strict=True)]
    axles = [at(x, f"wheelset {l}") for l, x in enumerate(cfg.axle_offsets())]
    moment = a_nc * (m_c * h_c + m_t2 * h_t + m_w4 * h_w)
    moment -= cfg.gravity * (m_c * y("car body") + m_t2 / 2 * sum(bogies) + m_w4 / 4 * sum(axles))
    moment += sum(float(P[l].sum()) * axles[l] for l in range(len(axles)))
    moment -= sum(lim[m, 0] * bogies[m] + lim[m, 1] for m in range(len(bogies)))
    return float(moment)


def test_tight_curve_flange_contact_and_nadal():
    """On R = 150 m the conical wheelset cannot roll freely inside the flangeway
    (r0 b0 / (lambda_e R) = 35 mm against 9 mm): the leading wheelset of each bogie runs in
    flange contact on the outer (right) rail. With the cant deficiency (0, 65, 110 mm at
    50 km/h) the leading outer wheel's lateral force Y and its load Q both rise (the car's
    uncompensated force goes to the outer rail, and the car's roll moves load there), and
    its per-wheel Q/P (EN 14363 Y/Q) stays below Nadal's flange-climb limit
    (tan d - mu) / (1 + mu tan d) for a 70 degree flange and mu = 0.3. (With gravity on the
    tilted bodies the load moves to the outer wheel about as fast as its lateral force
    grows: Y/Q stays within 1 % of 0.585 here; without it Y/Q rose from 0.589 to 0.626.)"""
    R, kmh = 150.0, 50.0
    V = kmh / 3.6
    h_eq = 2 * B0 * V ** 2 / (G * R)
    qp = []
    clearance = CreepContact().flangeway_clearance
    for deficiency in (0.0, 0.065, 0.110):
        res, _ = _steady("creep", R, h_eq - deficiency, kmh)
        assert res.status == 0
        y = res["wheelset_y"][-1, 0]
        assert y[0] < -clearance and y[2] < -clearance  # leading wheelsets on the flange
        Q = res["wheel_lateral_force"][-1, 0, 0, 1]  # leading wheelset, right (outer) wheel
        P = res["wheel_load"][-1, 0, 0, 1]
        qp.append((abs(Q), P, abs(Q) / P))
        assert res["qp_wheel"][-1, 0, 0] == pytest.approx(qp[-1][2], rel=1e-12)
    mu, d = CreepContact().friction, math.radians(70.0)
    nadal = (math.tan(d) - mu) / (1 + mu * math.tan(d))
    Y, Qw, ratio = (np.array(c) for c in zip(*qp, strict=True))
    assert np.all(np.diff(Y) > 0.0) and np.all(np.diff(Qw) > 0.0)
    assert np.all(ratio < nadal)


# -- the dense twin on a curve with a transition -------------------------------------------

@pytest.mark.parametrize("contact", ["rigid", "creep"])
def test_kernel_equals_dense_twin_on_a_transition(contact):
    """Two cars on a rough track entering a 40 m transition into R = 200 m with 100 mm cant
    (the front car in the transition, the rear one on the tangent, the axles reaching the
    bridge): the kernel (the curve's table at the car centres, interpolated, added to the
    condensed car) and the dense twin (the forcing from exact plane poses of the frames,
    the full matrices) agree to 1e-6 relative (the table's linear interpolation over the
    0.1 m cells in which a body passes a knot of the alignment)."""
    from test_sim_kernel import _against_dense_twin

    al = Alignment(np.array([-200.0, -35.0, 5.0, 300.0]),
                   np.array([0.0, 0.0, 1 / 200.0, 1 / 200.0]), np.array([0.0, 0.0, 0.1, 0.1]))
    out, b = _against_dense_twin(contact, {}, lambda out, b, twin: None,
                                 rel=1e-6, alignment=al)
    assert np.abs(b.state.u[0, 0, :3]).max() > 1e-4  # the curve moved the front car body


@pytest.mark.parametrize("contact", ["rigid", "creep"])
def test_strokes_are_the_suspension_deflection_on_a_curve(contact):
    """The secondary strokes on the steady arc (R = 300 m, 60 mm cant, 60 km/h, as above)
    are the suspension's deflection ``B_act^T (u + T)``, T the offsets of the bodies' track
    frames from the car centre's, here from the dense twin's own quadrature of the
    curvature (tests/naive.py ``_frame_offset``), to 1e-9 m. The bogies' frames lie the
    versine s^2 / (2R) = 51.7 mm to the side of the car centre's, which the coordinates
    alone differ by and a stroke sensor between bogie and car body does not see."""
    from naive import _frame_offset

    R, h, kmh = 300.0, 0.06, 60.0
    res, sim = _steady(contact, R, h, kmh)
    assert res.status == 0
    car, cfg = sim.batch.car, sim.scenario.vehicle
    names = list(car.dof_names)
    u = sim.batch.state.u[0, 0]
    xc = float(res["x_front"][-1]) + float(sim.batch.car_offsets[0])
    al = sim.scenario.track_alignment
    phi0 = -float(al.cant_at(xc)) / (2 * B0)
    r0 = 0.365
    T = np.zeros(len(names))
    for i, name in enumerate(names):
        body, motion = name.rsplit(" ", 1)
        x = 0.0 if body == "car body" else (
            cfg.bogie_offsets()[0 if body.startswith("front") else 1] if "bogie" in body
            else cfg.axle_offsets()[int(body.split()[1])])
        z = {"car body": r0 + cfg.h3 + cfg.h2 + cfg.h1}.get(
            body, r0 + cfg.h3 if "bogie" in body else r0)
        lateral, heading = _frame_offset(al, xc, xc + x)
        dphi = -float(al.cant_at(xc + x)) / (2 * B0) - phi0
        T[i] = {"y": lateral - z * dphi, "roll": dphi, "yaw": heading}.get(motion, 0.0)
    stroke = res["stroke"][-1, 0]
    np.testing.assert_allclose(stroke, car.actuator_B.T @ (u + T), rtol=0, atol=1e-9)
    lateral = [a for a, nm in enumerate(car.actuator_names) if "lateral" in nm]
    versine = cfg.bogie_half_spacing ** 2 / (2 * R)
    assert versine == pytest.approx(0.0517, abs=1e-4)
    coordinates_only = car.actuator_B.T @ u
    assert np.abs(coordinates_only[lateral]).max() > 0.6 * versine  # what it was before


def test_strokes_vanish_on_a_balanced_curve():
    """At the speed its cant balances (a_nc = 0: 141 mm on R = 300 m at 60 km/h) the car
    body sits on the chord between its bogies with no lateral load on its suspension: the
    lateral strokes stay within 2 % of the bogies' 51.7 mm versine (the coordinates alone
    differ by it)."""
    R, kmh = 300.0, 60.0
    h = 2 * B0 * (kmh / 3.6) ** 2 / (G * R)
    res, sim = _steady("rigid", R, h, kmh)
    assert res.status == 0
    car, cfg = sim.batch.car, sim.scenario.vehicle
    lateral = [a for a, nm in enumerate(car.actuator_names) if "lateral" in nm]
    versine = cfg.bogie_half_spacing ** 2 / (2 * R)
    stroke = res["stroke"][-1, 0][lateral]
    assert np.abs(stroke).max() < 0.02 * versine
    assert np.abs((car.actuator_B.T @ sim.batch.state.u[0, 0])[lateral]).max() > 0.9 * versine
