"""Training smoke tests: a complete run folder, a model that loads and evaluates, resume."""

import csv
import json

import numpy as np
import pytest
import yaml

from agents.evaluate import run_passages, summarize
from agents.policy import TrainedPolicy
from agents.train import main, parse_args

SHORT = {"n_cars": 1, "n_modes": 4, "run_in": 5.0, "run_out": 1.0, "speed_kmh": 90.0}
RUN_FILES = ("config.json", "args.json", "command.txt", "model.zip", "vecnormalize.pkl",
             "best_model.zip", "best_vecnormalize.pkl", "learning_curve.csv",
             "learning_curve.png")


def small_hyperparams(tmp_path, algo, entry):
    path = tmp_path / f"{algo}.yml"
    path.write_text(yaml.safe_dump({"LimBridge-v0": {"suspension": entry}}))
    return str(path)


def curve(run):
    with open(run / "learning_curve.csv") as fh:
        return list(csv.DictReader(fh))


def test_ppo_smoke_run_folder_loads_evaluates_and_resumes(tmp_path):
    hp = small_hyperparams(tmp_path, "ppo", {
        "n_timesteps": 2048, "policy": "MlpPolicy", "n_envs": 4,
        "normalize": {"norm_obs": True, "norm_reward": True}, "velocity_estimate": True,
        "env_kwargs": SHORT, "n_steps": 256, "batch_size": 256, "n_epochs": 2,
        "learning_rate": "lin_3e-4",
        "policy_kwargs": {"net_arch": [16, 16], "activation_fn": "tanh", "log_std_init": -2.0}})
    argv = ["--algo", "ppo", "--hyperparams", hp, "--log-dir", str(tmp_path),
            "--run-name", "run", "--eval-freq", "1024", "--n-eval-episodes", "2",
            "--no-progress-bar"]
    assert main(argv) == 0
    run = tmp_path / "run"
    for name in RUN_FILES:
        assert (run / name).is_file(), name
    config = json.loads((run / "config.json").read_text())
    assert config["env_kwargs"]["n_modes"] == 4 and config["velocity_estimate"]
    assert "--run-name run" in (run / "command.txt").read_text()
    rows = curve(run)
    # one evaluation per --eval-freq steps; the final one is the last periodic one here
    assert [int(r["timesteps"]) for r in rows] == [1024, 2048]
    assert float(rows[0]["passive_return_mean"]) < 0
    best = max(float(r["eval_return_mean"]) for r in rows)

    policy = TrainedPolicy.load(run, "best")
    assert policy.predict(np.zeros(26), None, True)[0].shape == (6,)
    # the callback's held-out passages (seeds 10000, 10001) replayed one by one through
    # gym.make with the saved best model and statistics give the return it recorded
    passages = run_passages({"passive": ("classical", "passive"),
                             "trained": ("model", str(run), "best")},
                            {k: v for k, v in SHORT.items() if k != "speed_kmh"},
                            seeds=(10_000, 10_001), speeds=(90.0,), loads=("AW2",),
                            workers=1, progress=False)
    passive, trained = summarize(passages)
    assert trained["controller"] == "trained" and trained["action_ms"] > 0
    assert not any(p["terminated"] for p in passages)
    assert trained["return"] == pytest.approx(best, rel=1e-5)
    assert passive["return"] == pytest.approx(float(rows[0]["passive_return_mean"]), rel=1e-5)

    assert main(["--resume", str(run), "--total-timesteps", "3072", "--no-progress-bar"]) == 0
    rows = curve(run)
    assert [int(r["timesteps"]) for r in rows] == [1024, 2048, 3072]
    assert len((run / "command.txt").read_text().splitlines()) == 2


@pytest.mark.slow
def test_sac_smoke_saves_its_replay_buffer(tmp_path):
    hp = small_hyperparams(tmp_path, "sac", {
        "n_timesteps": 1200, "policy": "MlpPolicy", "n_envs": 4,
        "normalize": {"norm_obs": True, "norm_reward": True}, "velocity_estimate": False,
        "env_kwargs": SHORT, "learning_starts": 400, "batch_size": 64, "buffer_size": 5000,
        "policy_kwargs": {"net_arch": [16, 16]}})
    argv = ["--algo", "sac", "--hyperparams", hp, "--log-dir", str(tmp_path),
            "--run-name", "run", "--eval-freq", "600", "--n-eval-episodes", "1",
            "--no-progress-bar"]
    assert main(argv) == 0
    run = tmp_path / "run"
    for name in (*RUN_FILES, "replay_buffer.pkl"):
        assert (run / name).is_file(), name
    assert TrainedPolicy.load(run, "final").predict(np.zeros(26))[0].shape == (6,)


def exit_code(argv) -> int:
    try:
        return main(argv)
    except SystemExit as exc:  # refused by the parser
        return exc.code


@pytest.mark.parametrize(("argv", "option"), [
    (["--env-kwargs", '{"n_car": 1}'], "--env-kwargs"),
    (["--env-kwargs", "[1]"], "--env-kwargs"),
    (["--n-envs", "0"], "--n-envs"),
    (["--total-timesteps", "-5"], "--total-timesteps"),
    (["--eval-freq", "0"], "--eval-freq"),
    (["--resume", "/nonexistent"], "--resume"),
    (["--algo", "a2c"], "--algo"),
    (["--residual", "lqr"], "--residual"),
])
def test_bad_input_is_one_line_naming_the_option_and_creates_nothing(tmp_path, capsys, argv,
                                                                      option):
    logs = tmp_path / "logs"
    assert exit_code([*argv, "--log-dir", str(logs), "--no-progress-bar"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and option in err and "Traceback" not in err
    assert not logs.exists()


def test_resume_of_a_folder_without_checkpoint_is_refused(tmp_path, capsys):
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "config.json").write_text("{}")
    assert exit_code(["--resume", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert "--resume" in err and "model.zip" in err
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == ["config.json"]


def test_help_describes_every_option_with_its_default_and_choices(capsys):
    with pytest.raises(SystemExit):
        parse_args(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--algo {ppo,sac,td3} algorithm (default: ppo)" in text
    assert "--control {suspension,motor,both}" in text
    assert "environment steps between held-out evaluations (default: 50000)" in text
    assert "--residual {skyhook}" in text
