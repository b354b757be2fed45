"""Bridge files: the paper's file is the default bridge, files round-trip, bad files get
one line naming the field and the line, and every entry point takes a file."""

from __future__ import annotations

import argparse
import json
from dataclasses import fields, replace

import numpy as np
import pytest

from limenv.bridge import BridgeConfig, build_bridge
from limenv.bridge.files import (
    PAPER_BRIDGE_FILE,
    BridgeFileError,
    bridge_yaml,
    load_bridge,
    parse_bridge,
)
from limenv.cli import main
from limenv.sim import Scenario

PAPER = PAPER_BRIDGE_FILE.read_text()


def line_of(text: str, needle: str) -> int:
    """1-based number of the only line of ``text`` holding ``needle``."""
    hits = [i + 1 for i, line in enumerate(text.splitlines()) if needle in line]
    assert len(hits) == 1, (needle, hits)
    return hits[0]


def edited(old: str, new: str, text: str = PAPER) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


def test_paper_file_is_the_default_bridge_config_and_model():
    cfg = load_bridge(PAPER_BRIDGE_FILE)
    assert cfg == BridgeConfig()
    assert load_bridge("paper") == BridgeConfig()
    native = build_bridge(BridgeConfig())
    loaded = build_bridge.__wrapped__(cfg)  # a build of its own, not the cached object
    assert loaded is not native
    for f in fields(native):
        a, b = getattr(native, f.name), getattr(loaded, f.name)
        if isinstance(a, np.ndarray):
            assert np.array_equal(a, b), f.name
    assert np.array_equal(native.track_table.coef, loaded.track_table.coef)


@pytest.mark.parametrize("cfg", [
    BridgeConfig(),
    BridgeConfig(n_spans=5, span_length=31.25, damping_model="rayleigh", damping_ratio=0.035,
                 rayleigh_upper_hz=30.0, n_modes=25, girder_elastic_modulus=3.1e10),
    BridgeConfig(n_spans=2, calibrate=False, secondary_load=0.0, track_eccentricity=0.0,
                 target_vertical_hz=2.5, elements_per_span=7),
    BridgeConfig(n_spans=1, section=replace(BridgeConfig().section, height=2.1,
                                            top_haunch_width=0.0)),
])
def test_written_file_reads_back_the_same_config(cfg):
    assert parse_bridge(bridge_yaml(cfg)) == cfg


def test_exponents_without_point_or_sign_are_numbers():
    # PyYAML reads 3.45e10 as a string (YAML 1.1); bridge files accept it as the number
    text = edited("elastic_modulus: 3.45e+10", "elastic_modulus: 3.45e10")
    assert parse_bridge(text).girder_elastic_modulus == 3.45e10
    quoted = edited("elastic_modulus: 3.45e+10", "elastic_modulus: '3.45e10'")
    with pytest.raises(BridgeFileError, match="girder.elastic_modulus must be a number"):
        parse_bridge(quoted)


SPANS = "  - {length: 29.9, section: box}\n  - {length: 29.9, section: box}\n"
# (edit old -> new, the text of the offending line, the message after 'bridge.yaml:LINE: ')
BAD = [
    ("  - {length: 29.9, section: box}  # m, support to support\n" + SPANS,
     SPANS + "  - {length: abc, section: box}\n", "length: abc",
     "spans[2].length must be a number in (0, 200] m, got 'abc'"),
    ("  ratio: 0.02\n", "  ratio: 0.02\n  ratoi: 0.03\n", "ratoi",
     "damping: unknown key 'ratoi'; known keys: model, ratio, rayleigh_upper_hz"),
    ("name: paper\n", "name: paper\nmodel: fast\n", "model: fast",
     "unknown key 'model'; known keys:"),
    ("modes: 40 ", "modes: forty ", "modes: forty",
     "modes must be an integer in [1, 100000], got 'forty'"),
    ("modes: 40 ", "modes: 12.5 ", "modes: 12.5", "modes must be an integer"),
    ("  enabled: true\n", "  enabled: 1\n", "enabled: 1",
     "calibration.enabled must be true or false, got 1"),
    ("  model: modal ", "  model: viscous ", "model: viscous",
     "damping.model must be one of modal, rayleigh, got 'viscous'"),
    ("  ratio: 0.02\n", "  ratio: 1.5\n", "ratio: 1.5",
     "damping.ratio must be a number in [0, 1), got 1.5"),
    ("    height: 1.7 ", "    height: -1.7 ", "height: -1.7",
     "sections.box.height must be a number in (0, 20] m, got -1.7"),
    ("modes: 40 ", "modes: 4000 ", "modes: 4000",
     "modes must be an integer from the number of the deck's first vertical mode"),
    ("web_top_spacing: 5.4 ", "web_top_spacing: 9.5 ", "web_top_spacing: 9.5",
     "sections.box.web_top_spacing must be in (0.0, 9.3), got 9.5"),
    ("    depth: 2.0  ", "    depth: 0  ", "depth: 0 ",
     "pier_sections.rc.depth must be a number in (0, 50] m"),
    # a missing field: the line of the mapping that lacks it
    ("    top_thickness: 0.26           # m\n", "", "  box:",
     "sections.box.top_thickness is missing"),
    ("  - {length: 29.9, section: box}  # m, support to support\n",
     "  - {section: box}\n", "  - {section: box}", "spans[0].length is missing"),
    ("  - {height: 10.0, section: rc, elements: 4}   # m, base to bearing level\n",
     "  - {height: 10.0, section: concrete}\n", "section: concrete",
     "piers[0].section must name an entry of pier_sections (rc), got 'concrete'"),
    ("format: limenv-bridge 1", "format: limenv-bridge 2", "format:", "format must be"),
    ("  - {height: 10.0, section: rc, elements: 4}   # m, base to bearing level\n", "",
     "piers:", "piers must list 2 piers (one per intermediate support of 3 spans), got 1"),
    ("spans:                            # from the first abutment, in order\n"
     "  - {length: 29.9, section: box}  # m, support to support\n" + SPANS, "spans: 3\n",
     "spans: 3", "spans must be a non-empty list, got 3"),
    ("track:\n  eccentricity: 2.05              # m, track centre line at y = +e from the "
     "girder axis\n  rail_height: 1.125              # m, rail head above the girder shear "
     "centre\n", "track: [2.05, 1.125]\n", "track: [2.05",
     "track must be a mapping of keys, got a list"),
    ("modes: 40 ", "modes: {count: 40} ", "modes: {count",
     "modes must be an integer in [1, 100000], got a mapping"),
    ("bearings: fixed_sliding", "bearings: elastomeric", "bearings:",
     "bearings must be one of fixed_sliding, got 'elastomeric'"),
]


@pytest.mark.parametrize(("old", "new", "where", "message"), BAD,
                         ids=[b[3].split(" ")[0] + str(i) for i, b in enumerate(BAD)])
def test_bad_file_gets_one_line_naming_field_and_line(tmp_path, old, new, where, message):
    text = edited(old, new)
    path = tmp_path / "bridge.yaml"
    path.write_text(text)
    with pytest.raises(BridgeFileError) as info:
        load_bridge(path)
    text_line = line_of(text, where)
    out = str(info.value)
    assert "\n" not in out
    assert out.startswith(f"bridge.yaml:{text_line}: {message}"), out


@pytest.mark.parametrize(("old", "new", "where", "message"), [
    ("  - {length: 29.9, section: box}\n  - {length: 29.9, section: box}\n\n",
     "  - {length: 29.9, section: box}\n  - {length: 25.0, section: box}\n\n",
     "length: 25.0", "spans[2].length 25.0 differs from spans[0].length 29.9: the frame "
                     "model builds equal spans"),
    ("  continuity: simply_supported ", "  continuity: continuous ", "continuity:",
     "girder.continuity 'continuous' is not built"),
    ("  - {height: 10.0, section: rc, elements: 4}\n",
     "  - {height: 12.5, section: rc, elements: 4}\n", "height: 12.5",
     "piers[1].height 12.5 differs from piers[0].height 10.0: the frame model builds equal "
     "piers"),
])
def test_what_the_frame_model_cannot_build_is_refused_saying_so(old, new, where, message):
    text = edited(old, new)
    with pytest.raises(BridgeFileError) as info:
        parse_bridge(text, "b.yaml")
    assert str(info.value).startswith(f"b.yaml:{line_of(text, where)}: {message}"), info.value


def test_invalid_yaml_and_empty_file_are_one_line():
    with pytest.raises(BridgeFileError, match=r"^b.yaml:3: not valid YAML"):
        parse_bridge("format: limenv-bridge 1\nspans:\n\t- {length: 29.9}\nname: x\n", "b.yaml")
    with pytest.raises(BridgeFileError, match=r"^b.yaml:1: the file is empty"):
        parse_bridge("", "b.yaml")


TWO_SPANS = edited("  - {height: 10.0, section: rc, elements: 4}\n", "",
                   edited("  - {length: 29.9, section: box}\n  - {length: 29.9, section: box}"
                          "\n\n", "  - {length: 29.9, section: box}\n\n"))
TWO_SPANS = edited("modes: 40 ", "modes: 12 ", TWO_SPANS)


@pytest.fixture
def two_spans(tmp_path):
    path = tmp_path / "two.yaml"
    path.write_text(TWO_SPANS)
    return path


def test_scenario_env_and_cli_take_a_bridge_file(two_spans, capsys):
    expected = BridgeConfig(n_spans=2, n_modes=12)
    assert load_bridge(two_spans) == expected
    assert Scenario(bridge=str(two_spans)).bridge == expected
    assert Scenario(bridge=two_spans).bridge == expected

    from limenv.env.config import EnvConfig

    assert EnvConfig.from_kwargs({"bridge": str(two_spans)}).scenario.bridge == expected
    assert EnvConfig.from_kwargs({"bridge": str(two_spans), "n_modes": 8}).scenario.bridge == \
        replace(expected, n_modes=8)

    from limenv.cli.simulate import register, scenario_of

    sub = argparse.ArgumentParser().add_subparsers()
    register(sub)
    parser = sub.choices["simulate"]
    args = parser.parse_args(["--bridge", str(two_spans), "damping_ratio=0.03"])
    assert scenario_of(args).bridge == replace(expected, damping_ratio=0.03)
    args = parser.parse_args(["--bridge", str(two_spans)])
    assert scenario_of(args).bridge == expected

    assert main(["bridge", "--bridge", str(two_spans), "--json", "--modes", "3"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n_spans"] == 2 and out["n_modes"] == 12 and len(out["modes"]) == 3


def test_bad_bridge_file_is_one_line_in_the_cli_and_the_env(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    text = edited("  ratio: 0.02\n", "  ratio: high\n")
    path.write_text(text)
    assert main(["bridge", "--bridge", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert f"bad.yaml:{line_of(text, 'ratio: high')}: damping.ratio must be a number" in err[0]
    from limenv.env.config import EnvConfig

    with pytest.raises(ValueError, match=r"^bad.yaml:\d+: damping.ratio"):
        EnvConfig.from_kwargs({"bridge": str(path)})
    with pytest.raises(ValueError, match="bridge: cannot read bridge file"):
        Scenario(bridge=str(tmp_path / "missing.yaml"))
    with pytest.raises(TypeError, match="bridge must be a BridgeConfig, a ModalBridge or the"):
        Scenario(bridge=3)


def test_sweep_takes_bridge_files_as_a_parameter(two_spans, tmp_path):
    from limenv.sweep import parse_sweep

    spec = parse_sweep({"seeds": [1], "parameters": {"bridge": ["paper", str(two_spans)]},
                        "fixed": {"damping_ratio": 0.03}})
    bridges = [t.scenario.bridge for t in spec.tasks()]
    assert bridges == [BridgeConfig(damping_ratio=0.03),
                       BridgeConfig(n_spans=2, n_modes=12, damping_ratio=0.03)]
    rows = [t.base_row() for t in spec.tasks()]
    assert [r["bridge"] for r in rows] == ["paper", str(two_spans)]
    assert [r["n_spans"] for r in rows] == [3, 2]
    bad = tmp_path / "bad.yaml"
    bad.write_text(edited("modes: 40 ", "modes: 0 "))
    with pytest.raises(ValueError, match=r"bad.yaml:\d+: modes must be an integer"):
        parse_sweep({"seeds": [1], "parameters": {"bridge": [str(two_spans), str(bad)]}})


def test_gym_make_takes_a_bridge_file(two_spans):
    import gymnasium as gym

    import limenv  # noqa: F401  (registers LimBridge-v0)

    env = gym.make("LimBridge-v0", bridge=str(two_spans))
    try:
        env.reset(seed=0)
        assert env.unwrapped.config.scenario.bridge == BridgeConfig(n_spans=2, n_modes=12)
        assert env.unwrapped._engine.sim.bridge.length == pytest.approx(2 * 29.9)
    finally:
        env.close()
