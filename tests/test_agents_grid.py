"""The training grid: a run killed mid-grid, a second call that trains only what is missing,
a finished run extended from its checkpoint, a frame-stacked policy replayed."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from agents.evaluate import run_passages, summarize
from agents.grid import grid_tasks, is_done, main, read_summary, run_grid

SHORT = {"n_cars": 1, "n_modes": 4, "run_in": 5.0, "run_out": 1.0, "speed_kmh": 90.0,
         "load": "AW2"}
ROOT = Path(__file__).resolve().parents[1]


def _argv(out, steps=4096):
    return ["--scheduler", "serial", "--algos", "ppo", "ppo_stack4", "--controls",
            "suspension", "--seeds", "0", "--total-timesteps", str(steps), "--eval-freq", "2048",
            "--n-eval-episodes", "1", "--env-kwargs", json.dumps(SHORT), "--out", str(out)]


def _commands(run: Path) -> int:
    return len((run / "command.txt").read_text().splitlines())


@pytest.mark.slow
def test_grid_is_killed_resumes_only_what_is_missing_and_extends_from_checkpoints(tmp_path):
    out = tmp_path / "grid"
    first, second = out / "ppo_suspension_s0", out / "ppo_stack4_suspension_s0"
    proc = subprocess.Popen([sys.executable, "-m", "agents.grid", *_argv(out)], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        deadline = time.time() + 300
        while read_summary(first) is None:
            assert proc.poll() is None, "the grid ended before its first run was done"
            assert time.time() < deadline
            time.sleep(0.2)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    tasks = grid_tasks(["ppo", "ppo_stack4"], ["suspension"], [0], out,
                       total_timesteps=4096, eval_freq=2048, n_eval_episodes=1,
                       env_kwargs=SHORT)
    assert is_done(tasks[0]) and not is_done(tasks[1])

    assert main(_argv(out)) == 0  # trains the second run only
    assert _commands(first) == 1 and is_done(tasks[1])
    index = json.loads((out / "grid.json").read_text())
    assert all(entry["done"] for entry in index.values())
    summary = read_summary(second)
    assert summary["frame_stack"] == 4 and summary["steps_per_s"] > 0

    # the frame-stacked policy replayed through gym.make gives the return its held-out
    # evaluation recorded (seed 10000 is the callback's first passage)
    rows = run_passages({"stacked": ("model", str(second), "best")},
                        {k: v for k, v in SHORT.items() if k not in ("speed_kmh", "load")},
                        seeds=(10_000,), speeds=(90.0,), loads=("AW2",), workers=1,
                        progress=False)
    (stacked,) = summarize(rows)
    assert stacked["return"] == pytest.approx(summary["best_eval_return"], rel=1e-5)

    # more steps: the finished run continues from its checkpoint
    (row,) = run_grid(grid_tasks(["ppo"], ["suspension"], [0], out, total_timesteps=8192,
                                 eval_freq=2048, n_eval_episodes=1, env_kwargs=SHORT),
                      scheduler="serial")
    assert row["status"] == "ok" and row["resumed"] and row["timesteps"] == 8192
    assert _commands(first) == 2


def test_residual_grid_run_trains_on_top_of_the_skyhook(tmp_path):
    from agents.controllers import Skyhook
    from agents.grid import run_train_task
    from agents.policy import read_config
    from limenv.env.sb3 import LimBridgeSB3VecEnv

    (task,) = grid_tasks(["ppo_residual"], ["suspension"], [0], tmp_path,
                         total_timesteps=1024, eval_freq=1024, n_eval_episodes=1,
                         env_kwargs=SHORT)
    row = run_train_task(task)
    assert row["status"] == "ok", row["error"]
    config = read_config(task.run_dir)
    assert config["hyperparams"]["residual"] == "skyhook"
    probe = LimBridgeSB3VecEnv(num_envs=1, parallel=False, control="suspension", **SHORT)
    assert config["residual"] == Skyhook.for_env(probe).params
    probe.close()


def test_benchmark_runs_its_stages_and_refuses_the_options_it_sets(tmp_path, monkeypatch):
    import agents.grid as grid

    # the table as it ships: 5 seeds of PPO and the residual, 3 of the rest, one 3M stage
    stages = grid.benchmark_stages(tmp_path)
    assert len(stages[0]) == 2 * (5 + 5 + 3 + 3)
    assert [t.key for t in stages[1]] == [f"ppo_residual_suspension_s{s}" for s in range(5)]
    assert {t.total_timesteps for t in stages[1]} == {3_000_000}

    monkeypatch.setattr(grid, "BENCHMARK", {("ppo", "suspension"): (range(1), (4096, 8192))})
    out = tmp_path / "bench"
    argv = ["--benchmark", "--scheduler", "serial", "--eval-freq", "4096",
            "--n-eval-episodes", "1", "--env-kwargs", json.dumps(SHORT), "--out", str(out)]
    assert main(argv) == 0
    run = out / "ppo_suspension_s0"
    assert read_summary(run)["timesteps"] >= 8192
    assert _commands(run) == 2  # started, then resumed to the second stage
    index = json.loads((out / "grid.json").read_text())
    assert list(index) == ["ppo_suspension_s0"] and index["ppo_suspension_s0"]["done"]
    with pytest.raises(SystemExit):
        main(["--benchmark", "--seeds", "0", "--out", str(out)])


def test_grid_task_runs_every_run_on_the_task_and_names_it(tmp_path, capsys):
    """``--task service``: the run folder carries the task's name, its configuration the
    task's scenario (sensor delay and rate limit of the service task) and its residual the
    task's skyhook; an unknown task is one line naming the option, before any run."""
    from agents.controllers import TASK_GAINS
    from agents.grid import run_train_task
    from agents.policy import read_config
    from limenv.env import EnvConfig

    (task,) = grid_tasks(["ppo_residual"], ["suspension"], [0], tmp_path,
                         total_timesteps=1024, eval_freq=1024, n_eval_episodes=1,
                         env_kwargs=SHORT, task="service")
    assert task.key == "ppo_residual_suspension_service_s0"
    row = run_train_task(task)
    assert row["status"] == "ok", row["error"]
    config = read_config(task.run_dir)
    assert config["env_kwargs"]["task"] == "service"
    cfg = EnvConfig.from_kwargs(config["env_kwargs"])
    assert cfg.sensor_delay == 1 and cfg.force_rate_limit is not None
    assert config["residual"]["c_vertical"] == TASK_GAINS["service"]["skyhook"]["c_vertical"]
    write = tmp_path / "other"
    with pytest.raises(SystemExit):
        main(["--task", "hard", "--scheduler", "serial", "--out", str(write)])
    assert "--task: task must be one of" in capsys.readouterr().err
    assert not write.exists()
