"""The training benchmark: algorithms x tasks x training seeds, one resumable run each.

    python -m agents.grid --benchmark                       # the committed benchmark
    python -m agents.grid --benchmark --scheduler tcp://HOST:8786   # on a Dask cluster
    python -m agents.grid                                   # every algorithm x task, 3 seeds
    python -m agents.grid --algos ppo sac --seeds 0 1 2 --total-timesteps 20000
    python -m agents.grid --task service --algos ppo ppo_residual --controls suspension

Every (algorithm, control mode, seed) is one task of ``agents.train`` with the run folder
``<out>/<algo>_<control>_s<seed>`` (``<out>/<algo>_<control>_<task>_s<seed>`` with
``--task``, a task of ``limenv.env.tasks`` as ``agents.train --task`` takes it) (the name ``agents.evaluate`` groups by training seed;
``--out`` defaults to ``agents/benchmark``, whose ``.gitignore`` keeps the checkpoints out
of the repository).
Tasks run through the backends of ``limenv sweep`` (``limenv.sweep.backends``: a local
process pool by default, ``serial``, ``dask`` or a Dask scheduler address); workers need
this checkout (``agents`` importable) and write the run folders under ``--out``, which a
cluster's workers must share.

Resuming: a run whose ``summary.json`` records the requested steps is done and skipped;
a run with a checkpoint (``model.zip``, written at every held-out evaluation) continues
from it (``agents.train --resume``); a run folder without one starts again. Killing the
grid and running the same command again therefore trains only what is missing.
``summary.json`` and the learning curve are small and meant to be kept in the
repository; the checkpoints (``*.zip``, ``*.pkl``) are not.

Algorithms: ``ppo``, ``sac``, ``ppo_stack4`` (PPO on the last 4 observations,
``VecFrameStack``: a policy with memory of the last 40 ms, without a recurrent network) and
``ppo_residual`` (PPO whose action is added to the skyhook's, ``agents.train --residual``).
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ALGORITHMS = {  # name -> (agents.train algorithm, frame stack, residual base)
    "ppo": ("ppo", 1, None),
    "sac": ("sac", 1, None),
    "ppo_stack4": ("ppo", 4, None),
    "ppo_residual": ("ppo", 1, "skyhook"),
}
TASKS = ("suspension", "both")
DEFAULT_SEEDS = (0, 1, 2)
# the committed benchmark (agents/benchmark, ``--benchmark``): (algorithm, control) ->
# (training seeds, step stages; None: the YAML's n_timesteps, a later stage resumes the runs)
BEST = ("ppo", "ppo_residual")  # the configurations with 5 training seeds; 3 for the others
LONGER = {("ppo_residual", "suspension"): 3_000_000}  # resumed to these steps afterwards
BENCHMARK = {(algo, control): (range(5) if algo in BEST else range(3),
                               (None, LONGER[algo, control]) if (algo, control) in LONGER
                               else (None,))
             for algo in ALGORITHMS for control in TASKS}
DEFAULT_OUT = Path(__file__).parent / "benchmark"  # summaries kept, checkpoints ignored
CHECKPOINT_FILES = ("model.zip", "best_model.zip", "vecnormalize.pkl", "best_vecnormalize.pkl",
                    "replay_buffer.pkl")


@dataclass(frozen=True)
class TrainTask:
    """One training run of the grid (picklable: it travels to the workers)."""

    algorithm: str
    control: str
    seed: int
    out: str
    total_timesteps: int | None = None  # None: the YAML's n_timesteps
    eval_freq: int = 50_000
    n_eval_episodes: int = 8
    env_kwargs: dict = field(default_factory=dict)
    task: str | None = None  # a task of limenv.env.tasks (agents.train --task)

    @property
    def key(self) -> str:
        task = f"_{self.task}" if self.task else ""
        return f"{self.algorithm}_{self.control}{task}_s{self.seed}"

    @property
    def run_dir(self) -> Path:
        return Path(self.out) / self.key

    def base_row(self) -> dict[str, Any]:
        return {"key": self.key, "algorithm": self.algorithm, "control": self.control,
                "seed": self.seed, "status": "ok", "error": None}


def read_summary(run: Path) -> dict | None:
    path = run / "summary.json"
    if not path.exists():
        return None
    with open(path) as fh:
        return json.load(fh)


def is_done(task: TrainTask) -> bool:
    """The run folder's summary records the requested number of steps."""
    summary = read_summary(task.run_dir)
    if summary is None:
        return False
    if task.total_timesteps is None:
        from agents.policy import read_config

        target = int(read_config(task.run_dir)["hyperparams"]["n_timesteps"])
    else:
        target = task.total_timesteps
    return summary["timesteps"] >= target


def run_train_task(task: TrainTask) -> dict[str, Any]:
    """Train (or resume) one run in this process; the row carries its summary. Any error
    becomes a row with status 'failed' (the run folder keeps its last checkpoint)."""
    import torch

    from agents.train import Args, train

    torch.set_num_threads(1)
    row = task.base_row()
    start = time.time()
    try:
        run = task.run_dir
        algo, n_stack, residual = ALGORITHMS[task.algorithm]
        resume = (run / "model.zip").exists()
        if run.exists() and not resume:
            shutil.rmtree(run)  # killed before its first checkpoint: start again
        args = Args(algo=algo, control=task.control, seed=task.seed,
                    total_timesteps=task.total_timesteps, env_kwargs=dict(task.env_kwargs),
                    frame_stack=n_stack, residual=residual, eval_freq=task.eval_freq,
                    n_eval_episodes=task.n_eval_episodes, log_dir=str(task.out),
                    run_name=task.key, resume=str(run) if resume else None,
                    progress_bar=False, task=task.task)
        train(args, command=f"agents.grid {task.key}" + (" (resumed)" if resume else ""))
        row.update(read_summary(run) or {})
        row["resumed"] = resume
    except Exception as exc:  # recorded in the row, the grid goes on
        row["status"] = "failed"
        row["error"] = f"{type(exc).__name__}: {exc}"
    row["wall_s"] = round(time.time() - start, 1)
    return row


def grid_tasks(algorithms, controls, seeds, out, **kw) -> list[TrainTask]:
    for name in algorithms:
        if name not in ALGORITHMS:
            raise ValueError(f"algorithm must be one of {', '.join(ALGORITHMS)}, got {name!r}")
    for control in controls:
        if control not in TASKS:
            raise ValueError(f"control must be one of {', '.join(TASKS)}, got {control!r}")
    return [TrainTask(a, c, int(s), str(out), **kw) for c in controls for a in algorithms
            for s in seeds]


def benchmark_stages(out, **kw) -> list[list[TrainTask]]:
    """The tasks of ``BENCHMARK`` stage by stage: every run's first length, then the
    runs with a longer stage resumed to it."""
    n_stages = max(len(stages) for _, stages in BENCHMARK.values())
    plan = []
    for k in range(n_stages):
        tasks = [TrainTask(algo, control, int(s), str(out), total_timesteps=stages[k], **kw)
                 for (algo, control), (seeds, stages) in BENCHMARK.items() if len(stages) > k
                 for s in seeds]
        plan.append(tasks)
    return plan


def run_grid(tasks: list[TrainTask], scheduler: str | None = "process",
             workers: int | None = None) -> list[dict]:
    """Run the tasks that are not done through a sweep backend; rows of the ones run, in
    the order they finish. ``grid.json`` in the output folder lists every task's state."""
    from limenv.sweep.backends import open_backend

    todo = [t for t in tasks if not is_done(t)]
    rows = []
    if todo:
        with open_backend(scheduler, workers) as backend:
            print(f"{len(todo)} of {len(tasks)} training runs to do on {backend.description}",
                  flush=True)
            for row in backend.run(todo, run_train_task):
                rows.append(row)
                rate = row.get("steps_per_s")
                print(f"{row['key']}: {row['status']}"
                      + (f", {row.get('timesteps')} steps, {rate} steps/s" if rate else "")
                      + (f" ({row['error']})" if row["error"] else ""), flush=True)
    write_index(tasks)
    return rows


def write_index(tasks: list[TrainTask]) -> Path | None:
    """``grid.json``: every task with its summary (None where it has none yet)."""
    if not tasks:
        return None
    out = Path(tasks[0].out)
    out.mkdir(parents=True, exist_ok=True)
    index = {t.key: {"algorithm": t.algorithm, "control": t.control, "seed": t.seed,
                     "task": t.task, "done": is_done(t), "summary": read_summary(t.run_dir)} for t in tasks}
    path = out / "grid.json"
    path.write_text(json.dumps(index, indent=1) + "\n")
    return path


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m agents.grid", description=__doc__.splitlines()[0])
    p.add_argument("--algos", nargs="+", choices=list(ALGORITHMS),
                   help="default: every algorithm")
    p.add_argument("--controls", nargs="+", choices=list(TASKS), help="default: both tasks")
    p.add_argument("--seeds", type=int, nargs="+",
                   help=f"default: {' '.join(map(str, DEFAULT_SEEDS))}")
    p.add_argument("--total-timesteps", type=int, default=None,
                   help="steps per run (default: each YAML entry's n_timesteps)")
    p.add_argument("--eval-freq", type=int, default=50_000)
    p.add_argument("--n-eval-episodes", type=int, default=8)
    p.add_argument("--env-kwargs", type=json.loads, default={},
                   help="JSON keyword arguments of LimBridge-v0 (update the YAML scenario)")
    p.add_argument("--task", default=None,
                   help="a task of limenv.env.tasks for every run (nominal, service; "
                        "agents.train --task): its scenario replaces each YAML entry's")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT)
    p.add_argument("--scheduler", default="process",
                   help="process (default), serial, dask or a Dask address tcp://HOST:PORT")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--benchmark", action="store_true",
                   help="the committed benchmark (BENCHMARK: 5 seeds of PPO and the residual "
                        "PPO, 3 of the others, the residual on suspension resumed to 3M); "
                        "replaces --algos, --controls, --seeds and --total-timesteps")
    args = p.parse_args(argv)
    if args.task is not None:
        from limenv.env.tasks import get_task

        try:
            get_task(args.task)
        except (TypeError, ValueError) as exc:
            p.error(f"--task: {exc}")
    if args.benchmark:
        given = [f"--{name.replace('_', '-')}" for name in
                 ("algos", "controls", "seeds", "total_timesteps")
                 if getattr(args, name) is not None]
        if given:
            p.error(f"--benchmark sets the runs itself; drop {', '.join(given)}")
        rows = []
        stages = benchmark_stages(args.out, eval_freq=args.eval_freq,
                                  n_eval_episodes=args.n_eval_episodes,
                                  env_kwargs=args.env_kwargs, task=args.task)
        for tasks in stages:
            rows += run_grid(tasks, args.scheduler, args.workers)
        final = {t.key: t for tasks in stages for t in tasks}  # each run at its last stage
        write_index(list(final.values()))
    else:
        tasks = grid_tasks(args.algos or list(ALGORITHMS), args.controls or list(TASKS),
                           args.seeds or list(DEFAULT_SEEDS), args.out,
                           total_timesteps=args.total_timesteps, eval_freq=args.eval_freq,
                           n_eval_episodes=args.n_eval_episodes, env_kwargs=args.env_kwargs,
                           task=args.task)
        rows = run_grid(tasks, args.scheduler, args.workers)
    failed = [r for r in rows if r["status"] != "ok"]
    print(f"{len(rows)} run(s) this call, {len(failed)} failed; index: {args.out / 'grid.json'}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
