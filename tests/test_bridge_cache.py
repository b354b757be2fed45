"""The bridge's disk cache: a cached model is the fresh one bit for bit; stale, partial,
corrupt, concurrent and unwritable cases; the one-thread BLAS block."""

from __future__ import annotations

import dataclasses
import logging
import multiprocessing
import os
import shutil

import numpy as np
import pytest

from limenv import _blas
from limenv.bridge import BridgeConfig, build_bridge
from limenv.bridge import cache as disk
from limenv.bridge import model as bridge_model

CFG = BridgeConfig(n_modes=8)


def _clear_memory_caches() -> None:
    from limenv.sim import simulator

    build_bridge.cache_clear()
    bridge_model._calibrate.cache_clear()
    simulator._bridge.cache_clear()


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    monkeypatch.setenv(disk.ENV_DIR, str(tmp_path))
    monkeypatch.delenv(disk.ENV_SWITCH, raising=False)
    _clear_memory_caches()
    yield tmp_path / "bridge"
    _clear_memory_caches()


def _fresh(monkeypatch, cfg=CFG):
    """The model built with the cache off (every eigenproblem solved)."""
    monkeypatch.setenv(disk.ENV_SWITCH, "0")
    _clear_memory_caches()
    model = build_bridge(cfg)
    monkeypatch.delenv(disk.ENV_SWITCH)
    _clear_memory_caches()
    return model


def _assert_same_model(a, b) -> None:
    """Every field equal; every array equal bit for bit, with the same dtype, shape,
    strides and write flag."""
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert np.array_equal(x, y, equal_nan=True), f.name
            assert (x.dtype, x.shape, x.strides, x.flags.writeable) == (
                y.dtype, y.shape, y.strides, y.flags.writeable), f.name
        elif f.name == "track_table":
            assert x.element_length == y.element_length
            assert np.array_equal(x.coef, y.coef) and x.coef.strides == y.coef.strides
        else:
            assert x == y, f.name


def _entries(folder):
    return sorted(p.name for p in folder.glob("*.npz"))


def test_cached_model_equals_fresh_bit_for_bit(cache_dir, monkeypatch):
    fresh = _fresh(monkeypatch)
    assert not cache_dir.exists()  # the cache off writes nothing
    written = build_bridge(CFG)  # computes and writes
    assert [n.split("-")[0] for n in _entries(cache_dir)] == ["calibration", "modes"]
    _clear_memory_caches()
    calls = []
    monkeypatch.setattr(bridge_model, "_solve_calibration",
                        lambda cfg: calls.append(cfg) or (_ for _ in ()).throw(AssertionError))
    monkeypatch.setattr(bridge_model, "_eigenpairs",
                        lambda *a: calls.append(a) or (_ for _ in ()).throw(AssertionError))
    loaded = build_bridge(CFG)  # reads both entries: no eigenproblem solved
    assert calls == []
    _assert_same_model(fresh, written)
    _assert_same_model(fresh, loaded)


def test_passage_rows_equal_with_and_without_cache(cache_dir, monkeypatch):
    from limenv.sim import Scenario, Simulator

    scenario = Scenario(n_cars=1, bridge=CFG, speed_kmh=80.0)

    def rows():
        _clear_memory_caches()
        sim = Simulator(scenario)
        sim.reset(seed=3)
        return sim.step(300).rows.copy()

    monkeypatch.setenv(disk.ENV_SWITCH, "off")
    uncached = rows()
    monkeypatch.delenv(disk.ENV_SWITCH)
    first = rows()  # writes the entries
    second = rows()  # reads them
    assert len(_entries(cache_dir)) == 2
    assert np.array_equal(uncached, first) and np.array_equal(uncached, second)


def test_other_config_and_other_code_miss(cache_dir, monkeypatch):
    build_bridge(CFG)
    assert len(_entries(cache_dir)) == 2
    # n_modes does not change the calibration: only a new modes entry
    build_bridge(dataclasses.replace(CFG, n_modes=9))
    names = _entries(cache_dir)
    assert sum(n.startswith("calibration") for n in names) == 1
    assert sum(n.startswith("modes") for n in names) == 2
    # a changed target frequency: new calibration and modes
    build_bridge(dataclasses.replace(CFG, target_vertical_hz=3.2))
    assert len(_entries(cache_dir)) == 5
    # a changed source (here: the code stamp) misses every entry
    _clear_memory_caches()
    monkeypatch.setattr(disk, "code_stamp", lambda: "another version of the code")
    build_bridge(CFG)
    assert len(_entries(cache_dir)) == 7


def test_code_stamp_follows_the_sources(tmp_path):
    here = os.path.dirname(disk.__file__)
    for name in disk._SOURCES:
        shutil.copy(os.path.join(here, name), tmp_path / name)
    assert disk.source_stamp(tmp_path) == disk.code_stamp()
    with open(tmp_path / "model.py", "a", encoding="utf-8") as f:
        f.write("\n# changed\n")
    assert disk.source_stamp(tmp_path) != disk.code_stamp()


@pytest.mark.parametrize("damage", ["garbage", "truncated", "other key", "empty"])
def test_damaged_entry_is_rebuilt(cache_dir, monkeypatch, damage):
    fresh = _fresh(monkeypatch)
    build_bridge(CFG)
    _clear_memory_caches()
    for path in cache_dir.glob("*.npz"):
        data = path.read_bytes()
        if damage == "garbage":
            path.write_bytes(b"not a cache entry" * 10)
        elif damage == "truncated":
            path.write_bytes(data[: len(data) // 2])
        elif damage == "empty":
            path.write_bytes(b"")
        else:  # a well-formed entry of another key under this name
            np.savez(path, key=np.array("0" * 64), **{"C:w2": np.zeros(8), "F:phi": np.eye(8),
                     "C:girder_elastic_modulus": np.array(1.0), "C:pier_width": np.array(1.0)})
    rebuilt = build_bridge(CFG)
    _assert_same_model(fresh, rebuilt)
    _clear_memory_caches()
    monkeypatch.setattr(bridge_model, "_eigenpairs", None)  # the rewritten entries are read
    monkeypatch.setattr(bridge_model, "_solve_calibration", None)
    _assert_same_model(fresh, build_bridge(CFG))


def _build_in_worker(args):
    folder, n_modes = args
    os.environ[disk.ENV_DIR] = folder
    model = build_bridge(BridgeConfig(n_modes=n_modes))
    return model.mode_shapes.tobytes(), model.calibration["girder_elastic_modulus_Pa"]


def test_concurrent_workers_share_the_cache(cache_dir, monkeypatch):
    fresh = _fresh(monkeypatch)
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(3) as pool:
        out = pool.map(_build_in_worker, [(str(cache_dir.parent), 8)] * 6)
    for shapes, modulus in out:
        assert shapes == fresh.mode_shapes.tobytes()
        assert modulus == fresh.calibration["girder_elastic_modulus_Pa"]
    assert len(_entries(cache_dir)) == 2
    assert not [p for p in cache_dir.iterdir() if p.suffix != ".npz"]  # no temporary left


def test_unwritable_folder_warns_once_and_builds(tmp_path, monkeypatch, caplog):
    blocker = tmp_path / "a-file"
    blocker.write_text("a file where the cache folder would be")
    monkeypatch.setenv(disk.ENV_DIR, str(blocker))
    monkeypatch.delenv(disk.ENV_SWITCH, raising=False)
    monkeypatch.setattr(disk, "_warned", set())
    fresh = _fresh(monkeypatch)
    monkeypatch.setenv(disk.ENV_DIR, str(blocker))
    with caplog.at_level(logging.WARNING, logger="limenv"):
        model = build_bridge(CFG)
    _clear_memory_caches()
    _assert_same_model(fresh, model)
    warnings = [r.getMessage() for r in caplog.records if "cannot be written" in r.getMessage()]
    assert len(warnings) == 1 and str(blocker) in warnings[0] and disk.ENV_SWITCH in warnings[0]


def test_cache_location(monkeypatch, tmp_path):
    monkeypatch.setenv(disk.ENV_DIR, str(tmp_path / "x"))
    assert disk.cache_dir() == tmp_path / "x" / "bridge"
    monkeypatch.delenv(disk.ENV_DIR)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert disk.cache_dir() == tmp_path / "xdg" / "limenv" / "bridge"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert disk.cache_dir() == tmp_path / "home" / ".cache" / "limenv" / "bridge"
    for off in ("0", "off", "No", "false"):
        monkeypatch.setenv(disk.ENV_SWITCH, off)
        assert not disk.enabled()
    monkeypatch.setenv(disk.ENV_SWITCH, "1")
    assert disk.enabled()


def test_single_threaded_blas_sets_and_restores_the_thread_count():
    setters = _blas._local_setters()
    assert setters, "no OpenBLAS library found in the process"
    before = [fn(2) for fn in setters]  # every library at 2 threads for the test
    try:
        with _blas.single_threaded_blas():
            inside = [fn(1) for fn in setters]  # returns the count in force
        after = [fn(2) for fn in setters]
    finally:
        for fn, n in zip(setters, before, strict=True):
            fn(n)
    assert inside == [1] * len(setters)
    assert after == [2] * len(setters)
