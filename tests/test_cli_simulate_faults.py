"""``limenv simulate`` when things go wrong: a passage that stops on a physical failure keeps
its outputs up to the stop and exits with the documented status; a history path that cannot
be written is refused before the passage runs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from limenv.cli import build_parser, main
from limenv.sim import SimulationError, Simulator
from limenv.sim.history import read_history
from limenv.sim.kernel import STATUS_COLLISION, STATUS_CONTACT_NOT_CONVERGED
from limenv.sim.passage import scenario_from
from limenv.track import MeasuredProfile, write_profile_csv

EXIT_STOPPED = 3  # the status `limenv simulate --help` documents for a stopped passage


def bump_profile(path):
    """A 1 m high, 4 m long bump under both rails 20 m into the bridge: no car passes it."""
    x = np.arange(-100.0, 400.0, 0.25)
    z = np.where(np.abs(x - 20.0) < 2.0, 1.0, 0.0)
    zero = np.zeros_like(x)
    return write_profile_csv(path, MeasuredProfile(x, np.vstack([z, z, zero, zero])))


@pytest.mark.parametrize(("contact", "follows", "status", "text"), [
    # the plate follows the bump and a motor strikes it; over a flat plate the motor rises
    # with the bump and the creep wheels' contact iteration fails first
    ("rigid", True, STATUS_COLLISION, "motor struck the reaction plate"),
    ("creep", False, STATUS_CONTACT_NOT_CONVERGED,
     "wheel-rail contact iteration did not converge"),
])
def test_stopped_passage_reports_one_line_and_keeps_its_outputs(tmp_path, capsys, contact,
                                                                   follows, status, text):
    profile = bump_profile(tmp_path / "bump.csv")
    history = tmp_path / "stopped.parquet"
    plate = "--plate-follows-track" if follows else "--no-plate-follows-track"
    code = main(["simulate", "--profile", str(profile), "--cars", "1", "--modes", "8",
                 "--contact", contact, plate, "--history", str(history), "--json"])
    out, err = capsys.readouterr()
    assert code == EXIT_STOPPED
    assert err.count("\n") == 1 and text in err and "Traceback" not in err
    row = json.loads(out)
    assert row["solver_status"] == status and row["stopped"] == text
    # the partial history is the passage the Python API keeps in its exception, bit for bit
    with pytest.raises(SimulationError) as caught:
        Simulator(scenario_from(irregularity=str(profile), n_cars=1, n_modes=8,
                                contact=contact, plate_follows_track=follows)).run(seed=1)
    kept = caught.value.results
    data, _ = read_history(history)
    np.testing.assert_array_equal(data["t [s]"], kept.time)
    assert 0.0 < data["t [s]"][-1] < 10.0
    # the maxima are those of the history up to the stop
    vertical = [v for k, v in data.items() if k.startswith("deck_disp.") and ".vertical" in k]
    assert row["deck_vertical_displacement_mm"] == pytest.approx(
        1e3 * np.abs(np.vstack(vertical)).max(), rel=1e-12)


def test_exit_status_is_documented_in_the_help():
    sub = build_parser()._subparsers._group_actions[0].choices["simulate"]
    text = " ".join(sub.format_help().split())
    assert "exit status" in text and "3 the passage stopped on a physical failure" in text


@pytest.mark.parametrize("where", ["proc", "file as folder", "unknown suffix"])
def test_unwritable_history_is_refused_before_the_passage(tmp_path, capsys, monkeypatch,
                                                          where):
    def no_passage(*args, **kwargs):
        raise AssertionError("the passage ran before the history path was checked")

    monkeypatch.setattr("limenv.cli.simulate.run_passage", no_passage)
    (tmp_path / "a.csv").write_text("x\n")
    path = {"proc": "/proc/out.parquet", "file as folder": str(tmp_path / "a.csv" / "o.csv"),
            "unknown suffix": str(tmp_path / "out.txt")}[where]
    assert main(["simulate", "--cars", "1", "--modes", "8", "--history", path]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--history" in err
    if where == "unknown suffix":
        assert ".parquet or .csv" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv"]
