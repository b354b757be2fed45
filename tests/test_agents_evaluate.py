"""The evaluation table: its passive row reproduces ``limenv paper`` for the same
passages; percentages against passive."""

import pytest

from agents.evaluate import METRICS, format_table, run_passages, summarize
from limenv.paper import env_passage, table
from limenv.sim.config import DEFAULT_SPECTRUM
from limenv.sim.passage import PAPER_TABLE

SPEEDS = (85.0, 90.0)
SEED = 1  # the paper command's seed
LOAD = "AW0"


def test_passive_row_equals_the_paper_command_for_the_same_passages():
    rows = run_passages({"passive": ("classical", "passive")}, {"contact": "rigid"}, seeds=(SEED,),
                        speeds=SPEEDS, loads=(LOAD,), workers=1, progress=False)
    (passive,) = summarize(rows)
    paper = table([env_passage(v, LOAD, DEFAULT_SPECTRUM, SEED) for v in SPEEDS])[LOAD]
    for key in PAPER_TABLE:
        assert passive[key] == paper[key], key
    assert passive["actuator_force_rms_kN"] == 0.0
    assert passive["passages"] == len(SPEEDS)


def test_summary_aggregates_and_changes_against_passive():
    rows = []
    for name, scale in (("passive", 1.0), ("other", 0.5)):
        for k in range(2):
            row = {key: scale * (1.0 + k) for key, _, _ in METRICS}
            rows.append({**row, "controller": name, "load": "AW2"})
    passive, other = summarize(rows)
    assert passive["derailment_factor"] == 2.0  # a maximum over passages
    assert passive["carbody_vertical_rms_cms2"] == 1.5  # a mean over passages
    assert other["carbody_vertical_rms_cms2_pct"] == pytest.approx(-50.0)
    assert other["return_pct"] == pytest.approx(-50.0)
    text = format_table([passive, other])
    assert "(-50.0%)" in text and "Q/P max" in text


def test_json_summary_groups_training_seeds_and_gives_iqm_with_intervals():
    from agents.evaluate import JSON_METRICS, controller_group, json_summary
    from agents.stats import iqm

    assert controller_group("ppo_suspension_s3_20260101-120000") == "ppo_suspension"
    assert controller_group("ppo_suspension_s12") == "ppo_suspension"
    assert controller_group("skyhook") == "skyhook"
    rows = []
    value = 0.0
    for name in ("skyhook", "ppo_both_s0", "ppo_both_s1"):
        for seed in (1, 2, 3, 4):
            for load in ("AW0", "AW2"):
                for speed in (60.0, 80.0):
                    value += 1.0
                    rows.append({"controller": name, "seed": seed, "load": load,
                                 "speed_kmh": speed,
                                 **{col: value for col in JSON_METRICS.values()}})
    out = json_summary(rows, reps=200)["controllers"]
    assert set(out) == {"skyhook", "ppo_both"}
    ppo = out["ppo_both"]["return"]
    assert ppo["runs"] == 8 and ppo["cases"] == 4  # 2 training x 4 evaluation seeds
    values = [r["return"] for r in rows if r["controller"].startswith("ppo")]
    assert ppo["iqm"] == pytest.approx(iqm(values))
    assert ppo["ci95"][0] <= ppo["iqm"] <= ppo["ci95"][1]
    assert ppo["worst"] == min(values)
    assert out["skyhook"]["qp_max"]["worst"] == 16.0
    assert out["skyhook"]["by_load"]["AW2"]["return"]["cases"] == 2


def test_evaluate_prints_the_summary_as_json(tmp_path, capsys):
    import json

    from agents.evaluate import main

    kwargs = {"n_cars": 1, "n_modes": 4, "run_in": 5.0, "run_out": 1.0}
    assert main(["--json", "--seeds", "1", "2", "--speeds", "90", "--loads", "AW0",
                 "--env-kwargs", json.dumps(kwargs), "--workers", "1", "--no-progress",
                 "--out", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["controllers"]) == {"passive", "skyhook", "lqg"}
    sky = out["controllers"]["skyhook"]
    assert sky["return"]["runs"] == 2 and sky["return"]["cases"] == 1
    assert sky["carbody_vertical_rms_cms2"]["iqm"] < \
        out["controllers"]["passive"]["carbody_vertical_rms_cms2"]["iqm"]
    assert (tmp_path / "evaluation_summary.json").exists()


def test_normalized_scores_are_the_share_of_passive_cost_removed(tmp_path):
    from agents.evaluate import normalized_scores, profile_figure

    rows = []
    for seed in (1, 2):
        for speed in (60.0, 80.0):
            base = -2.0 * seed - speed / 40.0
            rows.append({"controller": "passive", "seed": seed, "load": "AW2",
                         "speed_kmh": speed, "return": base})
            rows.append({"controller": "half", "seed": seed, "load": "AW2",
                         "speed_kmh": speed, "return": 0.5 * base})
            rows.append({"controller": "worse", "seed": seed, "load": "AW2",
                         "speed_kmh": speed, "return": 1.5 * base})
    scores = normalized_scores(rows)
    assert set(scores) == {"half", "worse"}
    assert scores["half"].shape == (2, 2)
    assert scores["half"] == pytest.approx(0.5) and scores["worse"] == pytest.approx(-0.5)
    path = profile_figure(rows, tmp_path / "profile.png")
    assert path.stat().st_size > 1000


def test_markdown_table_shows_iqm_and_interval():
    from agents.evaluate import JSON_METRICS, markdown_table

    entry = {k: {"iqm": 1.0, "ci95": [0.5, 1.5]} for k in JSON_METRICS}
    summary = {"controllers": {"a": {**entry, "by_load": {"AW2": entry}}}}
    text = markdown_table(summary, "AW2")
    assert text.splitlines()[0] == "| IQM [95 % CI] | a |"
    assert "| return | 1 [0.5, 1.5] |" in text and len(text.splitlines()) == 2 + len(JSON_METRICS)


def test_earlier_passages_join_an_evaluation_unchanged_and_must_be_the_same_passages(
        tmp_path, capsys):
    import json

    from agents.evaluate import main

    kwargs = json.dumps({"n_cars": 1, "n_modes": 4, "run_in": 5.0, "run_out": 1.0})
    common = ["--json", "--seeds", "1", "2", "--loads", "AW0", "--env-kwargs", kwargs,
              "--workers", "1", "--no-progress"]
    assert main([*common, "--speeds", "90", "--controllers", "skyhook",
                 "--out", str(tmp_path / "a")]) == 0
    first = json.loads(capsys.readouterr().out)["controllers"]
    assert set(first) == {"passive", "skyhook"}
    earlier = str(tmp_path / "a" / "evaluation_passages.csv")
    assert main([*common, "--speeds", "90", "--controllers", "lqg", "--passages", earlier,
                 "--out", str(tmp_path / "b")]) == 0
    merged = json.loads(capsys.readouterr().out)["controllers"]
    assert set(merged) == {"passive", "skyhook", "lqg"}
    # the joined controller's statistics are those of its own evaluation
    assert merged["skyhook"]["return"]["iqm"] == first["skyhook"]["return"]["iqm"]
    assert merged["skyhook"]["qp_max"] == first["skyhook"]["qp_max"]
    assert merged["passive"]["return"] == first["passive"]["return"]
    with pytest.raises(SystemExit, match="are not this evaluation's"):
        main([*common, "--speeds", "80", "--controllers", "lqg", "--passages", earlier,
              "--out", str(tmp_path / "c")])
    with pytest.raises(SystemExit, match="passive returns differ"):
        main([*common[:-4], json.dumps({"n_cars": 1, "n_modes": 6, "run_in": 5.0,
                                        "run_out": 1.0}), *common[-3:], "--speeds", "90",
              "--controllers", "lqg", "--passages", earlier, "--out", str(tmp_path / "d")])
