"""The ``*_filtered`` indices of a passage against a naive twin of their definition."""

import numpy as np
import pytest
from scipy import signal

from limenv.metrics.filters import FILTER_ORDER
from limenv.sim import Scenario, Simulator
from limenv.sim.indices import FILTERED_OF


@pytest.fixture(scope="module")
def results():
    return Simulator(Scenario(speed_kmh=90.0, n_cars=1, load="AW0")).run(seed=3)


def _lowpass_ba(x, dt, fc):
    """Transfer-function (b, a) twin of the zero-phase low-pass, one signal at a time."""
    b, a = signal.butter(FILTER_ORDER, 2 * fc * dt)
    return signal.filtfilt(b, a, x, padlen=3 * (FILTER_ORDER + 1))


def test_every_paper_quantity_with_a_filter_has_its_filtered_key(results):
    row = results.filtered_indices()
    for key in FILTERED_OF:
        assert key in results.paper_maxima()
        assert np.isfinite(row[f"{key}_filtered"])


def test_filtered_offload_and_derailment_factors_follow_their_definition(results):
    dt = results.scenario.dt
    on = results.on_bridge()
    P = results["wheel_load"]  # (n, car, wheelset, side)
    H = results["lateral_force"]
    p_static = results.passage.static_wheel_loads
    window = int(round(2.0 / (results.scenario.speed * dt)))
    half = (window - 1) // 2
    dpp_max = qp_max = -np.inf
    for w in range(P.shape[2]):
        pf = [_lowpass_ba(P[:, 0, w, side], dt, 20.0) for side in (0, 1)]
        # per wheel (EN 14363): the rigid wheelset's H on its flange-side wheel, then
        # filtered wheel by wheel
        hw = H[:, 0, w]
        qf = [_lowpass_ba(np.where(hw >= 0.0, hw, 0.0), dt, 20.0),
              _lowpass_ba(np.where(hw < 0.0, hw, 0.0), dt, 20.0)]
        for side in (0, 1):
            dpp = (p_static[w, side] - pf[side]) / p_static[w, side]
            dpp_max = max(dpp_max, dpp[on].max())
        qp = np.maximum(np.abs(qf[0]) / pf[0], np.abs(qf[1]) / pf[1])
        for i in range(qp.size - window + 1):
            if on[i + half]:
                qp_max = max(qp_max, qp[i:i + window].mean())
    row = results.filtered_indices()
    assert row["offload_factor_filtered"] == pytest.approx(dpp_max, rel=1e-6)
    assert row["derailment_factor_filtered"] == pytest.approx(qp_max, rel=1e-6)


def test_filtered_deck_acceleration_uses_the_en1990_band(results):
    row = results.filtered_indices()
    assert row["deck_vertical_acceleration_cutoff_hz"] == 30.0  # f1 = 3.16 Hz, f3 << 30 Hz
    acc = results["deck_acc"][..., 1]
    twin = max(np.abs(_lowpass_ba(acc[:, s], results.scenario.dt, 30.0)).max()
               for s in range(acc.shape[1]))
    assert row["deck_vertical_acceleration_cms2_filtered"] == pytest.approx(1e2 * twin, rel=1e-6)
