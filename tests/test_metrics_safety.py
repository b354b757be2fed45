"""Q/P, dP/P and Prud'homme on hand-made cases."""

import numpy as np
import pytest

from limenv.metrics import (
    derailment_factor,
    offload_factor,
    prudhomme_limit,
    prudhomme_ratio,
    wheelset_offload_factor,
)


def test_equal_loads_flange_is_twice_proportional():
    H, P = 12.0e3, 60.0e3
    prop = derailment_factor(H, P, P, split="proportional")
    flange = derailment_factor(H, P, P, split="flange")
    assert prop == pytest.approx(H / (2 * P))
    assert flange == pytest.approx(2 * prop)


def test_flange_side_follows_the_sign_of_H():
    # H > 0 pushes the track to the left: the left wheel's flange bears
    assert derailment_factor(10.0, 50.0, 100.0) == pytest.approx(0.2)
    assert derailment_factor(-10.0, 50.0, 100.0) == pytest.approx(0.1)
    assert derailment_factor(-10.0, 50.0, 100.0, "proportional") == pytest.approx(10 / 150)


def test_time_history_shapes_broadcast():
    H = np.array([[1.0, -2.0], [3.0, 0.0], [-4.0, 5.0]])  # (n_steps, n_wheelsets)
    PL = np.array([10.0, 20.0])
    PR = np.array([[40.0, 50.0]])
    q = derailment_factor(H, PL, PR)
    np.testing.assert_allclose(q, [[0.1, 0.04], [0.3, 0.0], [0.1, 0.25]])


def test_wheel_lift_gives_infinite_q_over_p():
    assert derailment_factor(1.0, 0.0, 100.0) == np.inf
    assert derailment_factor(1.0, -5.0, 100.0) == np.inf
    assert derailment_factor(1.0, -5.0, 100.0, "proportional") == pytest.approx(1 / 95)


def test_offload_of_static_loads_is_zero():
    P_static = np.array([61.0e3, 59.0e3, 62.5e3, 58.0e3])
    np.testing.assert_array_equal(offload_factor(P_static, P_static), 0.0)
    np.testing.assert_array_equal(wheelset_offload_factor(60.0e3, 60.0e3), 0.0)


def test_offload_hand_values():
    P_static = 60.0e3
    P = np.array([[45.0e3, 75.0e3], [60.0e3, 0.0]])
    np.testing.assert_allclose(offload_factor(P, P_static), [[0.25, -0.25], [0.0, 1.0]])
    # dP = (75 - 45)/2 = 15 kN on a mean of 60 kN
    assert wheelset_offload_factor(45.0e3, 75.0e3) == pytest.approx(0.25)
    assert wheelset_offload_factor(75.0e3, 45.0e3) == pytest.approx(0.25)


def test_prudhomme_limit():
    # docs/REFERENCE-DATA.md: 12.75 t axle -> 44.6 kN, computed with 1 t = 10 kN (P0 = 127.5 kN)
    assert prudhomme_limit(127.5e3) == pytest.approx(44.6e3, abs=0.05e3)
    # with standard gravity the same axle gives 0.85 (10 + 125.03/3) kN
    assert prudhomme_limit(12.75e3 * 9.80665) == pytest.approx(43.93e3, abs=0.01e3)
    np.testing.assert_allclose(prudhomme_limit([30.0e3, 60.0e3]), [17.0e3, 25.5e3])
    assert prudhomme_ratio(-17.0e3, 30.0e3) == pytest.approx(1.0)


@pytest.mark.parametrize("call, name", [
    (lambda: derailment_factor(1.0, 1.0, 1.0, split="half"), "split"),
    (lambda: derailment_factor([], 1.0, 1.0), "H"),
    (lambda: derailment_factor(1.0, [np.nan], 1.0), "P_left"),
    (lambda: derailment_factor(np.ones(3), np.ones(2), 1.0), "H"),
    (lambda: offload_factor(1.0, 0.0), "P_static"),
    (lambda: offload_factor([], 1.0), "P"),
    (lambda: wheelset_offload_factor(1.0, []), "P_right"),
    (lambda: prudhomme_limit(-1.0), "P0_axle"),
])
def test_bad_input_names_the_parameter(call, name):
    with pytest.raises(ValueError, match=name):
        call()
