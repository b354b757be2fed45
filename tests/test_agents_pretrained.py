"""Shipped policies: every folder under agents/pretrained loads and drives a passage;
the export copies what the loader needs."""

import json

import pytest

from agents.evaluate import main
from agents.export import export_policy, shipped
from agents.policy import TrainedPolicy

SHORTER = {"run_in": 5.0, "run_out": 1.0}


@pytest.mark.parametrize("folder", shipped(), ids=lambda p: p.name)
def test_each_shipped_policy_loads_and_runs_a_passage(folder, tmp_path, capsys):
    policy = TrainedPolicy.load(folder)
    assert policy.obs_rms is not None  # the normalisation statistics came with it
    assert main(["--model", str(folder), "--json", "--seeds", "20000", "--speeds", "90",
                 "--loads", "AW2", "--env-kwargs", json.dumps(SHORTER), "--workers", "1",
                 "--controllers", "passive", "--no-progress", "--out", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)["controllers"]
    entry = out[folder.name]
    assert entry["return"]["runs"] == 1 and entry["return"]["iqm"] < 0
    assert entry["qp_max"]["worst"] < 0.8  # finished the passage within the Q/P limit


def test_export_copies_the_checkpoint_and_its_statistics(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    for name, text in (("config.json", "{}"), ("best_model.zip", "best"),
                       ("best_vecnormalize.pkl", "stats"), ("model.zip", "last"),
                       ("summary.json", "{}")):
        (run / name).write_text(text)
    out = export_policy(run, "demo", dest=tmp_path / "shipped")
    assert (out / "model.zip").read_text() == "best"
    assert (out / "vecnormalize.pkl").read_text() == "stats"
    assert sorted(p.name for p in out.iterdir()) == ["config.json", "model.zip",
                                                    "summary.json", "vecnormalize.pkl"]
    assert (export_policy(run, "last", "final", tmp_path / "shipped") / "model.zip"
            ).read_text() == "last"
    with pytest.raises(ValueError, match="name must be"):
        export_policy(run, "../x", dest=tmp_path)
    (run / "best_model.zip").unlink()
    with pytest.raises(ValueError, match="no best_model.zip"):
        export_policy(run, "demo", dest=tmp_path)


def test_a_run_summary_without_checkpoints_is_refused_by_name(tmp_path):
    import shutil

    folder = shipped()[0]
    run = tmp_path / "summaries_only"
    run.mkdir()
    shutil.copy(folder / "config.json", run / "config.json")
    with pytest.raises(FileNotFoundError, match="summaries_only holds no checkpoint"):
        TrainedPolicy.load(run)
