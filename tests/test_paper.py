"""The paper command runs through the environment and equals the passive solver."""

import json

import numpy as np
import pytest

from limenv.cli import main
from limenv.paper import PaperCase, env_passage, format_table, paper_distance, table
from limenv.sim import Scenario, Simulator
from limenv.sim.passage import PAPER_TABLE, summary_row


def test_env_passage_equals_simulator_to_the_last_bit():
    env_row, env_res = env_passage(80.0, "AW0", "fra6", 4, keep_rows=True)
    sim_res = Simulator(Scenario(speed_kmh=80.0, load="AW0", irregularity="fra6")).run(seed=4)
    assert (env_res.rows == sim_res.rows).all()
    assert env_row == summary_row(sim_res, 4, preset="training_task")  # gym.make's preset


def test_table_takes_the_maximum_over_speeds():
    rows = [dict({k: 1.0 for k in PAPER_TABLE}, load="AW2", speed_kmh=50.0),
            dict({k: 2.0 for k in PAPER_TABLE}, load="AW2", speed_kmh=70.0)]
    tab = table(rows)
    assert all(tab["AW2"][k] == 2.0 for k in PAPER_TABLE)
    assert tab["AW2"]["speed_of_max_deck_vertical_displacement_kmh"] == 70.0
    assert "offload_factor_filtered" not in tab["AW2"]  # rows without filtered indices
    for r, value in zip(rows, (3.0, 0.5), strict=True):
        r["offload_factor_filtered"] = value
    tab = table(rows)
    assert tab["AW2"]["offload_factor_filtered"] == 3.0
    line = next(x for x in format_table(tab).splitlines() if x.startswith("offload_factor"))
    assert line.split()[2:4] == ["2", "3"]  # raw, filtered


def test_table_reports_the_mean_and_range_of_the_per_seed_maxima():
    rows = [dict({k: float(m) for k in PAPER_TABLE}, load="AW0", speed_kmh=v, seed=seed)
            for seed, by_speed in ((1, {50.0: 1.0, 70.0: 4.0}), (2, {50.0: 3.0, 70.0: 2.0}),
                                   (3, {50.0: 0.5, 70.0: 8.0}))
            for v, m in by_speed.items()]
    tab = table(rows)["AW0"]
    # per-seed maxima 4, 3, 8: mean 5, range 3-8
    assert tab["n_seeds"] == 3
    assert all((tab[k], tab[k + "_min"], tab[k + "_max"]) == (5.0, 3.0, 8.0)
               for k in PAPER_TABLE)
    # seed means at 50 / 70 km/h: 1.5 / 4.67, so the deck displacement peaks at 70 km/h
    assert tab["speed_of_max_deck_vertical_displacement_kmh"] == 70.0
    line = next(x for x in format_table({"AW0": tab}).splitlines()
                if x.startswith("derailment_factor "))
    assert "5 (3-8)" in line


def test_paper_distance_is_zero_on_the_paper_values_and_grows_with_the_log_ratio():
    exact = {lo: {k: v[i] for k, v in PAPER_TABLE.items()} for i, lo in enumerate(("AW2", "AW0"))}
    assert paper_distance(exact) == 0.0
    doubled = {lo: {k: 2.0 * x for k, x in t.items()} for lo, t in exact.items()}
    assert paper_distance(doubled) == pytest.approx(np.log(2.0), rel=1e-12)
    doubled["AW2"]["deck_vertical_displacement_mm"] = 1e6  # gravity-driven: not counted
    assert paper_distance(doubled) == pytest.approx(np.log(2.0), rel=1e-12)


@pytest.mark.parametrize("kwargs, field", [
    ({"seeds": ()}, "seeds"), ({"seeds": (-1,)}, "seeds"),
    ({"speeds_kmh": ()}, "speeds_kmh"), ({"speeds_kmh": (-5.0,)}, "speeds_kmh"),
    ({"loads": ("AW9",)}, "loads"), ({"workers": 0}, "workers")])
def test_bad_case_fails_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        PaperCase(**kwargs)


@pytest.mark.parametrize("argv, word", [
    (["paper", "--speeds", "70", "50", "5"], "LAST"),
    (["paper", "--speeds", "50", "70", "0"], "STEP"),
    (["simulate", "--speed", "-3"], "speed_kmh"),
    (["simulate", "--run-in", "-1"], "run_in"),
    (["simulate", "--dt", "0"], "dt")])
def test_bad_scenarios_fail_before_any_work(argv, word, capsys):
    assert main(argv) == 2
    assert word in capsys.readouterr().err


@pytest.mark.slow
def test_paper_command_writes_its_files(tmp_path, capsys):
    out = tmp_path / "paper"
    assert main(["paper", "--speeds", "70", "70", "5", "--workers", "1", "--seeds", "1",
                 "--out", str(out), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    data = json.loads((out / "paper_table.json").read_text())
    assert data["simulated"] == printed["table"]
    assert (out / "paper_passages.csv").read_text().count("\n") == 3  # header + 2 loads
    for name in ("fig12_deck_displacement.png", "deck_midspan_history.png"):
        assert (out / name).stat().st_size > 1000


def test_a_passage_that_stops_before_the_bridge_is_reported_not_a_crash():
    # fra5, seed 1, under a flat plate: a motor strikes it before the train reaches the bridge
    row = env_passage(50.0, "AW2", "fra5", 1, plate_follows_track=False)
    assert row["stopped"] == "motor struck the reaction plate"
    assert np.isnan(row["carbody_vertical_acceleration_cms2"]) and np.isnan(row["offload_factor"])
    assert row["deck_vertical_displacement_mm"] == 0.0  # the bridge was never loaded
    ok = dict(row, stopped=None, seed=2, carbody_vertical_acceleration_cms2=20.0)
    tab = table([row, ok])["AW2"]
    assert tab["n_stopped"] == 1 and tab["carbody_vertical_acceleration_cms2"] == 20.0
    assert "1 of 2 passages stopped early" in format_table({"AW2": tab})
