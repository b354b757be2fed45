"""One configuration: every ``Scenario`` field reachable from the environment's keywords,
the ``limenv simulate`` options and the sweep keys (all made from the field specs); the
presets reproduce the defaults each entry point had before them; bad names are refused
with the accepted ones listed; history files record every field, the preset and the
version.

The oracle of reachability is ``Scenario(**SAMPLES)``: one value per field, each away from
every preset's, set through each entry point's names. ``SAMPLES`` must name every field,
so a new field fails here until each entry point reaches it.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import math
from fractions import Fraction

import gymnasium as gym
import numpy as np
import pytest

import limenv  # noqa: F401  (registers LimBridge-v0)
from limenv.bridge import BridgeConfig
from limenv.cli import build_parser
from limenv.cli._scenario import config_changes
from limenv.cli.simulate import scenario_of
from limenv.env.config import KEYWORDS, SAMPLED_FIELDS, SCENARIO_KEYWORDS, EnvConfig
from limenv.paper import PaperCase
from limenv.sim import BatchSimulator, Scenario
from limenv.sim.config import FIELD_SPECS, passage_steps
from limenv.sim.history import history_metadata, read_history, write_history
from limenv.sim.presets import (
    PAPER_CASE,
    PAPER_LITERAL,
    PRESET_NAMES,
    TRAINING_TASK,
    preset_scenario,
)
from limenv.sim.simulator import SHARED_FIELDS
from limenv.sweep.spec import CONFIG_FIELDS, PARAMETER_KEYS, SCENARIO_FIELDS, parse_sweep
from limenv.vehicle import VehicleConfig
from limenv.vehicle.contact import HertzContact
from limenv.vehicle.guidance import CreepContact

# one value per field, valid together and unlike the default presets' (of the solver and the
# environment)
SAMPLES = {
    "speed_kmh": 55.0, "load": "AW0", "n_cars": 2, "irregularity": "fra6",
    "band": (0.5, 60.0), "short_wave": "sato_rough", "contact_patch_length": 0.02,
    "run_in": 30.0, "run_out": 10.0, "taper": 5.0, "dt": 5e-4, "actuator_tau": 0.02,
    "lim_tol": 1e-6, "plate_follows_track": False, "tilt_gravity": False,
    "contact": "hertz",
    "hertz": HertzContact(wheel_radius=0.4), "creep": CreepContact(friction=0.2),
    "bridge": BridgeConfig(n_modes=12), "vehicle": VehicleConfig(car_body_mass=30000.0),
    "curve_radius": -250.0, "cant": 40.0, "transition": 20.0, "curved_girder": False,
}
TARGET = Scenario(**SAMPLES)
# the alignment replaces the one curve's fields: sampled on its own
ALIGNMENT_CSV = "station_m,curvature_1_per_m,cant_m\n-500,0,0\n0,0.004,0.08\n900,0.004,0.08\n"


def _changed(config) -> dict:
    """The fields of a config that differ from its class's defaults."""
    default = type(config)()
    return {f.name: getattr(config, f.name) for f in dataclasses.fields(config)
            if getattr(config, f.name) != getattr(default, f.name)}


def test_the_samples_name_every_field_away_from_the_default_presets():
    assert (set(SAMPLES) | {"alignment"} == {f.name for f in dataclasses.fields(Scenario)}
            == set(FIELD_SPECS))
    for name, value in SAMPLES.items():
        assert value not in (getattr(PAPER_LITERAL, name), getattr(TRAINING_TASK, name)), name


def test_the_alignment_is_reachable_from_the_keywords_and_options(tmp_path):
    path = tmp_path / "alignment.csv"
    path.write_text(ALIGNMENT_CSV)
    target = Scenario(alignment=str(path))
    assert target.alignment is not None and target.alignment != PAPER_LITERAL.alignment
    for preset in PRESET_NAMES:
        kwargs = {"alignment": str(path), "preset": preset, "curve_radius": float("inf"),
                  "cant": 0.0, "transition": 0.0}
        assert EnvConfig.from_kwargs(kwargs).scenario.alignment == target.alignment
        args = build_parser().parse_args(["simulate", "--alignment", str(path), "--preset",
                                          preset, "--curve-radius", "inf", "--cant", "0",
                                          "--transition", "0"])
        assert scenario_of(args).alignment == target.alignment


def test_every_field_is_reachable_from_the_environment_keywords():
    assert set(SCENARIO_KEYWORDS.values()) | set(SAMPLED_FIELDS) == set(SAMPLES) | {"alignment"}
    assert set(SCENARIO_KEYWORDS) <= set(KEYWORDS) and set(SAMPLED_FIELDS) <= set(KEYWORDS)
    keyword = {name: key for key, name in SCENARIO_KEYWORDS.items()}
    kwargs = {keyword.get(name, name): value for name, value in SAMPLES.items()}
    assert {"sim_dt", "lim_tol", "plate_follows_track"} <= set(kwargs)  # names kept
    for preset in PRESET_NAMES:
        assert EnvConfig.from_kwargs({**kwargs, "preset": preset}).scenario == TARGET


def test_every_field_is_reachable_from_the_simulate_options():
    argv = ["simulate"]
    for name, value in SAMPLES.items():
        flag = FIELD_SPECS[name].cli_flag
        kind = FIELD_SPECS[name].kind
        if kind == "flag":
            argv.append(flag if value else "--no-" + flag[2:])
        elif kind == "band":
            argv += [flag, *map(repr, value)]
        elif kind == "config":
            argv += [flag, *(f"{k}={v!r}" for k, v in _changed(value).items())]
        else:
            argv += [flag, str(value)]
    for preset in PRESET_NAMES:
        assert scenario_of(build_parser().parse_args([*argv, "--preset", preset])) == TARGET
    assert "--lim-tol" in argv and "--no-plate-follows-track" in argv


def test_every_field_is_reachable_from_the_sweep_keys():
    config_names = {name for name, _sub in CONFIG_FIELDS.values()}
    assert set(SCENARIO_FIELDS.values()) | config_names == set(SAMPLES) | {"alignment"}
    assert {"lim_tol", "plate_follows_track", "n_modes", "hertz.wheel_radius",
            "creep.friction", "vehicle.car_body_mass"} <= set(PARAMETER_KEYS)
    inverse = {name: key for key, name in SCENARIO_FIELDS.items()}
    params = {}
    for name, value in SAMPLES.items():
        if FIELD_SPECS[name].kind == "config":
            prefix = FIELD_SPECS[name].sweep_key
            params.update({f"{prefix}{k}": [v] for k, v in _changed(value).items()})
        else:
            params[inverse[name]] = [list(value) if isinstance(value, tuple) else value]
    for preset in PRESET_NAMES:
        spec = parse_sweep({"seeds": [1], "preset": preset, "parameters": params})
        task, = spec.tasks()
        assert task.scenario == TARGET and task.params["preset"] == preset


def test_shared_fields_are_the_specs_and_the_lim():
    """The fields a batch's compiled arrays depend on (the list the solver had by hand)."""
    assert set(SHARED_FIELDS) == {"bridge", "n_cars", "dt", "run_in", "run_out", "taper",
                                  "lim", "actuator_tau", "lim_tol", "plate_follows_track",
                                  "tilt_gravity", "contact", "hertz", "creep",
                                  "curve_radius", "cant", "transition", "alignment",
                                  "curved_girder"}


# -- presets: the defaults the entry points had before them (literal, from their code) ----

def test_the_presets_are_the_previous_defaults_of_the_entry_points():
    assert PAPER_LITERAL == Scenario() and (PAPER_LITERAL.contact, PAPER_LITERAL.actuator_tau) \
        == ("rigid", 0.0)
    assert TRAINING_TASK == Scenario(actuator_tau=0.01, contact="creep")
    assert PAPER_CASE == Scenario(actuator_tau=0.01, contact="hertz", band=(0.1, 80.0),
                                  short_wave="sato")
    # the environment: Scenario(actuator_tau=0.01, contact='creep') unless a preset is named
    assert EnvConfig().scenario == EnvConfig.from_kwargs({}).scenario == TRAINING_TASK
    assert EnvConfig().preset == "training_task"
    # limenv simulate: Scenario() with --speed 70 --load AW2 --cars 4 --modes 40 --dt 0.001
    args = build_parser().parse_args(["simulate"])
    assert args.preset == "paper_literal" and scenario_of(args) == Scenario(
        speed_kmh=70.0, load="AW2", n_cars=4, dt=1e-3, contact="rigid", short_wave="none",
        bridge=BridgeConfig(n_modes=40))
    # limenv paper: the env passage with band 0.1-80 m, Sato's short waves, hertz contact
    case = PaperCase()
    assert (case.band, case.short_wave, case.contact) == ((0.1, 80.0), "sato", "hertz")
    before = dataclasses.replace(Scenario(actuator_tau=0.01, contact="creep"), speed_kmh=70.0,
                                 band=(0.1, 80.0), short_wave="sato", contact="hertz")
    cfg = EnvConfig.from_kwargs({"preset": "paper_case", "speed_kmh": 70.0, "load": "AW2",
                                 "irregularity": case.irregularity, "band": case.band,
                                 "short_wave": case.short_wave, "contact": case.contact})
    assert cfg.scenario == before
    assert preset_scenario("paper_case", speed_kmh=70.0) == before


def test_every_entry_point_names_its_preset_and_contact():
    env = gym.make("LimBridge-v0", preset="paper_case", n_cars=1,
                   bridge=BridgeConfig(n_modes=8))
    assert (env.unwrapped.preset, env.unwrapped.contact) == ("paper_case", "hertz")
    assert "preset" in type(env.unwrapped).__init__.__doc__
    env.close()
    assert EnvConfig(preset="paper_literal").scenario == PAPER_LITERAL
    kw = EnvConfig(preset="paper_case").keyword_arguments()
    assert kw["preset"] == "paper_case" and EnvConfig.from_kwargs(kw) == EnvConfig(
        preset="paper_case")


# -- bad names ------------------------------------------------------------------------------

def test_a_bad_keyword_names_it_and_lists_the_accepted_ones():
    with pytest.raises(ValueError, match="unknown keyword argument 'lim_tool'") as err:
        EnvConfig.from_kwargs({"lim_tool": 1e-6})
    for name in ("preset", "lim_tol", "plate_follows_track", "sim_dt", "contact"):
        assert name in str(err.value)
    with pytest.raises(ValueError, match=r"^preset must be one of 'paper_literal', "
                                         r"'paper_case', 'training_task', "
                                         r"'paper_case_curved'; got 'paper'"):
        EnvConfig.from_kwargs({"preset": "paper"})
    with pytest.raises(ValueError, match=r"preset must be one of .*; got 'paper'"):
        parse_sweep({"seeds": [1], "preset": "paper", "parameters": {"speed_kmh": [70.0]}})
    with pytest.raises(ValueError, match=r"unknown key 'hertz.radius'; known keys: .*"
                                         r"hertz.wheel_radius"):
        parse_sweep({"seeds": [1], "parameters": {"hertz.radius": [0.4]}})
    with pytest.raises(ValueError, match=r"^--hertz takes KEY=VALUE with KEY one of .*"
                                         r"wheel_radius.*; got 'radius=0.4'"):
        config_changes("hertz", ["radius=0.4"])
    with pytest.raises(ValueError, match=r"^--hertz wheel_radius= must be a number"):
        config_changes("hertz", ["wheel_radius=big"])
    with pytest.raises(SystemExit):
        build_parser().parse_args(["simulate", "--preset", "paper"])


# -- one passage length -----------------------------------------------------------------------

@pytest.mark.parametrize("fields", [{}, {"n_cars": 1, "speed_kmh": 37.3},
                                    {"run_in": 13.7, "run_out": 3.3, "speed_kmh": 91.1},
                                    {"dt": 7e-4, "speed_kmh": 123.4, "n_cars": 7}])
def test_one_passage_length(fields):
    """Scenario, solver and environment count the same steps, those of exact arithmetic:
    the first step at which the front axle has travelled run-in, the bridge, the train's
    axle span and the run-out."""
    s = Scenario(bridge=BridgeConfig(n_modes=8), **fields)
    veh, br = s.vehicle, s.bridge
    span = (Fraction(s.n_cars - 1) * Fraction(veh.length)
            + 2 * (Fraction(veh.bogie_half_spacing) + Fraction(veh.wheelbase_half)))
    distance = (Fraction(s.run_in) + br.n_spans * Fraction(br.span_length) + span
                + Fraction(s.run_out))
    exact = distance / (Fraction(s.speed) * Fraction(s.dt))
    assert abs(exact - round(exact)) > 1e-6  # not a tie the 1e-9 slack decides
    expected = math.ceil(exact)
    batch = BatchSimulator([s])
    assert s.n_steps() == batch.n_steps(0) == expected
    assert passage_steps(s.passage_distance(), s.speed, s.dt) == expected
    assert float(batch.train_axle_span) == s.axle_span()
    env = gym.make("LimBridge-v0", n_cars=s.n_cars, bridge=s.bridge, speed_kmh=s.speed_kmh,
                   sim_dt=s.dt, run_in=s.run_in, run_out=s.run_out, ctrl_dt=s.dt)
    assert env.unwrapped._engine.passage_steps(s.speed_kmh) == expected
    env.close()


# -- history metadata -------------------------------------------------------------------------

def _short_results(contact: str):
    s = preset_scenario("paper_literal", contact=contact, n_cars=1,
                        bridge=BridgeConfig(n_modes=8), speed_kmh=60.0)
    batch = BatchSimulator([s])
    batch.reset(0, np.random.default_rng(1))
    out, done = batch.step(5)
    return batch.results(out[0, :done[0]], 0)


def test_history_metadata_records_every_field_the_preset_and_the_version(tmp_path):
    metas = {}
    for contact in ("rigid", "hertz", "creep"):
        results = _short_results(contact)
        path = write_history(results, tmp_path / f"{contact}.parquet", seed=1,
                             preset="paper_literal")
        data, meta = read_history(path)
        assert np.array_equal(data["t [s]"], results.rows[:, 0])
        metas[contact] = meta
        fields = meta["scenario"]["fields"]
        s = results.scenario
        assert set(fields) == {f.name for f in dataclasses.fields(Scenario)}
        for f in dataclasses.fields(Scenario):
            value = getattr(s, f.name)
            if dataclasses.is_dataclass(value):
                assert fields[f.name] == _as_json(dataclasses.asdict(value)), f.name
            elif f.name != "irregularity":
                assert fields[f.name] == _as_json(value), f.name
        assert fields["irregularity"] == s.irregularity_label
        assert meta["scenario"]["units"]["speed_kmh"] == "km/h"
        assert meta["preset"] == "paper_literal"
        assert meta["limenv_version"] == importlib.metadata.version("limenv")
        assert meta["scenario"]["contact"] == contact
    # files of different contacts are told apart by their metadata alone
    assert len({m["scenario"]["fields"]["contact"] for m in metas.values()}) == 3
    # without a preset named, the one the scenario equals, if any
    assert history_metadata(_short_results("rigid"))["preset"] is None
    same = dataclasses.replace(_short_results("rigid"), scenario=PAPER_LITERAL)
    assert history_metadata(same)["preset"] == "paper_literal"


def _as_json(value):
    if isinstance(value, dict):
        return {k: _as_json(v) for k, v in value.items()}
    if isinstance(value, tuple | list):
        return [_as_json(v) for v in value]
    return value
