"""Long viaducts of per-span modal groups integrated in a window (limenv.bridge.viaduct).

Oracles: the same viaduct integrated at every span at every step (``window=False``); the
integrator's free-vibration map against the Newmark step and against the exact damped
oscillator; the whole frame of ten spans (piers coupling the spans) for the localisation;
Yang and Yau's resonance speeds of a simple span under a train of equal cars.
"""

from dataclasses import replace

import numpy as np
import pytest

from limenv.bridge import BridgeConfig, build_bridge
from limenv.bridge.viaduct import (
    ViaductModel,
    free_map,
    map_power,
    parked_state,
    span_states,
    window_slots,
)
from limenv.sim import Scenario, Simulator

MODES = 13  # per span: the paper's 40 modes over its 3 spans


def viaduct(n_spans: int, **kw) -> BridgeConfig:
    return BridgeConfig(n_spans=n_spans, modal_basis="span", n_modes=MODES, **kw)


def passage(cfg: BridgeConfig, **kw):
    sim = Simulator(Scenario(bridge=cfg, contact="rigid", **kw))
    return sim, sim.run(seed=1)


def test_window_matches_full_integration():
    """Ten spans: the window (3-4 spans integrated) against every span integrated at every
    step. The two solve the same equations; they differ only by round-off: positions taken
    from the window's start (1e-16 relative in x), the zero couplings of the spans at rest
    left out of the sums, and a parked span carried by the closed-form power of its
    free-vibration map instead of step by step (k steps: about k * 1e-16). A lost coupling
    or a wrong parked state would show at 1e-3 or more; the tolerance is 1e-9 of each
    signal's largest value."""
    cfg = viaduct(10)
    sim_w, res_w = passage(cfg)
    sim_f, res_f = passage(replace(cfg, window=False))
    assert sim_w.batch.shared.win_slots == 4 and sim_f.batch.shared.win_slots == 10
    a, b = np.asarray(res_w.rows), np.asarray(res_f.rows)
    assert a.shape == b.shape
    lay = sim_w.batch.layout
    deck = b[:, lay.deck_disp:lay.deck_disp + 20]
    assert np.abs(deck[:, 1::2]).max(axis=0).min() > 1e-3  # every span deflects (m)
    scale = np.abs(b).max(axis=0)
    assert np.all(np.abs(a - b) <= 1e-9 * scale + 1e-300)
    # the spans' final states: the parked ones in closed form from their parking
    qw, qdw = span_states(sim_w.batch.shared, sim_w.batch.state)
    qf, qdf = span_states(sim_f.batch.shared, sim_f.batch.state)
    assert int(sim_w.batch.state.win_lo[0, 0]) == 10  # all parked at the end
    np.testing.assert_allclose(qw, qf, rtol=0, atol=1e-9 * np.abs(qf).max())
    np.testing.assert_allclose(qdw, qdf, rtol=0, atol=1e-9 * np.abs(qdf).max())


def test_free_map_is_the_newmark_step_and_decays_like_the_oscillator():
    omega = np.array([2 * np.pi * 3.16, 2 * np.pi * 45.0])
    zeta = 0.02
    cdamp = 2 * zeta * omega
    dt = 1e-3
    R = free_map(omega, cdamp, dt)
    rng = np.random.default_rng(3)
    q, qd = rng.normal(size=(2, 2))
    # one average-acceleration step of q'' + c q' + w^2 q = 0 from an equilibrium state
    a0, a1, a2 = 4 / dt**2, 2 / dt, 4 / dt
    qdd = -cdamp * qd - omega**2 * q
    hv, ha = -a1 * q - qd, -a0 * q - a2 * qd - qdd
    q1 = (-ha - cdamp * hv) / (a0 + a1 * cdamp + omega**2)
    qd1 = a1 * (q1 - q) - qd
    got = parked_state(q, qd, R, 1)
    np.testing.assert_allclose(got[0], q1, rtol=1e-12)
    np.testing.assert_allclose(got[1], qd1, rtol=1e-12)
    # the closed-form power against repeated steps
    k = 2500
    step = np.stack([q, qd], axis=1)
    for _ in range(k):
        step = np.einsum("nij,nj->ni", R, step)
    np.testing.assert_allclose(np.stack(parked_state(q, qd, R, k), axis=1), step,
                               rtol=1e-10, atol=1e-12 * np.abs(step).max())
    np.testing.assert_allclose(map_power(R, 7), np.array([np.linalg.matrix_power(r, 7)
                                                          for r in R]), rtol=1e-12)
    # and the exact decay of the damped oscillator to the scheme's O((w dt)^2) phase error
    t = k * dt
    wd = omega * np.sqrt(1 - zeta**2)
    env = np.exp(-zeta * omega * t)
    exact = env * (q * np.cos(wd * t) + (qd + zeta * omega * q) / wd * np.sin(wd * t))
    amp = np.hypot(q, (qd + zeta * omega * q) / wd) * env
    err = np.abs(parked_state(q, qd, R, k)[0] - exact) / amp
    assert np.all(err <= 1.5 * omega**3 * dt**2 * t / 12)  # phase lag w^3 dt^2 t / 12


def test_window_size_and_memory_grow_with_the_spans_only():
    """The compiled step's arrays: the shape table and the modal vector hold the window,
    whatever the spans; the parked states one row per span; the outputs' width the
    monitored spans."""
    sizes = {}
    for n in (30, 100):
        sim = Simulator(Scenario(bridge=viaduct(n, monitor_spans=(1, n)), contact="rigid"))
        sh, st = sim.batch.shared, sim.batch.state
        sizes[n] = (sh.shape.shape, sh.diag_a.shape, st.park_q.shape, sim.batch.layout.width,
                    sum(a.nbytes for a in (*sh, *st) if isinstance(a, np.ndarray)))
    assert sizes[30][0] == sizes[100][0] and sizes[30][1] == sizes[100][1]
    assert sizes[30][2][1] == 30 and sizes[100][2][1] == 100
    assert sizes[30][3] == sizes[100][3]
    per_span = (sizes[100][4] - sizes[30][4]) / 70
    assert per_span < 2_000  # bytes per span: two rows of the parked state and its time


def test_window_slots_cover_the_train():
    # the rearmost coordinate's span (parked once it is left) to the front's one step later:
    # a 70 m train on 29.9 m spans touches up to 4 spans
    assert window_slots(29.9, 70.0, 0.02, 100) == 4
    assert window_slots(29.9, 59.7, 0.02, 100) == 3  # front < rear + 2 L after a step
    assert window_slots(29.9, 59.79, 0.02, 100) == 4  # ... not so
    assert window_slots(29.9, 70.0, 0.02, 3) == 3


def test_viaduct_model_and_refusals():
    model = build_bridge(viaduct(12))
    assert isinstance(model, ViaductModel)
    assert model.length == pytest.approx(12 * 29.9)
    assert model.unit.n_spans == 1 and model.n_modes == MODES
    f = model.unit.frequencies_hz
    labels = model.unit.mode_labels
    assert f[labels.index("vertical")] == pytest.approx(3.16, rel=1e-6)  # calibrated span
    assert f[labels.index("lateral")] == pytest.approx(3.05, rel=1e-6)
    with pytest.raises(ValueError, match="modal_basis"):
        BridgeConfig(modal_basis="global")
    with pytest.raises(ValueError, match="monitor_spans"):
        viaduct(5, monitor_spans=(0, 2))
    with pytest.raises(ValueError, match="monitor_spans"):
        BridgeConfig(monitor_spans=(1,))
    with pytest.raises(ValueError, match="n_modes"):
        build_bridge(BridgeConfig(n_spans=4, modal_basis="span", n_modes=120))


@pytest.mark.slow
def test_localisation_against_the_whole_frame():
    """Ten spans: the per-span groups (each span on half piers) against the frame of the
    ten spans on their piers with the same girder and piers and the same modes per span
    (130 modes). Kept: the vertical response, whose coupling through the piers (their axial
    stiffness) is weak; the inner spans' midspan deflection within 2 % (0.5 % found).
    Neglected: the lateral coupling through the shared pier tops. A span loaded alone sways
    whole piers in the frame but only half piers in its group, so the groups' lateral
    deflection is larger (1.6x found; the frame's lateral modes spread from 3.09 to 6.1 Hz
    where the groups keep the in-phase 3.05 Hz), and the end spans' abutments are not
    modelled (every span on half piers)."""
    cfg = viaduct(10, monitor_spans=tuple(range(1, 11)))
    unit = build_bridge(cfg).unit
    frame = BridgeConfig(n_spans=10, n_modes=10 * MODES, calibrate=False,
                         girder_elastic_modulus=unit.calibration["girder_elastic_modulus_Pa"],
                         pier=replace(cfg.pier, width=unit.calibration["pier_width_m"]))
    fm = build_bridge(frame)
    fv = fm.frequencies_hz[np.array(fm.mode_labels) == "vertical"][:10]
    assert np.all(np.abs(fv / 3.16 - 1) < 0.01)  # the band of first vertical modes
    _, rs = passage(cfg)
    _, rf = passage(frame)
    ds = np.abs(rs.signals["deck_disp"]).max(axis=0)  # (span, direction)
    df = np.abs(rf.signals["deck_disp"]).max(axis=0)
    mid = slice(1, 9)  # the inner spans (the end spans sit on an abutment in the frame)
    np.testing.assert_allclose(ds[mid, 1], df[mid, 1], rtol=0.02)
    ratio = ds[mid, 0] / df[mid, 0]
    assert np.all((ratio > 1.3) & (ratio < 2.0))  # conservative: half piers per span


@pytest.mark.slow
def test_resonance_speeds_of_a_viaduct():
    """Speed scans of a train of ten paper cars (tare) around Yang and Yau's resonance
    speeds f1 d / k of k = 1, 2, 3 (209, 105, 70 km/h) over spans of two car lengths (the
    cancellation factor |cos(pi k L / d)| is 1 at each): the peaks of the largest midspan
    acceleration of span 7 of 8 within 2 %. Ten cars: the free vibrations the cars leave
    build up over the passage and outweigh the forced response of one car, which with the
    paper's four cars bends the k = 1 peak 4 % low. The spans' modal groups are
    independent, so a span sees only the train that crosses it: span 28 of a 30-span
    viaduct gives the same peaks to 0.05 % of the speed (-1.5, -0.6, -0.9 %) at four times
    the cost."""
    from limenv.bridge.resonance import peak_speed, resonance_scan, resonance_speeds

    d = Scenario().vehicle.length
    cfg = BridgeConfig(n_spans=8, span_length=2 * d, modal_basis="span", n_modes=3,
                       monitor_spans=(7,))
    for v in resonance_speeds(cfg.target_vertical_hz, d):
        speeds = 3.6 * v * (1.0 + np.linspace(-0.06, 0.06, 7))
        acc = resonance_scan(cfg, speeds, n_cars=10)
        assert abs(peak_speed(speeds, acc) / (3.6 * v) - 1.0) < 0.02


def test_a_window_too_short_stops_the_passage():
    """A window that cannot hold the train (two slots for a train over four spans, forced
    here) stops the passage with its status before the front axle leaves it."""
    from limenv.sim import kernel

    sim = Simulator(Scenario(bridge=viaduct(10), contact="rigid"))
    batch = sim.batch
    batch.solver = batch.solver._replace(shared=batch.shared._replace(win_slots=2))
    sim.reset(1)
    view = sim.step(20000)
    assert view.status == kernel.STATUS_WINDOW
    assert 0 < view.rows.shape[0] < 20000
    assert view.rows[-1, batch.layout.x_front] < 2 * 29.9 <= view.rows[-1, batch.layout.x_front] + 0.03


def test_the_environment_refuses_the_per_span_basis():
    """The env observes the frame's modal state; a viaduct of per-span groups is refused by
    name (with the basis), not run with a deck it cannot observe."""
    import gymnasium as gym

    import limenv  # noqa: F401

    with pytest.raises(ValueError, match=r"^bridge: .*modal_basis='span'"):
        gym.make("LimBridge-v0", bridge=viaduct(10))
