"""Where the CPU time of ``limenv paper``'s passages goes, per passage and by part.

One seed's grid (9 speeds x 2 loads = 18 passages, the paper case) runs in this process
(``workers=1``) after one warm-up passage, so the figures are steady state (kernels loaded
from numba's cache, the bridge built). Every part is CPU time of this process
(``time.process_time``), so the figures hold on a machine loaded by other work better than
wall time does: the compiled step (``step_passages``: physics, evaluation, observation),
``gym.make``, ``reset`` (of it the irregularity table), ``summary_row`` (of it the paper
maxima, the Sperling / ISO 2631 indices and the filtered indices) and the rest of the
environment loop (``rollout``: the env's per-step Python, the row copies).

    .venv/bin/python -m benchmarks.bench_paper [--seed 1] [--workers-wall]

``--workers-wall`` also times ``limenv paper --seeds SEED --json --no-figures`` as a child
process (wall and CPU of the whole process tree, two workers).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

PARTS = ("kernel", "gym.make", "reset", "irregularity table", "summary_row", "paper_maxima",
         "extra_indices", "filtered_indices")


def _instrument(acc: dict) -> None:
    import gymnasium as gym

    import limenv.compiled as compiled
    import limenv.env.core as core
    import limenv.paper as paper
    import limenv.sim.results as results
    import limenv.sim.simulator as simulator

    def timed(name, fn):
        def wrapper(*a, **k):
            t = time.process_time()
            try:
                return fn(*a, **k)
            finally:
                acc[name] += time.process_time() - t
        wrapper.__signature__ = __import__("inspect").signature(fn)
        return wrapper

    call = compiled.FastCall.__call__

    def fast_call(self, *args):
        if self.fn.__name__ != "step_passages":
            return call(self, *args)
        t = time.process_time()
        try:
            return call(self, *args)
        finally:
            acc["kernel"] += time.process_time() - t

    compiled.FastCall.__call__ = fast_call
    gym.make = timed("gym.make", gym.make)
    core.LimBridgeEnv.reset = timed("reset", core.LimBridgeEnv.reset)
    simulator.BatchSimulator.irregularity_table = timed(
        "irregularity table", simulator.BatchSimulator.irregularity_table)
    for name in ("paper_maxima", "extra_indices", "filtered_indices"):
        setattr(results.Results, name, timed(name, getattr(results.Results, name)))
    paper.summary_row = timed("summary_row", paper.summary_row)


def in_process(seed: int) -> dict:
    acc: dict[str, float] = defaultdict(float)
    _instrument(acc)
    import limenv.paper as paper

    case = paper.PaperCase(seeds=(seed,), workers=1)
    paper.env_passage(70.0, "AW2", case.irregularity, seed + 100, band=case.band,
                      short_wave=case.short_wave, contact=case.contact,
                      preset=paper.PAPER_PRESET)  # warm-up, another seed
    acc.clear()
    t0 = time.process_time()
    rows = paper.run_grid(case, progress=False)
    total = time.process_time() - t0
    n = len(rows)
    out = {"passages": n, "total_ms": 1e3 * total / n}
    out.update({k: 1e3 * acc[k] / n for k in PARTS})
    out["env loop (rest)"] = out["total_ms"] - sum(out[k] for k in (
        "kernel", "gym.make", "reset", "summary_row"))
    return out


def process_tree(seed: int, out_dir: Path) -> dict:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "limenv.cli", "paper", "--seeds", str(seed),
                    "--json", "--no-figures", "--out", str(out_dir)], check=True,
                   stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_s": wall, "cpu_s": cpu}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--workers-wall", action="store_true")
    args = ap.parse_args(argv)
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    load = os.getloadavg()[0]
    res = {"seed": args.seed, "load_average_start": load, "per_passage_ms": in_process(args.seed)}
    if args.workers_wall:
        res["limenv_paper_one_seed"] = process_tree(args.seed, Path("logs") / "bench_paper")
    res["load_average_end"] = os.getloadavg()[0]
    print(f"one seed's passages in one process (CPU, ms per passage; load {load:.1f}):")
    for k, v in res["per_passage_ms"].items():
        print(f"  {k:24s} {v:8.1f}" if k != "passages" else f"  {k:24s} {v:8d}")
    if "limenv_paper_one_seed" in res:
        r = res["limenv_paper_one_seed"]
        print(f"limenv paper --seeds {args.seed}: {r['wall_s']:.1f} s wall, "
              f"{r['cpu_s']:.1f} s CPU (process tree)")
    Path("logs").mkdir(exist_ok=True)
    Path("logs/bench_paper.json").write_text(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
