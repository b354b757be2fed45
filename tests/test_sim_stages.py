"""Each stage of the compiled step against its plain numpy twin (tests/naive.py), on random
inputs around a real model: the paper car on the calibrated bridge, two cars, the front car
partly on the first span."""

import naive
import numpy as np
import pytest

from limenv.sim import BatchSimulator, Scenario, stages

B = 0  # the simulation of the batch whose arrays the stages see


def close(got, want):
    want = np.asarray(want, dtype=float)
    scale = np.abs(want[np.isfinite(want)]).max(initial=0.0)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * scale)


@pytest.fixture(scope="module")
def case():
    batch = BatchSimulator([Scenario(speed_kmh=75.0, n_cars=2, run_in=3.0, actuator_tau=0.05)])
    batch.reset(B, np.random.default_rng(4))  # a random irregularity sample
    m = naive.model_view(batch)
    rng = np.random.default_rng(0)
    n, nf, ni = m.diag_a.shape[0], m.M.shape[1], m.iface_comp.shape[0]
    n_cars = batch.scenarios[B].n_cars
    # the front axle 6 m on the bridge: the front car's rear coordinates and car 2 are off it
    xf = 6.0
    hv, ha = rng.normal(size=n), rng.normal(size=n)
    onb, G, rslope, wc = naive.naive_track_input(m, B, xf, hv, ha)
    assert 0 < onb.sum() < onb.size
    return dict(batch=batch, m=m, rng=rng, n=n, nf=nf, ni=ni, n_cars=n_cars,
                nm=m.motor_dofs.shape[0],
                xf=xf, hv=hv, ha=ha, onb=onb, G=G, rslope=rslope, wc=wc)


def test_newmark_history(case):
    m, rng, n = case["m"], case["rng"], case["n"]
    q, qd, qdd = rng.normal(size=(3, n))
    hv, ha, rhs0 = np.zeros((3, n))
    stages.newmark_history(q, qd, qdd, m.cdamp, m.a0, m.a1, m.a2, hv, ha, rhs0)
    for got, want in zip((hv, ha, rhs0), naive.naive_newmark_history(q, qd, qdd, m.cdamp, m.a0,
                                                                      m.a1, m.a2), strict=True):
        close(got, want)


def test_actuator_lag(case):
    m, rng = case["m"], case["rng"]
    f_act = rng.normal(size=(case["n_cars"], m.B_act.shape[2])) * 1e3
    cmd = rng.normal(size=f_act.size) * 1e3
    want = naive.naive_actuator_lag(cmd, m.lag_coef, f_act)
    assert 0.0 < m.lag_coef < 1.0
    stages.actuator_lag(cmd, m.lag_coef, f_act)
    close(f_act, want)


def test_track_input(case):
    """Eq. 12: the shapes on the bridge, the irregularity and its rates, the deck history."""
    m, n_cars, ni, n = case["m"], case["n_cars"], case["ni"], case["n"]
    G = np.zeros((n_cars, ni, 3, n))
    onb = np.zeros((n_cars, ni), dtype=np.int64)
    rslope = np.zeros((n_cars, ni))
    wc = np.zeros((n_cars, ni, 3))
    n_on = stages.track_input(case["xf"], m.speed[B], m.car_off, m.iface_off, m.iface_comp,
                              m.iface_irr, m.comp_start, m.shape, m.elem_len, m.bridge_len,
                              m.irr[B], m.irr_x0[B], m.irr_dx, m.plate[B], case["hv"], case["ha"],
                              G, onb,
                              rslope, wc)
    assert n_on == case["onb"].sum()
    np.testing.assert_array_equal(onb, case["onb"])
    close(G * onb[:, :, None, None], case["G"] * case["onb"][:, :, None, None])
    close(rslope, case["rslope"])
    assert np.abs(case["rslope"]).max() > 0.0  # the irregularity is there
    close(wc, case["wc"])


def test_car_rhs(case):
    m, rng, n_cars, nf, ni = case["m"], case["rng"], case["n_cars"], case["nf"], case["ni"]
    u, ud, udd = rng.normal(size=(3, n_cars, nf)) * 1e-3
    f_act = rng.normal(size=(n_cars, m.B_act.shape[2])) * 1e3
    wc = case["wc"] * 1e-3
    base_u, ubar0 = np.zeros((2, n_cars, nf))
    fc0 = np.zeros((n_cars, ni))
    patterns = (m.uu_count, m.uu_cols, m.uw_count, m.uw_cols, m.wu_count, m.wu_cols, m.ww_count,
                m.ww_cols)
    car = case["batch"].passages._replace(**{k: getattr(m, k)[B] for k in (
        "M", "C", "K_uw", "C_uw", "B_act", "Khat_inv", "Q", "C_wu", "K_ww", "C_ww", "M_ww",
        "f_static")})
    stages.car_rhs(u, ud, udd, f_act, wc, m.a0, m.a1, m.a2, car, patterns, np.zeros(nf),
                   np.zeros(nf), base_u, ubar0, fc0)
    want = naive.naive_car_rhs(m, B, u, ud, udd, f_act, wc)
    for got, w in zip((base_u, ubar0, fc0), want, strict=True):
        close(got, w)


def test_assemble_modal_and_solve(case):
    """The condensed modal matrix (Eq. 13) in LU form, and the solve with it."""
    m, rng, n, G, onb = case["m"], case["rng"], case["n"], case["G"], case["onb"]
    A = np.zeros((n, n))
    stages.assemble_modal(m.diag_a, m.T0[B], m.T1[B], m.T2[B], G, onb, m.comp_start,
                          m.iface_comp, m.grp, m.grp_cols, m.grp_count, m.grp_cols2,
                          m.grp_count2, m.grp_h0, np.zeros((4, n)), A)
    want = naive.naive_modal_matrix(m, B, G, onb)
    coupling = want - np.diag(m.diag_a)
    assert np.abs(coupling - np.diag(np.diag(coupling))).max() > 0.0  # the cars couple modes
    LU = (np.tril(A, -1) + np.eye(n)) @ np.triu(A)
    np.testing.assert_allclose(LU, want, rtol=0.0, atol=1e-13 * np.abs(want).max())
    rhs = rng.normal(size=n)
    x = rhs.copy()
    stages.modal_solve(A, m.diag_a, True, x)
    close(x, np.linalg.solve(want, rhs))
    x = rhs.copy()
    stages.modal_solve(A, m.diag_a, False, x)  # no coordinate on the bridge
    close(x, rhs / m.diag_a)


def test_apply_lim_forces_and_modal_load(case):
    """Eq. 9 on the bogies and the plates, Eqs. 15-18 onto the modes."""
    m, rng, n_cars, nf, ni, nm = (case[k] for k in ("m", "rng", "n_cars", "nf", "ni", "nm"))
    ubar0 = rng.normal(size=(n_cars, nf)) * 1e-3
    fc0 = rng.normal(size=(n_cars, ni)) * 1e4
    lim_u = rng.normal(size=(n_cars, nm, 3)) * 1e3
    lim_w = m.lim_f0 + rng.normal(size=(n_cars, nm, 2)) * 1e3
    ubar, fc = np.zeros((n_cars, nf)), np.zeros((n_cars, ni))
    stages.apply_lim_forces(ubar0, fc0, lim_u, lim_w, m.lim_f0, m.KB[B], m.QKB[B], m.motor_iface,
                            ubar, fc)
    want_ubar, want_fc = naive.naive_apply_lim_forces(m, B, ubar0, fc0, lim_u, lim_w)
    close(ubar, want_ubar)
    close(fc, want_fc)
    rhs0 = rng.normal(size=case["n"])
    q1 = np.zeros(case["n"])
    stages.modal_load(rhs0, fc, case["G"], case["onb"], m.comp_start, m.iface_comp, q1)
    close(q1, naive.naive_modal_load(rhs0, fc, case["G"], case["onb"]))


def test_car_response(case):
    m, rng, n_cars, nf, ni = case["m"], case["rng"], case["n_cars"], case["nf"], case["ni"]
    q1 = rng.normal(size=case["n"])
    ubar = rng.normal(size=(n_cars, nf)) * 1e-3
    u1, w1 = np.zeros((n_cars, nf)), np.zeros((n_cars, ni))
    gq = np.full((n_cars, ni, 3), np.nan)
    stages.car_response(q1, m.speed[B], m.a1, ubar, case["wc"], case["G"], case["onb"],
                        m.comp_start, m.iface_comp, m.P_K[B], m.P_C[B], u1, gq, w1)
    want_u1, want_gq, want_w1 = naive.naive_car_response(m, B, q1, ubar, case["wc"], case["G"],
                                                         case["onb"])
    close(u1, want_u1)
    close(gq[:, :, :2], want_gq[:, :, :2])
    close(w1, want_w1)


def test_lim_forces(case):
    """Eqs. 2-3, 9 against a Gauss-Legendre integral of the paper's density: random motor
    gaps and tilts inside the valid range, random currents."""
    m, rng, n_cars, nf, ni, nm = (case[k] for k in ("m", "rng", "n_cars", "nf", "ni", "nm"))
    u1 = rng.normal(size=(n_cars, nf)) * 3e-4
    w1 = rng.normal(size=(n_cars, ni)) * 3e-4
    gq = rng.normal(size=(n_cars, ni, 3)) * 1e-4
    rslope = rng.normal(size=(n_cars, ni)) * 1e-4
    currents = rng.uniform(0.8, 1.2, n_cars * nm)
    lim_u = rng.normal(size=(n_cars, nm, 3)) * 1e3
    lim_w = np.zeros((n_cars, nm, 2))
    want = naive.naive_lim_forces(m, B, u1, w1, gq, rslope, currents, lim_u)
    row = np.full(3 * n_cars * nm + 2, np.nan)
    change, collide = stages.lim_forces(u1, w1, gq, rslope, currents, m.motor_dofs, m.motor_iface,
                                        m.lim_params, m.lim_f0, m.lim_z0, m.lim_half_len,
                                        m.lim_half_wid, m.min_clearance, lim_u, lim_w, row, 1,
                                        1 + n_cars * nm, 1 + 2 * n_cars * nm)
    close(lim_u, want[0])
    close(lim_w, want[1])
    k = n_cars * nm
    close(row[1:1 + k], want[2].ravel())
    close(row[1 + k:1 + 2 * k], want[3].ravel())
    close(row[1 + 2 * k:1 + 3 * k], want[1][:, :, 0].ravel())
    assert np.isnan(row[0]) and np.isnan(row[-1])  # nothing outside its columns
    close(change, want[4])
    assert collide is want[5] is False


def test_newmark_update(case):
    m, rng, n, n_cars, nf = case["m"], case["rng"], case["n"], case["n_cars"], case["nf"]
    q1, q, qd, qdd = rng.normal(size=(4, n))
    u1, u, ud, udd = rng.normal(size=(4, n_cars, nf))
    want = naive.naive_newmark_update(q1, u1, m.a0, m.a1, m.a2, q, qd, qdd, u, ud, udd)
    assert stages.newmark_update(q1, u1, m.a0, m.a1, m.a2, q, qd, qdd, u, ud, udd) is want[-1]
    for got, w in zip((q, qd, qdd, u, ud, udd), want[:-1], strict=True):
        close(got, w)
    u1[1, 3] = np.nan
    assert not stages.newmark_update(q1, u1, m.a0, m.a1, m.a2, q, qd, qdd, u, ud, udd)


def test_outputs(case):
    """Deck response at the midspans, car-body accelerations and actuators, the interface
    forces (Eq. 8) and the wheel loads, Q/P and dP/P."""
    m, rng, n, n_cars, nf, ni = (case[k] for k in ("m", "rng", "n", "n_cars", "nf", "ni"))
    G, onb, lay = case["G"], case["onb"], case["batch"].layout
    q, qdd = rng.normal(size=(2, n))
    u, udd = rng.normal(size=(2, n_cars, nf))
    f_act = rng.normal(size=(n_cars, m.B_act.shape[2])) * 1e3
    row = np.full(lay.width, np.nan)
    stages.deck_outputs(q, qdd, m.f_static[B], G, onb, m.comp_start, m.iface_comp, m.midspan,
                        m.omega2, np.zeros(n), row, lay.deck_disp, lay.deck_acc, lay.deck_static)
    stages.car_outputs(u, udd, f_act, m.obs_rows, m.B_act[B], row, lay.obs_acc, lay.stroke,
                       lay.act_force)
    n_spans = m.midspan.shape[0]
    for col, want in zip((lay.deck_disp, lay.deck_acc, lay.deck_static),
                         naive.naive_deck_outputs(m, B, q, qdd, G, onb), strict=True):
        close(row[col:col + 2 * n_spans], want.ravel())
    for col, want in zip((lay.obs_acc, lay.stroke, lay.act_force),
                         naive.naive_car_outputs(m, B, u, udd, f_act), strict=True):
        close(row[col:col + want.size], want.ravel())

    q1 = rng.normal(size=n) * 1e-3
    fc = m.f_static[B] + rng.normal(size=(n_cars, ni)) * 1e3
    gq = np.zeros((n_cars, ni, 3))
    gq[:, :, :2] = naive.naive_car_response(m, B, q1, np.zeros((n_cars, nf)), case["wc"], G,
                                            onb)[1][:, :, :2]
    fk = np.zeros((n_cars, ni))
    stages.interface_forces(q1, fc, G, onb, m.comp_start, m.iface_comp, m.T0[B], m.T1[B], m.T2[B],
                            m.t_count, m.t_cols, m.t2_count, m.t2_cols, gq, fk)
    want_gq, want_fk = naive.naive_interface_forces(m, B, q1, fc, G, onb)
    close(gq, want_gq)
    close(fk, want_fk)

    fk[0, m.ws_iface[0, 2]] = 1e3  # a lifted wheelset: P < 0, Q/P infinite
    stages.wheel_outputs(fk, m.ws_iface, m.half_spacing, m.P_static[B], row, lay)
    want_all = naive.naive_wheel_outputs(m, B, fk)
    H, qp_prop = want_all[1], want_all[3]
    assert np.isinf(qp_prop[0, 0]) and (H > 0).any() and (H < 0).any()
    cols = (lay.wheel_load, lay.lateral_force, lay.qp_flange, lay.qp_prop, lay.dpp,
            lay.wheel_lateral_force, lay.qp_wheel)
    for col, want in zip(cols, want_all, strict=True):
        close(row[col:col + want.size], want.ravel())


def test_contact_stages():
    """contact='hertz': the rail irregularity under each wheel, the contact forces on the
    car and its interface, and the Newton update of the contact forces with the Hertz law,
    on random car states around the static one (some wheels off their rails)."""
    batch = BatchSimulator([Scenario(speed_kmh=75.0, n_cars=2, run_in=3.0, contact="hertz",
                                     band=(0.3, 80.0), short_wave="sato")])
    batch.reset(B, np.random.default_rng(4))
    m = naive.model_view(batch)
    rng = np.random.default_rng(1)
    n_cars, nf, ni, nc = 2, m.M.shape[1], m.iface_comp.shape[0], m.ct_rows.shape[1]
    ct_r = np.zeros((n_cars, nc))
    stages.contact_input(6.0, m.speed[B], m.car_off, m.iface_off, m.ws_iface, m.half_spacing,
                         m.irr[B], m.irr_x0[B], m.irr_dx, ct_r)
    close(ct_r, naive.naive_contact_input(m, B, n_cars, 6.0))
    assert np.abs(ct_r).max() > 0.0
    ct_f = rng.normal(size=(n_cars, nc)) * 1e3
    ubar0, fc0 = rng.normal(size=(n_cars, nf)) * 1e-4, rng.normal(size=(n_cars, ni)) * 1e4
    ubar, fc = ubar0.copy(), fc0.copy()
    stages.apply_contact_forces(ct_f, m.ct_KB[B], m.ct_QKB[B], ubar, fc)
    want_ubar, want_fc = naive.naive_apply_contact_forces(m, B, ct_f, ubar0, fc0)
    close(ubar, want_ubar)
    close(fc, want_fc)
    # displacements of the order of the static compression: some wheels lift
    u1 = rng.normal(size=(n_cars, nf)) * 1e-4
    ct_P = np.zeros((n_cars, nc))
    want_P, want_f, want_change = naive.naive_contact_forces(m, B, u1, ct_r, ct_f)
    change = stages.contact_forces(u1, m.ct_rows[B], ct_r, m.ct_S[B], m.ct_P0[B], m.ct_kH[B],
                                   m.ct_d0[B], m.ct_G, ct_f, ct_P)
    assert np.any(want_P == 0.0) and np.any(want_P > 0.0)
    close(ct_P, want_P)
    close(ct_f, want_f)
    assert change == pytest.approx(want_change, rel=1e-12)


def test_creep_application_and_wheel_output_stages():
    """contact='creep': the guidance forces on the car and its interface (and reversed on
    the deck's lateral coordinate), and each wheel's lateral force and Q/P into the row,
    against their numpy twins (a wheel off its rail: Q/P infinite)."""
    batch = BatchSimulator([Scenario(speed_kmh=75.0, n_cars=2, run_in=3.0, contact="creep")])
    batch.reset(B, np.random.default_rng(4))
    m = naive.model_view(batch)
    rng = np.random.default_rng(2)
    n_cars, nf, ni, ncr = 2, m.M.shape[1], m.iface_comp.shape[0], m.cr_rows.shape[1]
    cr_f = rng.normal(size=(n_cars, ncr)) * 1e3
    ubar0, fc0 = rng.normal(size=(n_cars, nf)) * 1e-4, rng.normal(size=(n_cars, ni)) * 1e4
    ubar, fc = ubar0.copy(), fc0.copy()
    stages.apply_creep_forces(cr_f, m.cr_KB[B], m.cr_QKB[B], m.ws_iface, ubar, fc)
    want_ubar, want_fc = naive.naive_apply_creep_forces(m, B, cr_f, ubar0, fc0)
    close(ubar, want_ubar)
    close(fc, want_fc)
    cr_Q = rng.normal(size=(n_cars, ncr)) * 1e3
    ct_P = np.abs(rng.normal(size=(n_cars, ncr))) * 6e4
    ct_P[1, 3] = 0.0  # a wheel off its rail
    lay = batch.layout
    row = np.zeros(lay.width)
    stages.creep_wheel_outputs(cr_Q, ct_P, row, lay)
    want_Q, want_qp = naive.naive_creep_wheel_outputs(cr_Q, ct_P)
    assert np.isinf(want_qp[1, 1])
    close(row[lay.wheel_lateral_force:lay.wheel_lateral_force + want_Q.size], want_Q.ravel())
    close(row[lay.qp_wheel:lay.qp_wheel + want_qp.size], want_qp.ravel())


def test_step_is_the_pipeline_of_the_twins():
    """The compiled step equals the stage twins chained in the driver's order (dense solve),
    over steps with the train entering the bridge, random currents and actuator commands."""
    batch = BatchSimulator([Scenario(speed_kmh=70.0, n_cars=2, run_in=1.0, actuator_tau=0.02)])
    batch.reset(B, np.random.default_rng(8))
    m, st, lay = naive.model_view(batch), batch.state, batch.layout
    rng = np.random.default_rng(9)
    batch.step(200)  # the front car on the bridge
    for _ in range(5):
        currents = rng.uniform(0.8, 1.2, (1, batch.n_motors))
        act = rng.uniform(-3e3, 3e3, (1, batch.n_actuators))
        before = type(st)(*(x.copy() for x in st))
        want_state, want = naive.naive_step(m, B, before, currents[B], act[B])
        rows, done = batch.step(1, currents, act)
        assert done[B] == 1 and st.status[B] == 0
        row = rows[B, 0]
        for name, w in want.items():
            start = getattr(lay, name)
            w = np.ravel(w)
            # accelerations: Newmark's a0 (u1 - u) cancels about four digits
            tol = 1e-10 if name in ("deck_acc", "obs_acc") else 1e-11
            np.testing.assert_allclose(row[start:start + w.size], w, rtol=tol,
                                       atol=tol * np.abs(w).max(), err_msg=name)
        for name, w in want_state.items():
            tol = 1e-10 if name in ("qdd", "udd") else 1e-11
            np.testing.assert_allclose(getattr(st, name)[B], w, rtol=tol,
                                       atol=tol * np.abs(w).max(), err_msg=name)
