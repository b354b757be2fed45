"""Property: whatever a user passes, the env and ``limenv simulate`` work, or refuse it with
a ValueError/TypeError that names the argument; never a linear-algebra or compiler error.

Drawn over every contact with the vehicle randomisation on (and values inside and outside
the accepted ranges); one car, 8 modes and a few steps keep each example cheap.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from numba.core.errors import NumbaError

gym = pytest.importorskip("gymnasium")

import limenv  # noqa: E402, F401  (registers LimBridge-v0)
from limenv.cli import main  # noqa: E402

CHEAP = settings(max_examples=25, deadline=None, database=None, derandomize=True,
                 suppress_health_check=[HealthCheck.too_slow,
                                        HealthCheck.function_scoped_fixture])
CONTACTS = ("rigid", "hertz", "creep", "linear")


def _fraction(lo=-0.2, hi=1.2):
    return st.floats(lo, hi, allow_nan=False)


env_kwargs = st.fixed_dictionaries(
    {"contact": st.sampled_from(CONTACTS), "n_cars": st.just(1),
     "n_modes": st.sampled_from((8, 8, 8, 0, 300))},
    optional={
        "payload_range": st.tuples(_fraction(), _fraction()),
        "stiffness_tolerance": _fraction(-0.1, 0.7),
        "damping_tolerance": _fraction(-0.1, 0.7),
        "speed_kmh": st.one_of(st.floats(-10.0, 420.0, allow_nan=False),
                               st.tuples(st.floats(20.0, 150.0), st.floats(20.0, 150.0))),
        "load": st.sampled_from(("AW0", "AW2", ("AW0", "AW2"), "AW9")),
        "control": st.sampled_from(("suspension", "motor", "both", "brakes")),
        "observation": st.sampled_from(("sensors", "full")),
        "acc_noise_density": st.sampled_from((0.0, 1e-3, -1.0)),
        "sensor_delay": st.integers(-1, 3),
        "ctrl_dt": st.sampled_from((0.01, 0.005, 0.0105, 0.0)),
    })


def _names_an_argument(exc: BaseException, names) -> bool:
    text = str(exc)
    return any(name in text for name in names)


@CHEAP
@given(kw=env_kwargs, seed=st.integers(0, 2**31 - 1), steps=st.integers(1, 4))
# a payload whose creep car's singular static stiffness once failed to factorise
@example(kw={"contact": "creep", "n_cars": 1, "n_modes": 8, "payload_range": (0.36, 0.36)},
         seed=0, steps=1)
def test_env_works_or_names_the_argument(kw, seed, steps):
    try:
        env = gym.make("LimBridge-v0", **kw)
    except (ValueError, TypeError) as exc:
        assert not isinstance(exc, (np.linalg.LinAlgError, NumbaError)), exc
        assert _names_an_argument(exc, kw), f"{type(exc).__name__}: {exc}"
        return
    try:
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for _ in range(steps):
            action = rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32)
            _, reward, terminated, truncated, _ = env.step(action)
            assert np.isfinite(reward)
            if terminated or truncated:
                break
    finally:
        env.close()


# `limenv simulate` options and the scenario fields their messages name
FIELDS = {"--speed": "speed_kmh", "--load": "load", "--modes": "n_modes", "--dt": "dt",
          "--contact": "contact", "--band": "band", "--short-wave": "short_wave",
          "--run-in": "run_in", "--run-out": "run_out", "--seed": "seed",
          "--history-rate": "history"}

simulate_options = st.fixed_dictionaries(
    {"--contact": st.sampled_from(CONTACTS),
     "--speed": st.sampled_from((250.0, 300.0, 250.0, 300.0, -10.0, 0.0, 401.0)),
     "--run-in": st.sampled_from((5.0, 5.0, 20.0, -5.0)),
     "--run-out": st.sampled_from((1.0, 1.0, -1.0))},
    optional={
        "--load": st.sampled_from(("AW0", "AW2")),
        "--modes": st.sampled_from((8, 0, 2, 300)),
        "--dt": st.sampled_from((1e-3, 2e-3, 0.0, -1e-3, 0.5)),
        "--band": st.sampled_from(((1.0, 80.0), (0.1, 80.0), (80.0, 1.0), (0.0, 5.0))),
        "--short-wave": st.sampled_from(("none", "sato", "nope")),
        "--seed": st.integers(-3, 5),
    })


def _argv(options: dict) -> list[str]:
    argv = ["simulate", "--cars", "1"]
    if "--modes" not in options:
        argv += ["--modes", "8"]
    for flag, value in options.items():
        argv += [flag, *map(str, value)] if isinstance(value, tuple) else [flag, str(value)]
    return argv + ["--json"]


@CHEAP
@given(options=simulate_options)
def test_simulate_works_or_names_the_option(options, capsys_cheap):
    parser_refused = False
    try:
        code = main(_argv(options))
    except SystemExit as exc:  # argparse refused a choice: usage, then the error line
        code, parser_refused = exc.code, True
    out, err = capsys_cheap()
    assert code in (0, 2, 3), (code, err)
    if code == 2:
        names = [*options, *(FIELDS[f] for f in options if f in FIELDS), "n_cars"]
        line = err.splitlines()[-1]
        assert parser_refused or err.count("\n") == 1, err
        assert any(n in line for n in names), err
        assert "Singular matrix" not in err and "Traceback" not in err
    else:
        assert out.startswith("{")


@pytest.fixture
def capsys_cheap(capsys):
    """capsys.readouterr as a function (hypothesis runs many examples in one test call)."""
    def read():
        captured = capsys.readouterr()
        return captured.out, captured.err
    return read
