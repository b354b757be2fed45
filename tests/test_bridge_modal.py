"""Imported modes (``limenv.bridge.modal``): the native bridge exported at its girder
nodes and imported again gives the native model and the native passage; the mass
normalisation is checked; modes files (NPZ, CSV) reach every entry point."""

from __future__ import annotations

import argparse
import json
from dataclasses import replace

import numpy as np
import pytest

from limenv.bridge import (
    BridgeConfig,
    ModalBridge,
    build_bridge,
    load_modes,
    modal_bridge,
    uniform_beam_bridge,
    write_modes,
)
from limenv.bridge.modal_files import station_data
from limenv.bridge.model import _girder_beam
from limenv.bridge.section import box_girder_properties
from limenv.cli import main
from limenv.sim import Scenario, Simulator

CFG = BridgeConfig(n_modes=8)
SHORT = {"n_cars": 1, "run_in": 5.0, "run_out": 5.0}
SIGNALS = ("deck_disp", "deck_acc", "wheel_load", "carbody_acc")


def without_slopes(data: dict) -> dict:
    return {k: v for k, v in data.items() if k not in ("lateral_slope", "vertical_slope")}


def deck_mass(cfg: BridgeConfig) -> dict:
    """The girder's mass per length, polar inertia and mass offset of the frame model."""
    model = build_bridge(cfg)
    g = _girder_beam(cfg, box_girder_properties(cfg.section),
                     model.calibration["girder_elastic_modulus_Pa"])
    return {"mass_per_length": g.mass, "polar_inertia": g.polar_inertia,
            "mass_offset_z": g.mass_offset_z}


@pytest.fixture(scope="module")
def native():
    return build_bridge(CFG)


@pytest.fixture(scope="module")
def reference():
    return Simulator(Scenario(bridge=CFG, **SHORT)).run(seed=1)


def test_export_with_slopes_rebuilds_the_native_model(native):
    imported = modal_bridge(**station_data(native)).build()
    scale = np.abs(native.track_table.coef).max()
    assert np.abs(imported.track_table.coef - native.track_table.coef).max() < 1e-12 * scale
    assert np.abs(imported.midspan_shapes - native.midspan_shapes).max() < 1e-12 * scale
    # frequencies travel in Hz: omega / (2 pi) * 2 pi, to the last bit or two
    assert np.allclose(imported.omega, native.omega, rtol=4e-16, atol=0)
    assert np.allclose(imported.modal_damping, native.modal_damping, rtol=4e-16, atol=0)
    assert imported.mode_labels == native.mode_labels
    assert imported.track_table.element_length == native.track_table.element_length
    assert np.array_equal(imported.on_track_line, native.on_track_line)
    # modal coordinates are the free coordinates: unit mass, diagonal stiffness
    assert np.array_equal(imported.mass_matrix, np.eye(8))
    assert np.allclose(np.diag(imported.stiffness_matrix), native.omega**2, rtol=1e-15)


def test_imported_passage_matches_the_native_passage(reference):
    """With the nodal slopes the import is the native model up to round-off (1e-8 of each
    signal's peak after the passage's 5000 steps). Without them the slopes come from a
    not-a-knot spline through 11 stations per span: Hermite interpolation of a half sine
    with slopes off by O((pi h / L)^3) moves the deflections by at most about
    5/384 (pi h / L)^4 = 1.3e-4 of the peak (h = L/10); accelerations, the second time
    derivative of a shape sampled by the moving axles, by ten times that."""
    data = station_data(build_bridge(CFG))
    for kw, tol in ((data, {s: 1e-8 for s in SIGNALS}),
                    (without_slopes(data), {"deck_disp": 3e-4, "wheel_load": 3e-4,
                                            "deck_acc": 5e-3, "carbody_acc": 2e-3})):
        run = Simulator(Scenario(bridge=modal_bridge(**kw), **SHORT)).run(seed=1)
        for name in SIGNALS:
            a, b = reference.signals[name], run.signals[name]
            assert np.abs(a - b).max() <= tol[name] * np.abs(a).max(), name
        ref, got = reference.paper_maxima(), run.paper_maxima()
        for key, value in ref.items():
            assert got[key] == pytest.approx(value, rel=max(tol.values()), abs=1e-12), key


def test_deck_share_of_a_lone_beam_is_its_whole_modal_mass():
    # a simply supported beam is all deck: each mass-normalised mode puts exactly its unit
    # modal mass in it
    beam = uniform_beam_bridge(30.0, 2e11, 2e4, n_elem=12, n_modes=4)
    share = modal_bridge(**station_data(beam, mass_per_length=2e4)).deck_mass_share
    assert np.allclose(share, 1.0, rtol=1e-12)


def test_native_deck_shares_are_at_most_one_and_scaled_shapes_are_refused(native):
    data = station_data(native, **deck_mass(CFG))
    share = modal_bridge(**data).deck_mass_share
    assert np.all(share <= 1.0 + 1e-12)
    assert share[list(native.mode_labels).index("vertical")] > 0.99
    comps = ("lateral", "vertical", "twist", "lateral_slope", "vertical_slope")
    peak = np.max([np.abs(data[c]).max(axis=0) for c in ("lateral", "vertical")], axis=0)
    unit_peak = {**data, **{c: data[c] / peak for c in comps}}
    with pytest.raises(ValueError, match=r"mode 1 puts .* not mass-normalised"):
        modal_bridge(**unit_peak)
    tonnes = {**data, **{c: data[c] / np.sqrt(1000.0) for c in comps}}
    with pytest.raises(ValueError, match="no mode puts 0.5 of its unit modal mass"):
        modal_bridge(**tonnes)
    # the same shapes with their generalized masses give the native model back
    scale = np.linspace(2.0, 5.0, 8)
    given = {**data, **{c: data[c] * scale for c in comps}, "mass_normalised": False,
             "modal_mass": scale**2}
    rebuilt = modal_bridge(**given)
    assert np.allclose(rebuilt.shapes, modal_bridge(**data).shapes, rtol=1e-14, atol=0)
    assert np.allclose(rebuilt.deck_mass_share, share, rtol=1e-13)


def test_mass_normalisation_must_be_declared(native):
    data = station_data(native)
    with pytest.raises(ValueError, match="give modal_mass .* or declare mass_normalised"):
        modal_bridge(**{**data, "mass_normalised": False})
    with pytest.raises(ValueError, match="exactly one"):
        modal_bridge(**{**data, "modal_mass": np.ones(8)})
    with pytest.raises(ValueError, match="modal_mass must be > 0"):
        modal_bridge(**{**data, "mass_normalised": False, "modal_mass": -np.ones(8)})


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_modes_files_read_back_the_same_modes(native, tmp_path, suffix):
    data = without_slopes(station_data(native, **deck_mass(CFG), name="paper"))
    path = write_modes(tmp_path / f"paper{suffix}", data)
    loaded = load_modes(path)
    assert loaded == modal_bridge(**data)
    assert loaded.name == "paper"
    assert np.array_equal(loaded.deck_mass_share, modal_bridge(**data).deck_mass_share)


def test_station_layouts_the_table_cannot_hold_are_refused(native):
    data = station_data(native)
    x = data["x"].copy()
    x[3] += 0.1
    with pytest.raises(ValueError, match="uniformly spaced"):
        modal_bridge(**{**data, "x": x})
    with pytest.raises(ValueError, match="start at x = 0"):
        modal_bridge(**{**data, "x": data["x"] + 1.0})
    span = data["span"].copy()
    span[10] = 2  # the last station of span 1 moved to span 2
    with pytest.raises(ValueError, match="same number of stations"):
        modal_bridge(**{**data, "span": span})
    keep = np.arange(33) % 11 % 5 == 0  # 3 stations per span: supports and midspan
    short = without_slopes({k: (v[keep] if k in ("x", "span", "lateral", "vertical", "twist")
                                else v) for k, v in data.items()})
    with pytest.raises(ValueError, match="at least 4 stations"):
        modal_bridge(**short)
    with pytest.raises(ValueError, match="give both lateral_slope and vertical_slope"):
        modal_bridge(**{**data, "vertical_slope": None})
    with pytest.raises(ValueError, match="frequencies_hz must be positive, finite and ascending"):
        modal_bridge(**{**data, "frequencies_hz": data["frequencies_hz"][::-1]})
    with pytest.raises(ValueError, match=r"lateral must have shape \(33, 8\)"):
        modal_bridge(**{**data, "lateral": data["lateral"][:, :3]})


def test_modes_file_in_scenario_cli_env_and_sweep(native, tmp_path, capsys):
    path = write_modes(tmp_path / "imported.npz", station_data(native))
    s = Scenario(bridge=str(path))
    assert isinstance(s.bridge, ModalBridge) and s.bridge.n_modes == 8
    assert s.passage_distance() == Scenario(bridge=CFG).passage_distance()

    from limenv.env.config import EnvConfig

    env_bridge = EnvConfig.from_kwargs({"bridge": str(path), "n_modes": 5}).scenario.bridge
    assert env_bridge.n_modes == 5 and env_bridge.build().n_modes == 5
    assert main(["bridge", "--bridge", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [m["frequency_hz"] for m in out["modes"]] == pytest.approx(native.frequencies_hz)
    assert out["n_track_line_modes"] == int(native.on_track_line.sum())
    assert main(["bridge", "--bridge", str(path)]) == 0
    assert "imported modes" in capsys.readouterr().out

    from limenv.cli.simulate import register, scenario_of

    sub = argparse.ArgumentParser().add_subparsers()
    register(sub)
    args = sub.choices["simulate"].parse_args(["--bridge", str(path), "n_modes=5"])
    assert scenario_of(args).bridge == replace(s.bridge, n_modes=5)
    args = sub.choices["simulate"].parse_args(["--bridge", str(path), "damping_ratio=0.1"])
    with pytest.raises(ValueError, match="only n_modes .* may be replaced"):
        scenario_of(args)

    from limenv.sweep import parse_sweep

    spec = parse_sweep({"seeds": [1], "parameters": {"bridge": [str(path)]},
                        "fixed": {"n_modes": 6}})
    (task,) = spec.tasks()
    assert task.scenario.bridge.n_modes == 6
    assert task.base_row()["n_modes"] == 6
