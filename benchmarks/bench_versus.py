"""The solver's step time in this tree against another checkout of the project, side by side.

``python -m benchmarks.bench_versus --other PATH [--contact rigid hertz creep] [--rounds 3]``
runs the paper case (4 cars, 40 modes, 70 km/h, one whole passage per repeat) in a fresh
process per tree and round, the trees alternating (this, other, this, other, ...), each
process timing its passages by the CPU time of its thread (``time.thread_time``: what a free
core gives, however loaded the machine). Per tree and contact: the median over all repeats
of the microseconds per physics step; the ratio this / other as the median of the rounds'
paired ratios. Each process runs one passage first to load (or compile) its kernels.
Results are printed and written to ``logs/bench_versus.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, sys, time
from limenv.sim import Scenario, Simulator
out = {}
for contact in sys.argv[1].split(","):
    sim = Simulator(Scenario(contact=contact))
    sim.run(seed=1)
    times = []
    for _ in range(int(sys.argv[2])):
        t0 = time.thread_time()
        sim.run(seed=1)
        times.append(time.thread_time() - t0)
    out[contact] = [1e6 * t / sim.n_steps for t in times]
print(json.dumps(out))
"""


def run_tree(tree: Path, contacts: list[str], repeats: int) -> dict[str, list[float]]:
    """us per step of each contact's repeats, measured in a fresh process in ``tree``."""
    env = dict(os.environ, PYTHONPATH=str(tree), OPENBLAS_NUM_THREADS="1")
    done = subprocess.run([sys.executable, "-c", CHILD, ",".join(contacts), str(repeats)],
                          cwd=tree, env=env, check=True, capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--other", required=True, help="root of the other checkout (a worktree)")
    ap.add_argument("--contact", nargs="+", default=["rigid", "hertz", "creep"],
                    help="contacts of the paper case to time (default rigid hertz creep)")
    ap.add_argument("--rounds", type=int, default=3, help="alternations of the trees")
    ap.add_argument("--repeats", type=int, default=3, help="passages per process and contact")
    ap.add_argument("--out", default=str(ROOT / "logs" / "bench_versus.json"))
    args = ap.parse_args(argv)
    other = Path(args.other).resolve()
    if not (other / "limenv" / "__init__.py").is_file():
        ap.error(f"--other {other} holds no limenv checkout")
    trees = {"this": ROOT, "other": other}
    samples = {name: {c: [] for c in args.contact} for name in trees}
    ratios = {c: [] for c in args.contact}
    for _ in range(args.rounds):
        got = {name: run_tree(tree, args.contact, args.repeats) for name, tree in trees.items()}
        for c in args.contact:
            for name in trees:
                samples[name][c] += got[name][c]
            ratios[c].append(np.median(got["this"][c]) / np.median(got["other"][c]))
    report = {"other": str(other), "load_avg": os.getloadavg(), "contacts": {}}
    for c in args.contact:
        row = {name: float(np.median(samples[name][c])) for name in trees}
        row["ratio_this_to_other"] = float(np.median(ratios[c]))
        row["of_rigid_this"] = row["this"] / float(np.median(samples["this"][args.contact[0]]))
        row["of_rigid_other"] = row["other"] / float(np.median(samples["other"][args.contact[0]]))
        report["contacts"][c] = row
        print(f"{c:>7}: this {row['this']:6.1f} us/step, other {row['other']:6.1f} us/step, "
              f"this/other x{row['ratio_this_to_other']:.3f} (median of {args.rounds} rounds); "
              f"x{row['of_rigid_this']:.2f} / x{row['of_rigid_other']:.2f} of {args.contact[0]}")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
