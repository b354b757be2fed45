"""The horizontally curved girder (limenv.bridge.plan, limenv.bridge.curved; docs/CURVES.md
"Curved viaduct") against closed forms and invariants.

Closed form of a horizontally curved, simply supported uniform beam with the ends
restrained in twist (Culver 1967), out of plane: with s the arc length, w the vertical
deflection and phi the twist, the bending curvature is w'' - phi/R and the twist rate
phi' + w'/R, so

    U = 1/2 int EI (w'' - phi/R)^2 + GJ (phi' + w'/R)^2 ds,  T = 1/2 int m w.^2 + I_m phi.^2 ds.

The modes w = A sin(lambda s), phi = B sin(lambda s), lambda = n pi / L, meet every end
condition (w = phi = 0 and the bending moment EI (w'' - phi/R) = 0 at s = 0, L) and
decouple the harmonics, leaving per n the 2x2 problem (K_n - omega^2 diag(m, I_m)) (A, B)
= 0 with

    K_n = [[EI lambda^4 + GJ lambda^2 / R^2, (EI + GJ) lambda^2 / R],
           [(EI + GJ) lambda^2 / R,          EI / R^2 + GJ lambda^2]],

whose determinant is Culver's frequency equation: two frequencies per n, tending to
EI lambda^4 / m and GJ lambda^2 / I_m as R -> infinity. Under a static point load P at s = a
the same harmonics give (A_n, B_n) = (2 / L) K_n^-1 (P sin(lambda_n a), 0).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg

from limenv.bridge import BridgeConfig
from limenv.bridge.fem import BeamProperties, FrameAssembler
from limenv.bridge.model import _assemble, _reduce, build_bridge, calibrate
from limenv.bridge.plan import girder_points
from limenv.bridge.section import box_girder_properties

L_SPAN = 30.0
EI, GJ, MASS, POLAR = 2e11, 1.5e11, 2e4, 1.5e5  # N m^2, N m^2, kg/m, kg m^2/m
PAPER_LENGTH = 3 * 29.9


def _culver_stiffness(L: float, R: float, n: int) -> np.ndarray:
    lam = n * math.pi / L
    c = (EI + GJ) * lam**2 / R
    return np.array([[EI * lam**4 + GJ * lam**2 / R**2, c], [c, EI / R**2 + GJ * lam**2]])


def _culver_hz(L: float, R: float, n: int) -> np.ndarray:
    w2 = scipy.linalg.eigh(_culver_stiffness(L, R, n), np.diag([MASS, POLAR]),
                           eigvals_only=True)
    return np.sqrt(w2) / (2 * math.pi)


def _curved_span(L: float, R: float, n_el: int) -> tuple[FrameAssembler, list[int]]:
    """One uniform span on the arc of radius R (left-hand), no piers, abutments rigid:
    fixed bearing at s = 0, sliding along the tangent at s = L, twist restrained at both."""
    props = BeamProperties(EA=1e3 * EI, EI_y=EI, EI_z=50 * EI, GJ=GJ, mass=MASS,
                           polar_inertia=POLAR)
    fa = FrameAssembler()
    plan, frames = girder_points(((0.0, 1 / R), (L, 1 / R)), np.linspace(0, L, n_el + 1), 0.0)
    nodes = [fa.add_node((p[0], p[1], 0.0), frame=f) for p, f in zip(plan, frames, strict=True)]
    for a, b in zip(nodes[:-1], nodes[1:], strict=True):
        d = fa.coords[b] - fa.coords[a]
        fa.add_element(a, b, props, ref=(-d[1], d[0], 0.0))
    fa.fix(nodes[0], [0, 1, 2, 3])
    fa.fix(nodes[-1], [1, 2, 3])
    return fa, nodes


def _out_of_plane_hz(fa: FrameAssembler) -> np.ndarray:
    """FE frequencies of the modes whose kinetic energy is mostly out of plane (u_z,
    theta_x, theta_y in the nodal frames)."""
    K, M, T = fa.assemble()
    w2, phi = scipy.linalg.eigh(_reduce(K, T), _reduce(M, T))
    full = T @ phi
    energy = full * (M @ full)
    out = np.zeros(K.shape[0], dtype=bool)
    for d in (2, 3, 4):
        out[d::6] = True
    share = energy[out].sum(axis=0) / energy.sum(axis=0)
    return np.sqrt(np.clip(w2, 0.0, None))[share > 0.5] / (2 * math.pi)


@pytest.mark.parametrize("angle", [0.1, 0.3, 0.5])
def test_curved_span_frequencies_match_culver(angle):
    R = L_SPAN / angle
    exact = np.sort(np.concatenate([_culver_hz(L_SPAN, R, n) for n in (1, 2)]))
    fe = _out_of_plane_hz(_curved_span(L_SPAN, R, 40)[0])[:4]
    np.testing.assert_allclose(fe, exact, rtol=0.01)
    np.testing.assert_allclose(fe[0], exact[0], rtol=1e-4)  # the bending mode, converged
    # the curvature moves the frequency by more than the tolerance (not the straight beam)
    straight = math.sqrt(EI / MASS) * (math.pi / L_SPAN) ** 2 / (2 * math.pi)
    if angle >= 0.3:
        assert abs(exact[0] / straight - 1.0) > 10 * abs(fe[0] / exact[0] - 1.0)


def test_curved_span_static_point_load_matches_the_series():
    """Midspan deflection and twist under a midspan load on the girder axis: the harmonic
    series of the closed form; the straight span has no twist."""
    R, n_el, P = L_SPAN / 0.4, 40, -1e5
    w_ser = phi_ser = 0.0
    for n in range(1, 400, 2):
        lam = n * math.pi / L_SPAN
        A, B = (2 / L_SPAN) * np.linalg.solve(_culver_stiffness(L_SPAN, R, n),
                                              [P * math.sin(lam * L_SPAN / 2), 0.0])
        w_ser += A * math.sin(lam * L_SPAN / 2)
        phi_ser += B * math.sin(lam * L_SPAN / 2)
    fa, nodes = _curved_span(L_SPAN, R, n_el)
    K, _, T = fa.assemble()
    mid = nodes[n_el // 2]
    f = np.zeros(K.shape[0])
    f[6 * mid + 2] = P
    u = T @ np.linalg.solve(_reduce(K, T), T.T @ f)
    assert u[6 * mid + 2] == pytest.approx(w_ser, rel=1e-3)
    assert abs(u[6 * mid + 3]) == pytest.approx(abs(phi_ser), rel=0.01)
    # a left-hand curve under a downward load rolls outward: its top to the right, -y
    assert u[6 * mid + 3] > 0.0 and abs(phi_ser) > 1e-3 * abs(w_ser) / L_SPAN
    fa0, nodes0 = _curved_span(L_SPAN, 1e12, n_el)  # practically straight
    K0, _, T0 = fa0.assemble()
    u0 = T0 @ np.linalg.solve(_reduce(K0, T0), T0.T @ f)
    assert abs(u0[6 * nodes0[n_el // 2] + 3]) < 1e-9 * abs(u[6 * mid + 3])


def _paper_frame(curvature: float):
    cfg = BridgeConfig(plan_curvature=((0.0, curvature), (PAPER_LENGTH, curvature)))
    E, width = calibrate(cfg)
    return cfg, _assemble(cfg, box_girder_properties(cfg.section), E, width)


def test_static_track_load_on_the_arc_is_balanced_by_the_reactions():
    """A vertical load at the track (e left of the girder axis) over the first span of the
    paper bridge on R = 300 m: the reactions at the abutments and pier bases, taken to the
    global axes from the nodal frames, balance its force and moment."""
    cfg, frame = _paper_frame(1 / 300.0)
    fa = FrameAssembler()  # the same geometry again, for the coordinates and the frames
    sec = box_girder_properties(cfg.section)
    E, width = calibrate(cfg)
    from limenv.bridge.curved import curved_frame
    from limenv.bridge.model import _girder_beam, _pier_beam

    lay = curved_frame(fa, cfg, _girder_beam(cfg, sec, E), _pier_beam(cfg, width),
                       cfg.pier.height + sec.shear_centre_z, cfg.n_spans, range(1, cfg.n_spans))
    K_full, _, T = fa.assemble()
    np.testing.assert_array_equal(_reduce(K_full, T), frame.K)
    node = lay.girder_nodes[0][4]
    P, e = -2e5, cfg.track_eccentricity
    f = np.zeros(fa.n_full)
    f[6 * node + 2] = P
    f[6 * node + 3] = e * P  # (0, e, 0) x (0, 0, P) about the local tangent
    u = T @ np.linalg.solve(frame.K, T.T @ f)
    r = K_full @ u - f  # reactions at the constrained DOFs (nodal frames), zero elsewhere
    force, moment = np.zeros(3), np.zeros(3)
    for nd in range(len(fa.coords)):
        R = fa.frames.get(nd, np.eye(3))
        F = R.T @ (r[6 * nd:6 * nd + 3] + f[6 * nd:6 * nd + 3])
        Mn = R.T @ (r[6 * nd + 3:6 * nd + 6] + f[6 * nd + 3:6 * nd + 6])
        force += F
        moment += np.cross(fa.coords[nd], F) + Mn
    scale = abs(P) * PAPER_LENGTH
    assert np.abs(force).max() < 1e-8 * abs(P)
    assert np.abs(moment).max() < 1e-8 * scale
    # the free coordinates carry no reaction
    assert np.abs(T.T @ r).max() < 1e-8 * abs(P)


def test_girder_load_twists_the_curved_girder_only():
    """A vertical load on the girder axis of span 1: no twist on the straight girder, a
    twist on the curved one (the curvature couples bending and torsion)."""
    twists = []
    for kappa in (0.0, 1 / 300.0):
        if kappa == 0.0:
            cfg = BridgeConfig()
            E, width = calibrate(cfg)
            frame = _assemble(cfg, box_girder_properties(cfg.section), E, width)
        else:
            cfg, frame = _paper_frame(kappa)
        node = frame.girder_nodes[0][5]
        f = np.zeros(frame.T.shape[0])
        f[6 * node + 2] = -2e5
        u = frame.T @ np.linalg.solve(frame.K, frame.T.T @ f)
        twists.append((u[6 * node + 3], u[6 * node + 2]))
    (t0, w0), (t1, w1) = twists
    assert abs(t0) < 1e-12 * abs(w0) and t1 > 1e-3 * abs(w1) / 29.9


def _first_hz(model) -> np.ndarray:
    return np.array([model.frequencies_hz[model.mode_labels.index(k)]
                     for k in ("vertical", "lateral", "torsion")])


def _paper_hz(curvature: float, e: float) -> np.ndarray:
    knots = ((0.0, curvature), (PAPER_LENGTH, curvature)) if curvature else ()
    return _first_hz(build_bridge(BridgeConfig(track_eccentricity=e, plan_curvature=knots)))


def test_paper_bridge_frequencies_tend_to_the_straight_ones_as_one_over_r_squared():
    """Girder axis on the track line (e = 0): the change is even in the curvature, so
    O(1/R^2): R^2 (f(R) - f_straight) converges as R doubles."""
    f0 = _paper_hz(0.0, 0.0)
    scaled = np.array([(_paper_hz(1 / R, 0.0) / f0 - 1.0) * R**2 for R in (600., 1200., 2400.)])
    assert np.all(np.abs(scaled) > 1.0)  # a change, not round-off
    np.testing.assert_allclose(scaled[2], scaled[1], rtol=0.02)
    np.testing.assert_allclose(scaled[1], scaled[0], rtol=0.05)


def test_the_outer_girder_is_longer_by_one_plus_e_over_r():
    """With the track e left of the girder the spans, laid out along the track, are
    (1 + e kappa) longer on the girder: the odd part of the change is first order, -2 e/R
    for the vertical bending mode (f ~ 1 / L^2)."""
    e, R = 2.05, 2400.0
    odd = (_paper_hz(1 / R, e) - _paper_hz(-1 / R, e)) / (2 * _paper_hz(0.0, e))
    assert odd[0] == pytest.approx(-2 * e / R, rel=0.02)


def test_a_straight_plan_curvature_is_the_straight_bridge_and_bad_knots_are_refused():
    base = build_bridge(BridgeConfig())
    flat = build_bridge(BridgeConfig(plan_curvature=((0.0, 0.0), (PAPER_LENGTH, 0.0))))
    np.testing.assert_array_equal(flat.frequencies_hz, base.frequencies_hz)
    # the curved path at a vanishing curvature: the straight model to round-off
    tiny = build_bridge(BridgeConfig(plan_curvature=((0.0, 1e-12), (PAPER_LENGTH, 1e-12))))
    np.testing.assert_allclose(tiny.frequencies_hz, base.frequencies_hz, rtol=1e-9)
    for name in ("stiffness_matrix", "mass_matrix", "track_basis", "centre_basis"):
        a, b = getattr(tiny, name), getattr(base, name)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * np.abs(b).max(), err_msg=name)
    for bad in (((0.0, 0.01),), ((0.0, 0.01), (50.0, 0.01)), ((0.0, 0.1), (PAPER_LENGTH, 0.1)),
                ((10.0, 0.01), (PAPER_LENGTH, 0.01)), "curved"):
        with pytest.raises(ValueError, match="plan_curvature"):
            BridgeConfig(plan_curvature=bad)
    with pytest.raises(ValueError, match="plan_curvature"):
        BridgeConfig(modal_basis="span", plan_curvature=((0.0, 0.01), (PAPER_LENGTH, 0.01)))
    from limenv.bridge.files import bridge_yaml

    with pytest.raises(ValueError, match="plan_curvature"):
        bridge_yaml(BridgeConfig(plan_curvature=((0.0, 0.01), (PAPER_LENGTH, 0.01))))
    assert replace(BridgeConfig(), plan_curvature=[[0, 0.001], [PAPER_LENGTH, 0.001]]) \
        .plan_curvature == ((0.0, 0.001), (PAPER_LENGTH, 0.001))


# -- the link from the scenario ------------------------------------------------------------

def test_the_scenario_lays_the_girder_on_the_track_curve_over_the_bridge():
    from limenv.sim import Scenario
    from limenv.sim.presets import CURVED_RADIUS, PAPER_CASE_CURVED

    k = 1 / CURVED_RADIUS
    assert PAPER_CASE_CURVED.girder_bridge.plan_curvature == ((0.0, k), (PAPER_LENGTH, k))
    assert replace(PAPER_CASE_CURVED, bridge=BridgeConfig(n_modes=20)).girder_bridge \
        == BridgeConfig(n_modes=20, plan_curvature=((0.0, k), (PAPER_LENGTH, k)))
    straight = replace(PAPER_CASE_CURVED, curved_girder=False)
    assert straight.girder_bridge is straight.bridge
    plain = Scenario()
    assert plain.girder_bridge is plain.bridge  # straight track: nothing changes
    # an alignment whose transition ends inside the bridge: its knot and ramp are sampled
    from limenv.track.alignment import Alignment

    ramp = Alignment(np.array([-300.0, 20.0, 1000.0]), np.array([0.0, 0.004, 0.004]),
                     np.array([0.0, 0.05, 0.05]))
    knots = Scenario(alignment=ramp).girder_bridge.plan_curvature
    np.testing.assert_allclose(knots, ((0.0, 0.004 * 300 / 320), (20.0, 0.004),
                                       (PAPER_LENGTH, 0.004)), rtol=1e-14)
    own = BridgeConfig(plan_curvature=((0.0, 0.001), (PAPER_LENGTH, 0.001)))
    assert replace(PAPER_CASE_CURVED, bridge=own).girder_bridge is own  # given: as given
    with pytest.raises(ValueError, match="curved_girder"):
        replace(PAPER_CASE_CURVED, bridge=BridgeConfig(modal_basis="span"))
    replace(PAPER_CASE_CURVED, bridge=BridgeConfig(modal_basis="span"), curved_girder=False)
    with pytest.raises(ValueError, match="curved_girder"):
        replace(PAPER_CASE_CURVED, curved_girder="yes")


def _passage_with_twist(scenario, seed: int = 1, chunk: int = 100):
    """The passage's results and the girder's midspan twist of span 2 [rad] every
    ``chunk`` steps, from the solver's modal coordinates (``kept_modes`` order)."""
    from limenv.bridge.model import TrackShapeTable
    from limenv.sim import Simulator

    sim = Simulator(scenario)
    model, kept = sim.batch.bridge, np.asarray(sim.batch.kept_modes)
    centre = TrackShapeTable(model.track_table.element_length,
                             np.einsum("kipf,fn->kinp", model.centre_basis, model.mode_shapes))
    theta_mid = centre.evaluate(float(model.midspan_x[1]))[1, kept]
    sim.reset(seed)
    rows, twist, done = [], [], 0
    while done < sim.n_steps:
        view = sim.step(min(chunk, sim.n_steps - done))
        assert view.status == 0
        rows.append(view.rows)
        done += view.rows.shape[0]
        twist.append(float(theta_mid @ sim.batch.state.q[0]))
    return sim, np.concatenate(rows), np.array(twist)


def test_the_curved_passage_reaches_the_curved_deck():
    """paper_case_curved (one car, 55 km/h: balanced cant) on the curved girder and on the
    straight one: the straight girder under the curve is the earlier model (its bridge is
    the straight build, its rows those of a straight girder), the curved one moves the deck's
    lateral midspan response and rolls the girder outward, against the inward twist of
    the eccentric track load."""
    from limenv.sim.presets import preset_scenario

    out = {}
    for curved in (False, True):
        sc = preset_scenario("paper_case_curved", n_cars=1, speed_kmh=55.0,
                             curved_girder=curved)
        sim, rows, twist = _passage_with_twist(sc)
        res = sim.batch.results(rows)
        out[curved] = (sim, res, twist, sc)
    sim0, res0, tw0, _ = out[False]
    sim1, res1, tw1, sc1 = out[True]
    assert sim0.batch.bridge is build_bridge(BridgeConfig())
    assert sc1.girder_bridge.plan_curvature and sim1.batch.bridge is build_bridge(
        sc1.girder_bridge)
    lat0 = res0.extra_indices()["deck_lateral_displacement_total_mm"]
    lat1 = res1.extra_indices()["deck_lateral_displacement_total_mm"]
    assert np.isfinite(lat1) and lat1 > 0.0 and abs(lat1 - lat0) > 1e-3 * lat0
    # the eccentric track load twists the girder inward (theta_x < 0: the left, inner side
    # down); on the curved girder the bending-torsion coupling rolls it back outward
    assert tw0.min() < 0.0 and tw1.min() < 0.0
    assert tw1.min() > tw0.min()


def test_mode_slopes_are_per_metre_of_track_station():
    """One span laid out along the track on R = 300 m, the girder e = 2.05 m outside it
    (1 + e/R longer): its first vertical mode is a half sine over the span in track station,
    so the centre line's slope at the bearing, per metre of station, is pi/L times the
    midspan amplitude (the girder's own slope per metre of girder is 1 + e/R smaller)."""
    from limenv.bridge.model import TrackShapeTable

    L, R = 29.9, 300.0
    cfg = BridgeConfig(n_spans=1, n_modes=12, elements_per_span=40, calibrate=False,
                       plan_curvature=((0.0, 1 / R), (L, 1 / R)))
    model = build_bridge(cfg)
    centre = TrackShapeTable(model.track_table.element_length,
                             np.einsum("kipf,fn->kinp", model.centre_basis, model.mode_shapes))
    n = model.mode_labels.index("vertical")
    ratio = centre.evaluate(0.0, 1)[2, n] * L / (math.pi * centre.evaluate(L / 2)[2, n])
    assert ratio == pytest.approx(1.0, abs=5e-4)
    assert model.node_shapes[0, 0, 4, n] == pytest.approx(centre.evaluate(0.0, 1)[2, n],
                                                           rel=1e-6)
