"""The creep contact's geometry tables on disk: a cached table is the computed one bit for
bit; other arguments miss; damaged entries are recomputed; the switch; an unwritable
folder; the env's start-up reads the entry."""

from __future__ import annotations

import dataclasses
import logging

import numpy as np
import pytest

from limenv.vehicle import geometry_cache as gc
from limenv.vehicle import wheel_profile
from limenv.vehicle.wheel_profile import RailProfile, WheelProfile, contact_geometry

ARGS = (WheelProfile(kind="worn_arc"), RailProfile(), 0.42, 0.7465, 0.012, 41)


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.setenv(gc.ENV_DIR, str(tmp_path))
    monkeypatch.delenv(gc.ENV_SWITCH, raising=False)
    return tmp_path / "contact"


def _same(a, b):
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()
            assert y.flags.c_contiguous
        else:
            assert type(x) is type(y) and x == y


def _count_computations(monkeypatch):
    calls = []
    real = wheel_profile.contact_geometry

    def counted(*a, **k):
        calls.append(a)
        return real(*a, **k)

    monkeypatch.setattr(gc, "contact_geometry", counted)
    return calls


def test_cached_table_is_the_computed_one(folder, monkeypatch):
    fresh = contact_geometry(*ARGS)
    calls = _count_computations(monkeypatch)
    first = gc.cached_contact_geometry(*ARGS)
    assert len(calls) == 1 and len(list(folder.glob("*.npz"))) == 1
    again = gc.cached_contact_geometry(*ARGS)
    assert len(calls) == 1  # read from disk
    _same(fresh, first)
    _same(fresh, again)


def test_other_arguments_miss(folder, monkeypatch):
    calls = _count_computations(monkeypatch)
    gc.cached_contact_geometry(*ARGS)
    for changed in (WheelProfile(kind="worn_arc", arc_radius=0.45), RailProfile(crown_radius=0.31)):
        args = list(ARGS)
        args[0 if isinstance(changed, WheelProfile) else 1] = changed
        _same(contact_geometry(*args), gc.cached_contact_geometry(*args))
    assert len(calls) == 3 and len(list(folder.glob("*.npz"))) == 3


def test_damaged_or_foreign_entry_is_recomputed(folder, monkeypatch):
    fresh = contact_geometry(*ARGS)
    gc.cached_contact_geometry(*ARGS)
    (entry,) = folder.glob("*.npz")
    calls = _count_computations(monkeypatch)
    entry.write_bytes(entry.read_bytes()[:100])  # truncated
    _same(fresh, gc.cached_contact_geometry(*ARGS))
    np.savez(entry, key=np.array("another key"), **{"C:y": fresh.y})
    _same(fresh, gc.cached_contact_geometry(*ARGS))
    assert len(calls) == 2
    _same(fresh, gc.cached_contact_geometry(*ARGS))  # rewritten: read again
    assert len(calls) == 2


def test_code_change_misses(folder, monkeypatch):
    calls = _count_computations(monkeypatch)
    gc.cached_contact_geometry(*ARGS)
    monkeypatch.setattr(gc, "code_stamp", lambda: "another version of the code")
    gc.cached_contact_geometry(*ARGS)
    assert len(calls) == 2


@pytest.mark.parametrize("off", ["0", "off", "No", "false"])
def test_switch_off_computes_and_writes_nothing(folder, monkeypatch, off):
    monkeypatch.setenv(gc.ENV_SWITCH, off)
    calls = _count_computations(monkeypatch)
    gc.cached_contact_geometry(*ARGS)
    gc.cached_contact_geometry(*ARGS)
    assert len(calls) == 2 and not folder.exists()


def test_unwritable_folder_warns_once_and_computes(tmp_path, monkeypatch, caplog):
    blocker = tmp_path / "a-file"
    blocker.write_text("a file where the cache folder would be")
    monkeypatch.setenv(gc.ENV_DIR, str(blocker))
    monkeypatch.delenv(gc.ENV_SWITCH, raising=False)
    monkeypatch.setattr(gc, "_warned", set())
    with caplog.at_level(logging.WARNING, logger="limenv"):
        a = gc.cached_contact_geometry(*ARGS)
        b = gc.cached_contact_geometry(*ARGS)
    _same(contact_geometry(*ARGS), a)
    _same(a, b)
    warnings = [r.getMessage() for r in caplog.records if "cannot be written" in r.getMessage()]
    assert len(warnings) == 1 and str(blocker) in warnings[0] and gc.ENV_SWITCH in warnings[0]


def test_creep_car_reads_the_entry(folder, monkeypatch):
    from limenv.vehicle import guidance

    contact = guidance.CreepContact(table_points=41)
    guidance._geometry.cache_clear()
    first = contact.geometry(0.42)
    guidance._geometry.cache_clear()
    calls = _count_computations(monkeypatch)
    second = contact.geometry(0.42)
    guidance._geometry.cache_clear()
    assert not calls
    _same(first, second)
