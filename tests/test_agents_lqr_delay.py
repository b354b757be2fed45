"""The LQG's filter with the sensor delay against a naive twin, and on the service task."""

import numpy as np

from agents.controllers import Passive
from agents.lqr import LQG
from agents.rollout import make_env, passage

KW = {"task": "service", "run_in": 5.0, "run_out": 1.0, "n_modes": 4}


def test_a_delayed_observation_is_filtered_then_carried_over_the_delay():
    late = LQG.for_env(make_env(KW, 70.0, "AW2"))
    now = LQG.for_env(make_env({**KW, "sensor_delay": 0}, 70.0, "AW2"))
    assert late.delay == 1 and now.delay == 0
    assert np.array_equal(late.K, now.K) and np.array_equal(late.L, now.L)
    assert late.state_width == now.state_width + late.n_action
    rng = np.random.default_rng(0)
    m = len(late.labels)
    state, z = None, np.zeros(late.nz)
    sent = [np.zeros(late.n_action), np.zeros(late.n_action)]  # a_{k-2}, a_{k-1}
    for k in range(6):
        obs = rng.normal(scale=0.2, size=m)
        action, state = late.predict(obs, state, k == 0)
        # twin: the measured state x_{k-1} from the last estimate and a_{k-2}, then one
        # step ahead with a_{k-1}; the gain on it
        z = now._correct(0, z[None], obs[None, now.index[0]], sent[0][None])[0]
        ahead = now.Az @ z + now.Bz @ sent[1]
        expect = np.clip(-now.K @ ahead, -1.0, 1.0)
        assert np.allclose(action, expect, rtol=1e-5, atol=1e-6), k
        sent = [sent[1], action.astype(np.float64)]


def test_the_delay_aware_lqg_beats_passive_on_a_service_passage():
    env = make_env({"task": "service"}, 70.0, "AW2")
    lqg = passage(env, LQG.for_env(env), 30000)
    assert not lqg["terminated"]
    assert lqg["return"] > passage(env, Passive.for_env(env), 30000)["return"]
