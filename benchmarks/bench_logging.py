"""Cost of rerun recording: LimBridge-v0 episodes with and without ``RerunRecorder``.

Paper fidelity by default (4 cars, 40 modes, 100 Hz control, whole passage, zero action),
after compilation. Each figure is the median over ``--repeats`` episodes, the bare and the
recorded episode run alternately so that machine load affects both alike; the recorded
time includes reset, the buffering and writing the .rrd file at the episode's end. The
medians of the paired overheads and of the time spent inside the recorder's methods are
given too (robust on a loaded machine; rerun's own writer threads run besides). Also
times ``record_results`` of a passive passage against the passage itself. Prints a table
and writes logs/bench_logging.json.

    .venv/bin/python benchmarks/bench_logging.py [--repeats 5] [--cars 4] [--modes 40]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import limenv
from limenv.logging import RerunRecorder, record_results
from limenv.sim import Simulator
from limenv.sim.passage import scenario_from


def episode(env, seed: int = 0) -> tuple[float, int]:
    """Seconds and control steps of one whole episode (reset included)."""
    t0 = time.perf_counter()
    env.reset(seed=seed)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    n = 0
    while True:
        *_, term, trunc, _ = env.step(zero)
        n += 1
        if term or trunc:
            return time.perf_counter() - t0, n


class Stopwatch:
    """Accumulates the wall time spent in the wrapped methods of an object."""

    def __init__(self, obj, names):
        self.total = 0.0
        for name in names:
            setattr(obj, name, self._timed(getattr(obj, name)))

    def _timed(self, fn):
        def call(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.total += time.perf_counter() - t0
        return call


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--cars", type=int, default=4)
    ap.add_argument("--modes", type=int, default=40)
    ap.add_argument("--out", default="logs/bench_logging.json")
    args = ap.parse_args()

    kw = dict(n_cars=args.cars, n_modes=args.modes)
    tmp = Path(tempfile.mkdtemp(prefix="bench_logging_"))
    bare = gym.make(limenv.ENV_ID, max_episode_steps=None, **kw)
    recorded = RerunRecorder(gym.make(limenv.ENV_ID, max_episode_steps=None, **kw), tmp)
    episode(bare)  # compile and warm up both
    episode(recorded)
    # on_step calls flush and finish itself, so time only the entry points
    watch = Stopwatch(recorded.recorder, ("on_reset", "on_step", "finish"))
    t_bare, t_rec, t_own = [], [], []
    steps = 0
    for r in range(args.repeats):
        t, steps = episode(bare, seed=r)
        t_bare.append(t)
        before = watch.total
        t_rec.append(episode(recorded, seed=r)[0])
        t_own.append(watch.total - before)
    recorded.close()
    sizes = [p.stat().st_size for p in recorded.recorder.paths]

    scenario = scenario_from(n_cars=args.cars, n_modes=args.modes)
    sim = Simulator(scenario)
    sim.run(seed=0)
    t_sim, t_write = [], []
    for r in range(args.repeats):
        t0 = time.perf_counter()
        res = sim.run(seed=r)
        t_sim.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        record_results(res, tmp / f"passage-{r}.rrd")
        t_write.append(time.perf_counter() - t0)
    passage_size = (tmp / "passage-0.rrd").stat().st_size

    med = statistics.median
    overhead = 100.0 * (med(t_rec) - med(t_bare)) / med(t_bare)
    paired = 100.0 * med([(r - b) / b for r, b in zip(t_rec, t_bare, strict=True)])
    own = 100.0 * med([o / (r - o) for o, r in zip(t_own, t_rec, strict=True)])
    write_pct = 100.0 * med(t_write) / med(t_sim)
    report = {
        "n_cars": args.cars, "n_modes": args.modes, "repeats": args.repeats,
        "control_steps": steps, "physics_steps": res.rows.shape[0],
        "episode_s": med(t_bare), "episode_recorded_s": med(t_rec),
        "recorder_overhead_pct": overhead,
        "recorder_overhead_paired_pct": paired,
        "recorder_own_time_pct": own, "recorder_own_s_all": t_own,
        "episode_file_mb": sizes[-1] / 1e6,
        "passage_s": med(t_sim), "record_results_s": med(t_write),
        "record_results_pct_of_passage": write_pct, "passage_file_mb": passage_size / 1e6,
        "episode_s_all": t_bare, "episode_recorded_s_all": t_rec,
        "machine": platform.processor() or platform.machine(), "cpus": os.cpu_count(),
    }
    print(f"{args.cars} cars, {args.modes} modes, {steps} control steps, "
          f"median of {args.repeats}")
    print(f"{'episode, bare':32s} {med(t_bare):8.3f} s")
    print(f"{'episode, RerunRecorder':32s} {med(t_rec):8.3f} s  overhead {overhead:+.1f} %  "
          f"file {sizes[-1] / 1e6:.1f} MB")
    print(f"{'  median of paired overheads':32s} {paired:+8.1f} %")
    print(f"{'  time inside the recorder':32s} {own:8.1f} % of the rest of the episode")
    print(f"{'passive passage':32s} {med(t_sim):8.3f} s")
    print(f"{'record_results':32s} {med(t_write):8.3f} s  = {write_pct:.1f} % of the passage  "
          f"file {passage_size / 1e6:.1f} MB")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=2))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
