"""Where the coupled step's time goes: each stage of ``limenv.sim.stages`` timed alone on
the solver's own arrays, with the whole paper train on the bridge (thread CPU time, warm,
``R`` repeats, the best of 5).

``python -m benchmarks.bench_stages [rigid|hertz|creep]``. The stages marked * run once per
pass of the fixed point on the nonlinear forces (``lim_iters`` of the outputs: about 2 on
the rigid contact, 4 on hertz and creep); the others once per step. The contact's own roles
are not timed here.
"""

# ruff: noqa: E701, E731
import sys
import time

import numpy as np
from numba import njit

from limenv.sim import Scenario, Simulator
from limenv.sim.stages import (
    apply_lim_forces,
    assemble_modal,
    car_outputs,
    car_response,
    car_rhs,
    deck_outputs,
    interface_forces,
    lim_forces,
    modal_load,
    modal_solve,
    newmark_history,
    track_input,
)

contact = sys.argv[1] if len(sys.argv) > 1 else "rigid"
sim = Simulator(Scenario(contact=contact))
sim.reset(1)
sol = sim.batch.solver
m, p, st, ws, lay = sol.shared, sol.passages, sol.state, sol.ws, sol.layout
for _ in range(400):
    sim.step(20)
    if ws.onb[0].all():
        break
print("all on bridge:", bool(ws.onb[0].all()), "t", st.t[0], "n_on", int(ws.onb[0].sum()), "of", ws.onb[0].size)
P = type(p)(*[a[0] for a in p])
S = type(st)(*[a[0] for a in st])
W = type(ws)(*[a[0] for a in ws])
v = float(P.speed)
a0, a1, a2 = m.a0, m.a1, m.a2
patterns = (m.uu_count, m.uu_cols, m.uw_count, m.uw_cols, m.wu_count, m.wu_cols, m.ww_count, m.ww_cols)
xf = float(P.x_front0 + v * S.t)
row = np.zeros(lay.width)
cur = np.ones(m.motor_dofs.shape[0] * st.u.shape[1])
R = 2000

@njit
def t_hist(R, q, qd, qdd, cd, a0, a1, a2, hv, ha, r0):
    for _ in range(R): newmark_history(q, qd, qdd, cd, a0, a1, a2, hv, ha, r0)
@njit
def t_track(R, xf, v, car_off, iface_off, comp, irrm, cs, shape, el, bl, irr, x0, dx, plate, hv, ha, G, onb, rs, wc):
    n = 0
    for _ in range(R): n += track_input(xf, v, car_off, iface_off, comp, irrm, cs, shape, el, bl, irr, x0, dx, plate, hv, ha, G, onb, rs, wc)
    return n
@njit
def t_rhs(R, u, ud, udd, fa, wc, a0, a1, a2, P, pat, huv, hua, bu, ub0, fc0):
    for _ in range(R): car_rhs(u, ud, udd, fa, wc, a0, a1, a2, P, pat, huv, hua, bu, ub0, fc0)
@njit
def t_asm(R, d, T0, T1, T2, G, onb, cs, ic, grp, gc, gn, gc2, gn2, gh0, H4, A):
    for _ in range(R): assemble_modal(d, T0, T1, T2, G, onb, cs, ic, grp, gc, gn, gc2, gn2, gh0, H4, A)
@njit
def t_load(R, rhs0, fc, G, onb, cs, ic, q1):
    for _ in range(R): modal_load(rhs0, fc, G, onb, cs, ic, q1)
@njit
def t_solve(R, A, d, q1):
    q = q1.copy()
    for _ in range(R):
        q1[:] = q
        modal_solve(A, d, True, q1)
@njit
def t_resp(R, q1, v, a1, ubar, wc, G, onb, cs, ic, PK, PC, u1, gq, w1):
    for _ in range(R): car_response(q1, v, a1, ubar, wc, G, onb, cs, ic, PK, PC, u1, gq, w1)
@njit
def t_apply(R, ub0, fc0, lu, lw, f0, KB, QKB, mi, ub, fc):
    for _ in range(R): apply_lim_forces(ub0, fc0, lu, lw, f0, KB, QKB, mi, ub, fc)
@njit
def t_lim(R, u1, w1, gq, rs, cur, md, mi, lp, f0, z0, hl, hw, mc, lu, lw, row, g, gm, lf):
    c = 0.0
    for _ in range(R):
        ch, col = lim_forces(u1, w1, gq, rs, cur, md, mi, lp, f0, z0, hl, hw, mc, lu, lw, row, g, gm, lf)
        c += ch
    return c
@njit
def t_deck(R, q, qdd, fs, G, onb, cs, ic, mid, om2, qs, row, a, b, c):
    for _ in range(R): deck_outputs(q, qdd, fs, G, onb, cs, ic, mid, om2, qs, row, a, b, c)
@njit
def t_caro(R, u, udd, fa, obs, Ba, row, a, b, c):
    for _ in range(R): car_outputs(u, udd, fa, obs, Ba, row, a, b, c)
@njit
def t_ifc(R, q1, fc, G, onb, cs, ic, T0, T1, T2, tc, tcl, t2c, t2cl, gq, fk):
    for _ in range(R): interface_forces(q1, fc, G, onb, cs, ic, T0, T1, T2, tc, tcl, t2c, t2cl, gq, fk)

calls = [
 ("newmark_history", lambda: t_hist(R, S.q, S.qd, S.qdd, m.cdamp, a0, a1, a2, W.hv, W.ha, W.rhs0)),
 ("track_input", lambda: t_track(R, xf, v, m.car_off, m.iface_off, m.iface_comp, m.iface_irr, m.comp_start, m.shape, m.elem_len, m.bridge_len, P.irr, P.irr_x0, m.irr_dx, P.plate, W.hv, W.ha, W.G, W.onb, W.rslope, W.wc)),
 ("car_rhs", lambda: t_rhs(R, S.u, S.ud, S.udd, S.f_act, W.wc, a0, a1, a2, P, patterns, W.hu_v, W.hu_a, W.base_u, W.ubar0, W.fc0)),
 ("assemble_modal+LU", lambda: t_asm(R, m.diag_a, P.T0, P.T1, P.T2, W.G, W.onb, m.comp_start, m.iface_comp, m.grp, m.grp_cols, m.grp_count, m.grp_cols2, m.grp_count2, m.grp_h0, W.H4, W.A)),
 ("apply_lim_forces*", lambda: t_apply(R, W.ubar0, W.fc0, S.lim_u, S.lim_w, m.lim_f0, P.KB, P.QKB, m.motor_iface, W.ubar, W.fc)),
 ("modal_load*", lambda: t_load(R, W.rhs0, W.fc, W.G, W.onb, m.comp_start, m.iface_comp, W.q1)),
 ("modal_solve*", lambda: t_solve(R, W.A, m.diag_a, W.q1)),
 ("car_response*", lambda: t_resp(R, W.q1, v, a1, W.ubar, W.wc, W.G, W.onb, m.comp_start, m.iface_comp, P.P_K, P.P_C, W.u1, W.gq, W.w1)),
 ("lim_forces*", lambda: t_lim(R, W.u1, W.w1, W.gq, W.rslope, cur, m.motor_dofs, m.motor_iface, m.lim_params, m.lim_f0, m.lim_z0, m.lim_half_len, m.lim_half_wid, m.min_clearance, S.lim_u.copy(), S.lim_w.copy(), row, lay.gap, lay.gap_min, lay.lim_force)),
 ("deck_outputs", lambda: t_deck(R, S.q, S.qdd, P.f_static, W.G, W.onb, m.comp_start, m.iface_comp, m.midspan, m.omega2, W.qs, row, lay.deck_disp, lay.deck_acc, lay.deck_static)),
 ("car_outputs", lambda: t_caro(R, S.u, S.udd, S.f_act, m.obs_rows, P.B_act, row, lay.obs_acc, lay.stroke, lay.act_force)),
 ("interface_forces", lambda: t_ifc(R, W.q1, W.fc, W.G, W.onb, m.comp_start, m.iface_comp, P.T0, P.T1, P.T2, m.t_count, m.t_cols, m.t2_count, m.t2_cols, W.gq, W.fk)),
]
tot = 0
A_saved = None
for name, f in calls:
    f()
    if name.startswith("assemble"):
        A_saved = W.A.copy()
    ts = []
    for _ in range(5):
        if name.startswith("modal_solve"):
            W.A[:] = A_saved
        t0 = time.thread_time()
        f()
        ts.append(time.thread_time() - t0)
    us = 1e6 * min(ts) / R
    tot += us
    print(f"{name:20s} {us:7.2f} us", flush=True)
print("sum (once each; * = per fixed-point iteration)", round(tot, 2))
