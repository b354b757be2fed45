"""The preview LQ (agents.preview): the LQG itself on a track it previews as flat, better
than the LQG and passive with the preview, refused without it."""

import numpy as np
import pytest

from agents.controllers import Passive, applicable, controller_class
from agents.lqr import LQG
from agents.preview import Preview
from agents.rollout import make_env, passage

SEED, SPEED = 30000, 70.0


def test_a_flat_preview_leaves_the_lqg_as_it_is():
    env = make_env({"task": "nominal", "wheelbase_preview": True}, SPEED, "AW2")
    lqg, prev = LQG.for_env(env), Preview.for_env(env)
    labels = env.unwrapped.observation_labels
    rng = np.random.default_rng(0)
    obs = rng.normal(scale=0.3, size=(5, len(labels)))
    obs[:, [i for i, lab in enumerate(labels) if " track " in lab]] = 0.0
    a_lqg, s_lqg = lqg.predict(obs, None, np.ones(5, bool))
    a_prev, s_prev = prev.predict(obs, None, np.ones(5, bool))
    assert np.array_equal(a_lqg, a_prev)
    assert np.array_equal(s_prev[:, :lqg.state_width], s_lqg)
    assert s_prev.shape[1] == lqg.state_width + 9  # 3 wheelsets x 3 components


def test_the_preview_beats_the_lqg_and_passive_on_a_nominal_passage():
    env = make_env({"task": "nominal", "wheelbase_preview": True}, SPEED, "AW2")
    ret = {name: passage(env, c, SEED) for name, c in
           (("passive", Passive.for_env(env)), ("lqg", LQG.for_env(env)),
            ("preview", Preview.for_env(env)))}
    assert ret["preview"]["return"] > ret["lqg"]["return"] > ret["passive"]["return"]
    assert (ret["preview"]["carbody_vertical_rms_cms2"]
            < ret["lqg"]["carbody_vertical_rms_cms2"])


def test_preview_needs_the_wheelbase_preview():
    env = make_env({"task": "nominal"}, SPEED, "AW2")
    with pytest.raises(ValueError, match="wheelbase_preview=True"):
        Preview.for_env(env)
    assert "preview" not in applicable(env.unwrapped.config)
    with_preview = make_env({"task": "nominal", "wheelbase_preview": True}, SPEED, "AW2")
    assert "preview" in applicable(with_preview.unwrapped.config)
    assert controller_class("preview") is Preview
    assert Preview.ENV_KWARGS == {"wheelbase_preview": True}
