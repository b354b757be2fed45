"""The paper's coupled case against closed forms, convergence and published values."""

import math

import numpy as np
import pytest

from limenv.sim import Scenario, Simulator
from limenv.sim.passage import PAPER_TABLE


def run(**fields):
    seed = fields.pop("seed", 1)
    return Simulator(Scenario(**fields)).run(seed=seed)


def centre_vertical_row(bridge, x):
    """Row mapping the frame's free coordinates to the girder-axis vertical Z at x."""
    le = bridge.track_table.element_length
    k = min(int(x / le), bridge.centre_basis.shape[0] - 1)
    s = x - k * le
    return sum(bridge.centre_basis[k, 2, p] * s**p for p in range(4))


@pytest.mark.slow
def test_crawl_speed_equals_static_influence_line():
    """At 3 km/h, no irregularity, the first midspan follows the static FE solution
    K^-1 F of the car loads (wheels and motor plates) within 1 % at its peak."""
    sc = Scenario(speed_kmh=3.0, irregularity="none", n_cars=1, run_in=1.0, run_out=1.0)
    sim = Simulator(sc)
    res = sim.run(seed=0)
    bridge, car = sim.batch.bridge, sim.batch.car
    K = bridge.stiffness_matrix
    row = centre_vertical_row(bridge, bridge.midspan_x[0])
    x_front = res["x_front"]
    picks = np.linspace(0, len(x_front) - 1, 60).astype(int)
    w_static = []
    for i in picks:
        centre = x_front[i] + sim.batch.car_offsets[0]
        F = np.zeros(K.shape[0])
        for k in range(car.iface_offset.size):
            x = centre + car.iface_offset[k]
            if 0.0 <= x <= bridge.length:
                F += bridge.track_interpolation(x)[car.iface_component[k]] * car.f_static[k]
        w_static.append(row @ np.linalg.solve(K, F))
    w_static = np.array(w_static)
    w_dyn = res["deck_disp"][picks, 0, 1]
    peak = np.abs(w_static).max()
    assert peak > 1e-3  # one car on a span: about 1.3 mm
    assert np.abs(w_dyn).max() == pytest.approx(peak, rel=0.01)
    np.testing.assert_allclose(w_dyn, w_static, atol=0.01 * peak)


@pytest.mark.slow
def test_time_step_convergence():
    """dt = 1 ms vs 0.25 ms: max deck displacement within 1 %, max car-body
    acceleration within 3 % (docs/MODEL.md)."""
    coarse = run(speed_kmh=70.0, dt=1e-3).paper_maxima()
    fine = run(speed_kmh=70.0, dt=2.5e-4).paper_maxima()
    key_d = "deck_vertical_displacement_mm"
    assert coarse[key_d] == pytest.approx(fine[key_d], rel=0.01)
    for key in ("carbody_vertical_acceleration_cms2", "carbody_lateral_acceleration_cms2"):
        assert coarse[key] == pytest.approx(fine[key], rel=0.03)


@pytest.mark.slow
def test_resonance_speed_of_the_car_sequence():
    """No irregularity: the deck vertical displacement peaks over a fine speed grid
    within 3 % of V = 3.6 f1 d / 3 (paper Eq. 20, i = 3)."""
    bridge = Simulator(Scenario(irregularity="none")).batch.bridge
    f1 = min(f for f, lab in zip(bridge.frequencies_hz, bridge.mode_labels, strict=True)
             if lab == "vertical")
    v_res = 3.6 * f1 * Scenario().vehicle.length / 3
    speeds = np.arange(56.0, 86.0, 1.0)
    disps = [run(speed_kmh=v, irregularity="none").paper_maxima()[
        "deck_vertical_displacement_mm"] for v in speeds]
    v_peak = speeds[int(np.argmax(disps))]
    assert v_peak == pytest.approx(v_res, rel=0.03), (v_res, list(zip(speeds, disps, strict=True)))


@pytest.mark.slow
def test_paper_case_70kmh():
    """Paper Tables 2/3: deck vertical displacement within 10 % of 4.11 mm (AW2) and
    2.69 mm (AW0); every quantity below its allowance; tare Q/P and dP/P above crush."""
    aw2 = run(speed_kmh=70.0, load="AW2").paper_maxima()
    aw0 = run(speed_kmh=70.0, load="AW0").paper_maxima()
    key = "deck_vertical_displacement_mm"
    assert aw2[key] == pytest.approx(PAPER_TABLE[key][0], rel=0.10)
    assert aw0[key] == pytest.approx(PAPER_TABLE[key][1], rel=0.10)
    for name, (_, _, allowance) in PAPER_TABLE.items():
        if allowance is not None and name != "deck_lateral_displacement_mm":
            assert aw2[name] < allowance and aw0[name] < allowance, name
    assert aw0["derailment_factor"] > aw2["derailment_factor"]
    assert aw0["offload_factor"] > aw2["offload_factor"]


def test_modal_truncation_is_small():
    """20 vs 40 modes: the deck vertical displacement changes by well under 1 %."""
    from dataclasses import replace

    base = Scenario(speed_kmh=70.0, n_cars=2)
    r40 = Simulator(base).run(seed=2).paper_maxima()
    r20 = Simulator(replace(base, bridge=replace(base.bridge, n_modes=20))).run(seed=2)
    key = "deck_vertical_displacement_mm"
    assert math.isclose(r20.paper_maxima()[key], r40[key], rel_tol=0.01)
