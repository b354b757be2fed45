"""LimBridge-v0 inputs cannot surprise: every real number type is accepted, anything else
is refused with a ValueError or TypeError that names the argument, and a property-based
test drives keyword arguments, reset options and actions with arbitrary values."""

from __future__ import annotations

import inspect
import math
import os
import traceback
from dataclasses import fields, replace
from decimal import Decimal
from fractions import Fraction
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import limenv
from limenv import validation as v
from limenv.bridge import BridgeConfig
from limenv.env import EnvConfig, LimBridgeEnv, LimBridgeVectorEnv
from limenv.env.config import KEYWORDS, SCENARIO_KEYWORDS
from limenv.env.engine import RESET_OPTIONS
from limenv.sim import Scenario
from limenv.sim.config import FIELD_CHECKS
from limenv.track import SPECTRUM_NAMES

ID = "LimBridge-v0"
SHORT = dict(n_cars=1, bridge=BridgeConfig(n_spans=1, n_modes=6, calibrate=False),
             run_in=2.0, run_out=0.0, taper=2.0, speed_kmh=120.0)
LIMENV_DIR = str(Path(limenv.__file__).parent)


def rollout(env, n=20, seed=0):
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        out.append(env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)))
    return out


def test_numpy_scalars_and_other_real_types_are_accepted_as_their_values():
    plain = LimBridgeEnv(**dict(SHORT, n_cars=2, speed_kmh=110.0, band=(1.0, 80.0)))
    typed = LimBridgeEnv(**dict(SHORT, n_cars=np.int64(2), speed_kmh=np.float32(110),
                                band=np.array([1.0, 80.0]), run_in=Fraction(2),
                                taper=Decimal("2"), run_out=np.int32(0)))
    assert typed.config == plain.config
    typed_kw, plain_kw = typed.config.keyword_arguments(), plain.config.keyword_arguments()
    for name in ("n_cars", "speed_kmh", "run_in", "taper", "run_out"):
        assert type(typed_kw[name]) is type(plain_kw[name]), name
    assert type(typed.config.scenario.band) is tuple
    for a, b in zip(rollout(plain), rollout(typed), strict=True):
        assert np.array_equal(a[0], b[0]) and a[1] == b[1]
    ranged = LimBridgeEnv(**dict(SHORT, speed_kmh=[np.float64(100), np.int16(130)],
                                 load=np.array(["AW0", "AW2"])))
    assert ranged.config.speed_kmh == (100.0, 130.0) and ranged.config.load == ("AW0", "AW2")
    assert LimBridgeEnv(**dict(SHORT, speed_kmh=np.array(110.0))).config.speed_kmh == 110.0
    env = gym.make(ID, **dict(SHORT, speed_kmh=np.float32(70), n_cars=np.int64(2)))
    assert env.unwrapped.config.scenario.n_cars == 2
    _, info = env.reset(seed=0, options={"speed_kmh": np.float32(90), "band": [2, 60]})
    assert info["speed_kmh"] == 90.0


@pytest.mark.parametrize("name, value", [
    ("speed_kmh", "70"), ("speed_kmh", True), ("n_cars", "2"), ("n_cars", True),
    ("ctrl_dt", "0.01"), ("band", "1, 80"), ("load", 2), ("control", 1),
    ("irregularity", None), ("current_delta", 0.1 + 0j), ("bridge", 3.5),
    ("max_episode_steps", "100"), ("w_gap", [0.5]),
])
def test_values_of_the_wrong_type_are_a_type_error_naming_the_argument(name, value):
    with pytest.raises(TypeError, match=name) as err:
        LimBridgeEnv(**dict(SHORT, **{name: value}))
    assert isinstance(err.value, ValueError)  # what configuration error handlers catch
    assert "[1]" not in str(err.value)  # a string is no sequence of speeds


def test_an_unknown_keyword_is_a_value_error_listing_the_accepted_ones():
    from limenv.env.sb3 import LimBridgeSB3VecEnv

    makers = (lambda **kw: LimBridgeEnv(**kw), lambda **kw: gym.make(ID, **kw),
              lambda **kw: LimBridgeVectorEnv(2, **kw),
              lambda **kw: gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point",
                                        **kw),
              lambda **kw: LimBridgeSB3VecEnv(2, **kw))
    for make in makers:
        with pytest.raises(ValueError, match="unknown keyword argument 'speed'") as err:
            make(**dict(SHORT, speed=70.0))
        assert not isinstance(err.value, TypeError)
        accepted = str(err.value).split("accepted: ")[1]
        assert all(n in accepted.split(", ") for n in (*KEYWORDS, "render_mode"))


def test_the_spectrum_names_are_listed_once():
    with pytest.raises(ValueError, match="irregularity") as err:
        LimBridgeEnv(**dict(SHORT, irregularity="cobbles"))
    assert str(err.value).count("'none'") == 1
    assert all(f"'{name}'" in str(err.value) for name in SPECTRUM_NAMES)


def test_a_passage_longer_than_the_cap_is_refused_unless_the_cap_is_raised():
    env = LimBridgeEnv(**SHORT)
    distance = env._engine.passage_distance
    slowest = 3.6 * distance / (1_000_000 * 1e-3)  # km/h at the default cap
    LimBridgeEnv(**dict(SHORT, speed_kmh=1.001 * slowest))
    for speed in (0.999 * slowest, 0.001, 5e-324):
        with pytest.raises(ValueError, match="speed_kmh .*max_passage_steps"):
            LimBridgeEnv(**dict(SHORT, speed_kmh=speed))
    with pytest.raises(ValueError, match="max_passage_steps"):
        LimBridgeEnv(**dict(SHORT, speed_kmh=(0.001, 120.0)))
    raised = LimBridgeEnv(**dict(SHORT, speed_kmh=0.001, max_passage_steps=10**9))
    raised.reset(seed=0)
    assert raised.episode_steps == math.ceil(raised.batch.n_steps(0) / 10) > 10**7
    env.reset(seed=0)
    before = env.scenario
    with pytest.raises(ValueError, match=r"options\['speed_kmh'\] .*max_passage_steps"):
        env.reset(seed=0, options={"speed_kmh": 0.01})
    assert env.scenario is before  # nothing changed
    env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    vec = LimBridgeVectorEnv(2, **SHORT)
    with pytest.raises(ValueError, match="max_passage_steps"):
        vec.reset(seed=0, options={"speed_kmh": 0.01})


def test_the_compiled_step_refuses_actions_it_would_misread():
    """``PassageBatch.step`` hands ``actions`` to compiled code typed at its first call: an
    int64 or a strided array is a TypeError before anything changes, not misread."""
    env = LimBridgeEnv(**SHORT)
    env.reset(seed=0)
    engine = env.unwrapped._engine
    n = engine.n_action
    t0 = float(engine.sim.state.t[0])
    for bad, what in ((np.zeros((1, n), dtype=np.int64), "int64"),
                      (np.zeros((1, 2 * n))[:, ::2], "not C-contiguous"),
                      (np.zeros(n), "1 dimensions")):
        with pytest.raises(TypeError, match=f"actions must be a C-contiguous float64 .*{what}"):
            engine.step(bad)
    with pytest.raises(ValueError, match=r"actions must have shape \(1, "):
        engine.step(np.zeros((1, n + 1)))
    assert float(engine.sim.state.t[0]) == t0
    engine.step(np.zeros((1, n)))
    assert float(engine.sim.state.t[0]) > t0


def test_reset_mask_is_refused_on_the_single_environment():
    env = LimBridgeEnv(**SHORT)
    with pytest.raises(ValueError, match="reset_mask"):
        env.reset(seed=0, options={"reset_mask": np.array([True])})
    with pytest.raises(TypeError, match="options"):
        env.reset(seed=0, options=["speed_kmh", 70.0])


def test_init_shows_every_keyword_argument_with_its_default_and_documents_it():
    sig = inspect.signature(LimBridgeEnv)
    names = list(KEYWORDS)
    assert list(sig.parameters) == ["render_mode", *names]
    for name, default in EnvConfig().keyword_arguments().items():
        shown = sig.parameters[name].default
        if hasattr(default, "__dataclass_fields__"):  # BridgeConfig(), HertzContact(), ...
            assert repr(shown) == f"{type(default).__name__}()"
        else:
            assert shown == default, name
    doc = LimBridgeEnv.__init__.__doc__
    for name in ("render_mode", *names):
        assert f"\n            {name}: " in doc, name
    assert list(inspect.signature(LimBridgeVectorEnv).parameters)[-len(names):] == names
    for prop in ("observation_labels", "reward_weights", "max_episode_steps",
                 "longest_episode_steps"):
        assert getattr(LimBridgeEnv, prop).__doc__, prop


# A value each scenario field refuses
BAD_SCENARIO_VALUES = {
    "speed_kmh": 500.0, "load": "AW9", "n_cars": 0, "irregularity": "cobbles",
    "band": (0.01, 80.0), "short_wave": "gravel", "contact_patch_length": 0.1,
    "run_in": -1.0, "run_out": 2e4, "taper": -1.0, "dt": 0.5, "actuator_tau": -1.0,
    "lim_tol": 0.0, "plate_follows_track": 1, "tilt_gravity": 0,
    "contact": "soft", "hertz": "stiff", "creep": "dry",
    "bridge": "no_such_bridge.yaml", "vehicle": "paper",
    "curve_radius": 10.0, "cant": 300.0, "transition": -1.0, "alignment": "no_such.csv",
    "curved_girder": 1,
}


def test_every_scenario_field_is_checked_by_the_scenario():
    assert set(FIELD_CHECKS) == {f.name for f in fields(Scenario)} == set(BAD_SCENARIO_VALUES)
    for name, bad in BAD_SCENARIO_VALUES.items():
        with pytest.raises(ValueError, match=rf"^{name}\b"):
            Scenario(**{name: bad})


def test_the_environment_leaves_the_scenario_fields_to_the_scenario_checks():
    """A keyword argument that sets a scenario field is refused with the scenario's own
    error under the keyword's name (``sim_dt`` for ``dt``), through gym.make too; n_modes
    with the bridge's."""
    for key, name in {**SCENARIO_KEYWORDS, "speed_kmh": "speed_kmh", "load": "load"}.items():
        bad = BAD_SCENARIO_VALUES[name]
        with pytest.raises(ValueError) as own:
            Scenario(**{name: bad})
        with pytest.raises(ValueError) as env:
            gym.make(ID, **dict(SHORT, **{key: bad}))
        assert type(env.value) is type(own.value), key
        # (gym.make adds where a TypeError came from)
        assert str(env.value).startswith(str(own.value).replace(name, key, 1)), key
    with pytest.raises(ValueError) as own:
        replace(SHORT["bridge"], n_modes=0)
    with pytest.raises(ValueError) as env:
        gym.make(ID, **dict(SHORT, n_modes=0))
    assert str(env.value) == str(own.value) and "n_modes must be an integer from the " in str(
        own.value)


def test_a_scenario_keeps_the_plain_values_of_any_real_type():
    plain = Scenario(n_cars=2, band=(1.0, 80.0), dt=1e-3, run_in=2.0, speed_kmh=110.0,
                     bridge=BridgeConfig(n_modes=6))
    typed = Scenario(n_cars=np.int64(2), band=np.array([1, 80]), dt=Fraction(1, 1000),
                     run_in=Decimal(2), speed_kmh=np.float32(110),
                     bridge=BridgeConfig(n_modes=np.int16(6)))
    assert typed == plain
    for f in fields(Scenario):
        assert type(getattr(typed, f.name)) is type(getattr(plain, f.name)), f.name
    assert type(typed.band[0]) is float and type(typed.bridge.n_modes) is int


def test_the_configuration_holds_the_scenario_and_its_keywords_make_it_again():
    cfg = EnvConfig.from_kwargs(dict(SHORT, n_modes=4, speed_kmh=(100, 130), sim_dt=5e-4,
                                     load=["AW0", "AW2"], band=(2, 60), control="both"))
    s = cfg.scenario
    assert (s.speed_kmh, s.load, s.dt, s.band, s.bridge.n_modes) == (100.0, "AW0", 5e-4,
                                                                     (2.0, 60.0), 4)
    assert s.actuator_tau == 0.01 and cfg.substeps == 20
    assert (cfg.speed_kmh, cfg.load) == ((100.0, 130.0), ("AW0", "AW2"))
    assert EnvConfig.from_kwargs(cfg.keyword_arguments()) == cfg
    assert list(cfg.keyword_arguments()) == list(KEYWORDS)
    assert EnvConfig.from_kwargs({}) == EnvConfig()
    # built from a scenario: its speed and load unless ranges are given
    own = EnvConfig(scenario=Scenario(speed_kmh=90.0, load="AW0"))
    assert (own.speed_kmh, own.load, own.scenario.actuator_tau) == (90.0, "AW0", 0.0)
    ranged = EnvConfig(scenario=own.scenario, speed_kmh=(60, 80), load=("AW2", "AW0"))
    assert (ranged.scenario.speed_kmh, ranged.scenario.load) == (60.0, "AW2")
    with pytest.raises(TypeError, match="scenario must be a Scenario"):
        EnvConfig(scenario="paper")


def test_validation_accepts_real_numbers_and_refuses_the_rest():
    for value in (3, 3.0, np.int8(3), np.uint64(3), np.float32(3), Fraction(6, 2),
                  Decimal(3), np.array(3)):
        assert v.integer("n", value, 0) == 3 and type(v.integer("n", value, 0)) is int
        assert v.positive("x", value) == 3.0 and type(v.positive("x", value)) is float
    for value in (2.5, np.float64(2.5), Fraction(5, 2)):
        with pytest.raises(ValueError, match="n must be an integer"):
            v.integer("n", value, 0)
    for value in (math.nan, math.inf, -math.inf, np.float32("nan"), Decimal("NaN"),
                  Decimal("sNaN"), 10**400):
        with pytest.raises(ValueError, match="x must be finite") as err:
            v.positive("x", value)
        assert not isinstance(err.value, TypeError)
    with pytest.raises(ValueError, match="n must be finite"):
        v.integer("n", math.nan, 0)
    for value in ("3", b"3", True, np.bool_(True), None, 3j, [3], np.array([3.0]), object()):
        with pytest.raises(v.ArgumentTypeError, match="must be a real number"):
            v.positive("x", value)
        with pytest.raises(TypeError, match="n must be an integer"):
            v.integer("n", value, 0)
    with pytest.raises(TypeError, match="pick must be one of 'a', 'b'; got 1"):
        v.one_of("pick", 1, ("a", "b"))
    with pytest.raises(TypeError, match="pick must be one of"):
        v.one_of("pick", np.array(["a", "b"]), ("a", "b"))


# -- property-based: arbitrary keyword arguments, reset options and actions ---------------

CONFIG_NAMES = KEYWORDS
REALS = st.one_of(
    st.integers(-3, 130), st.integers(), st.floats(),
    st.floats(-1e3, 1e3, width=32).map(np.float32), st.integers(-3, 70).map(np.int64),
    st.fractions(min_value=-1000, max_value=1000, max_denominator=10))
WORDS = st.sampled_from(("suspension", "motor", "both", "sensors", "full", "AW0", "AW2",
                         "none", "fra6", "china_ballastless", "70", "", "rerun"))
VALUES = st.one_of(
    REALS, WORDS, st.none(), st.booleans(), st.tuples(REALS, REALS), st.tuples(WORDS, WORDS),
    st.lists(st.one_of(REALS, WORDS), max_size=3),
    st.sampled_from((np.array([60.0, 90.0]), np.zeros((2, 2)), np.array(["AW0"]), 1 + 2j,
                     {"a": 1}, b"AW2", BridgeConfig())))
KWARGS = st.dictionaries(st.sampled_from((*CONFIG_NAMES, "speed", "render")), VALUES,
                         max_size=2)
OPTIONS = st.one_of(st.none(), VALUES,
                    st.dictionaries(st.sampled_from((*RESET_OPTIONS, "reset_mask", "seed")),
                                    VALUES, max_size=2))


def _raised_here_naming(err: BaseException, names) -> None:
    """``err`` is a ValueError or TypeError raised by limenv (not from inside numpy or
    numba) whose message names one of ``names``."""
    assert isinstance(err, ValueError | TypeError), repr(err)
    assert any(n in str(err) for n in names), (str(err), names)
    innermost = traceback.extract_tb(err.__traceback__)[-1].filename
    assert innermost.startswith(LIMENV_DIR), (innermost, repr(err))


def _actions(shape):
    n = shape[0]
    return st.one_of(
        st.lists(st.floats(-2.0, 2.0), min_size=n, max_size=n).map(np.array),
        st.lists(st.floats(), min_size=n, max_size=n),
        st.lists(st.floats(-5.0, 5.0, width=32), min_size=n, max_size=n)
        .map(lambda x: np.array(x, dtype=np.float32)),
        st.integers(-3, 3).map(lambda k: np.full(n, k)),
        st.lists(st.floats(-1, 1), min_size=0, max_size=n + 1),
        VALUES)


@pytest.mark.slow
# random examples locally; a fixed sequence in CI (CI=true), so a landing never rests on a draw
@settings(max_examples=80, deadline=None, database=None,
          derandomize=os.environ.get("CI") == "true",
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_arbitrary_inputs_work_or_are_refused_by_name(data):
    kwargs = data.draw(KWARGS, label="kwargs")
    try:
        env = LimBridgeEnv(**{**SHORT, **kwargs})
    except Exception as err:  # noqa: BLE001 - the property is about what is raised
        _raised_here_naming(err, tuple(kwargs))
        event("keyword arguments refused")
        return
    options = data.draw(OPTIONS, label="options")
    try:
        obs, _ = env.reset(seed=0, options=options)
    except Exception as err:  # noqa: BLE001
        _raised_here_naming(err, ("options",))
        event("reset options refused")
        obs, _ = env.reset(seed=0)
    assert np.isfinite(obs).all()
    for _ in range(3):
        action = data.draw(_actions(env.action_space.shape), label="action")
        try:
            obs, reward, terminated, truncated, info = env.step(action)
        except Exception as err:  # noqa: BLE001
            _raised_here_naming(err, ("action",))
            event("action refused")
            continue
        event("step taken")
        assert env.observation_space.contains(obs) and np.isfinite(obs).all()
        assert math.isfinite(reward) and math.isfinite(info["cost"])
        if terminated or truncated:
            break
