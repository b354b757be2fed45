"""agents.train --task: the task's scenario in the run, its skyhook gains in the residual,
and a resumed run that continues on the same task."""

import csv
import json

import yaml

from agents.controllers import TASK_GAINS
from agents.policy import TrainedPolicy, read_config
from agents.train import main
from limenv.env import EnvConfig

SHORT = {"run_in": 5.0, "run_out": 1.0, "n_modes": 4, "speed_kmh": 90.0}


def test_service_run_trains_resumes_and_keeps_its_task(tmp_path):
    path = tmp_path / "ppo.yml"
    path.write_text(yaml.safe_dump({"LimBridge-v0": {"suspension": {
        "n_timesteps": 256, "policy": "MlpPolicy", "n_envs": 2,
        "normalize": {"norm_obs": True, "norm_reward": True}, "velocity_estimate": True,
        "residual": "skyhook", "env_kwargs": {"n_cars": 2},  # replaced by the task's
        "n_steps": 64, "batch_size": 64, "n_epochs": 1,
        "policy_kwargs": {"net_arch": [8], "log_std_init": -3.0}}}}))
    argv = ["--algo", "ppo", "--task", "service", "--hyperparams", str(path),
            "--env-kwargs", json.dumps(SHORT), "--log-dir", str(tmp_path), "--eval-freq",
            "128", "--n-eval-episodes", "1", "--no-progress-bar"]
    assert main(argv) == 0
    (run,) = [p for p in tmp_path.iterdir() if p.is_dir()]
    assert run.name.startswith("ppo_suspension_residual_service_s0_")
    config = read_config(run)
    assert config["env_kwargs"] == {"task": "service", **SHORT, "control": "suspension"}
    cfg = EnvConfig.from_kwargs(config["env_kwargs"])
    assert cfg.sensor_delay == 1 and cfg.force_rate_limit is not None
    assert cfg.scenario.n_cars == 1 and cfg.scenario.bridge.n_modes == 4
    gains = TASK_GAINS["service"]["skyhook"]
    assert config["residual"]["c_vertical"] == gains["c_vertical"]
    assert config["residual"]["c_lateral"] == gains["c_lateral"]
    policy = TrainedPolicy.load(run, "final")
    assert policy.predict([0.0] * len(config["observation"]["labels"]), None, True)[0].shape \
        == (6,)
    assert main(["--resume", str(run), "--total-timesteps", "384", "--no-progress-bar"]) == 0
    with open(run / "learning_curve.csv") as fh:
        steps = [int(r["timesteps"]) for r in csv.DictReader(fh)]
    assert steps[-1] == 384 and steps[0] == 128
    assert read_config(run)["env_kwargs"]["task"] == "service"


def test_unknown_task_is_one_line_naming_the_option(tmp_path, capsys):
    assert _exit(["--task", "hard", "--log-dir", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--task: task must be one of 'nominal', 'service', 'curve', got 'hard'" in err
    assert not any(tmp_path.iterdir())


def _exit(argv):
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code
