"""The step's cost on viaducts of 3, 10, 30 and 100 spans, in this tree and another checkout.

``python -m benchmarks.bench_viaduct --other PATH [--repeats 3] [--max-steps 4000]``

Per case, in a fresh process per tree (the trees alternating per round), the CPU time of
its thread (``time.thread_time``) per physics step while the whole paper train (4 cars,
70 km/h, rigid contact) is on the deck: from the rear axle on the first span for at most
``--max-steps`` steps. This tree runs the per-span modal groups (``modal_basis='span'``,
13 modes per span: the paper's 40 over its 3 spans; the first and last span monitored) and
the paper's frame (40 modes, 3 spans); the other tree the frame with 40 modes on 3 and 10
spans (the figures of the issue) and with 40/3 modes per span on 10 (its dense eigenproblem
of all the frame's DOF grows as the cube of the spans: 30 and 100 spans are not built). Results are printed and written to ``logs/bench_viaduct.json``.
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
from dataclasses import replace
from limenv.bridge import BridgeConfig, with_calibration
from limenv.sim import Scenario, Simulator
cases, repeats, max_steps = json.loads(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
out = {}
for case in cases:
    n, modes, basis = case["n_spans"], case["n_modes"], case["basis"]
    if basis == "frame":  # the paper's calibration: more spans' frames miss its targets
        cfg = replace(with_calibration(BridgeConfig()), n_spans=n, n_modes=modes)
    else:
        cfg = BridgeConfig(n_spans=n, n_modes=modes, modal_basis="span", monitor_spans=(1, n))
    sim = Simulator(Scenario(bridge=cfg, contact="rigid"))
    sc = sim.scenario
    dx = sc.speed * sc.dt
    start = int((sc.run_in + sc.axle_span()) / dx) + 1  # the rear axle on the deck
    steps = min(max_steps, int((n * cfg.span_length - sc.axle_span()) / dx) - 1)
    times = []
    for r in range(repeats + 1):  # the first one loads (or compiles) the kernels
        sim.reset(1)
        sim.step(start)
        t0 = time.thread_time()
        sim.step(steps)
        times.append(1e6 * (time.thread_time() - t0) / steps)
    out[case["label"]] = {"us_per_step": times[1:], "steps": steps,
                          "modes_solved": int(sim.batch.shared.diag_a.size)}
print(json.dumps(out))
"""

THIS = [dict(label=f"span {n}", n_spans=n, n_modes=13, basis="span") for n in (3, 10, 30, 100)]
THIS.append(dict(label="frame 3 (paper)", n_spans=3, n_modes=40, basis="frame"))
OTHER = [dict(label=f"frame {n}, 40 modes", n_spans=n, n_modes=40, basis="frame")
         for n in (3, 10)]
OTHER += [dict(label="frame 10, 133 modes", n_spans=10, n_modes=133, basis="frame")]


def run_tree(tree: Path, cases: list, repeats: int, max_steps: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), OPENBLAS_NUM_THREADS="1")
    done = subprocess.run([sys.executable, "-c", CHILD, json.dumps(cases), str(repeats),
                           str(max_steps)], cwd=tree, env=env, capture_output=True, text=True)
    if done.returncode:
        raise RuntimeError(f"{tree}: {done.stderr.strip()[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--other", required=True, help="root of the other checkout (a worktree)")
    ap.add_argument("--rounds", type=int, default=1, help="alternations of the trees")
    ap.add_argument("--repeats", type=int, default=3, help="measurements per process and case")
    ap.add_argument("--max-steps", type=int, default=4000, help="steps measured per repeat")
    ap.add_argument("--out", default=str(ROOT / "logs" / "bench_viaduct.json"))
    args = ap.parse_args(argv)
    other = Path(args.other).resolve()
    if not (other / "limenv" / "__init__.py").is_file():
        ap.error(f"--other {other} holds no limenv checkout")
    samples: dict = {"this": {}, "other": {}}
    for _ in range(args.rounds):
        for name, tree, cases in (("this", ROOT, THIS), ("other", other, OTHER)):
            for label, got in run_tree(tree, cases, args.repeats, args.max_steps).items():
                entry = samples[name].setdefault(label, {"us_per_step": [], **got})
                entry["us_per_step"] = entry["us_per_step"] + got["us_per_step"]
    report = {"other": str(other), "load_avg": os.getloadavg(), "cases": {}}
    for name in samples:
        for label, got in samples[name].items():
            med = float(np.median(got["us_per_step"]))
            report["cases"][f"{name}: {label}"] = {"us_per_step": med, "steps": got["steps"],
                                                   "modes_solved": got["modes_solved"]}
            print(f"{name:>5}: {label:<22} {med:7.1f} us/step ({got['modes_solved']} modes "
                  f"in the solve, {got['steps']} steps)")
    base = report["cases"]["this: span 3"]["us_per_step"]
    for n in (10, 30, 100):
        ratio = report["cases"][f"this: span {n}"]["us_per_step"] / base
        report["cases"][f"this: span {n}"]["of_3_spans"] = ratio
        print(f"this: {n} spans / 3 spans x{ratio:.2f}")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
