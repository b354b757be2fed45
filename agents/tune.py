"""Skyhook gain search: ``python -m agents.tune``.

A coordinate search on tuning seeds that the evaluation never uses: first the vertical
gain with no lateral skyhook, then the lateral gain at the best vertical one. Each gain
is scored by the mean episode return (the environment's reward: comfort, gap, Q/P and
actuator effort) over every (seed, speed, load) passage; gains for which a passage
terminated are out. The car-body RMS accelerations are reported next to it. Too high a
vertical gain for the 100 Hz control step and the 10 ms actuator lag makes the loop
unstable (a limit cycle at the force limit, with a return far below passive), so the
highest-return gain of the grid sits below the first unstable one. Writes ``skyhook_search.csv`` in ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from agents.controllers import Skyhook
from agents.rollout import make_env, passage

TUNE_SEEDS = (30000, 30001)  # disjoint from training streams and evaluation seeds
VERTICAL_GAINS = (0.0, 60e3, 120e3, 180e3, 240e3, 360e3)  # [N s/m]
LATERAL_GAINS = (0.0, 80e3, 160e3, 320e3, 640e3)  # [N s/m]


def _score(task) -> dict:
    env_kwargs, c_vertical, c_lateral, seed, speed, load = task
    env = make_env(env_kwargs, speed, load)
    ctrl = Skyhook.for_env(env, c_vertical=c_vertical, c_lateral=c_lateral)
    row = passage(env, ctrl, seed)
    env.close()
    return {"c_vertical": c_vertical, "c_lateral": c_lateral, "seed": seed, "speed_kmh": speed,
            "load": load, "return": row["return"], "failed": float(row["terminated"]),
            "carbody_vertical_rms_cms2": row["carbody_vertical_rms_cms2"],
            "carbody_lateral_rms_cms2": row["carbody_lateral_rms_cms2"]}


def _evaluate(pool, env_kwargs, gains, seeds, speeds, loads) -> list[dict]:
    tasks = [(env_kwargs, cv, cl, s, v, lo) for cv, cl in gains for s in seeds
             for v in speeds for lo in loads]
    per = list(pool.map(_score, tasks))
    out = []
    for cv, cl in gains:
        sel = [r for r in per if r["c_vertical"] == cv and r["c_lateral"] == cl]
        out.append({"c_vertical": cv, "c_lateral": cl,
                    **{k: float(np.mean([r[k] for r in sel]))
                       for k in ("return", "carbody_vertical_rms_cms2",
                                 "carbody_lateral_rms_cms2")},
                    "failed": int(sum(r["failed"] for r in sel))})
    return out


def _best(scores: list[dict]) -> dict:
    """Highest mean return among the gains with no failed passage."""
    return max((r for r in scores if not r["failed"]), key=lambda r: r["return"])


def search(env_kwargs: dict, seeds=TUNE_SEEDS, speeds=(60.0, 80.0), loads=("AW2", "AW0"),
           workers: int = 2) -> tuple[list[dict], dict]:
    """Score table of the coordinate search and the chosen gains."""
    with ProcessPoolExecutor(max_workers=workers) as pool:
        stage1 = _evaluate(pool, env_kwargs, [(cv, 0.0) for cv in VERTICAL_GAINS], seeds,
                           speeds, loads)
        best_v = _best(stage1)["c_vertical"]
        stage2 = _evaluate(pool, env_kwargs, [(best_v, cl) for cl in LATERAL_GAINS if cl],
                           seeds, speeds, loads)
    table = stage1 + stage2
    best = _best(table)
    return table, {"c_vertical": best["c_vertical"], "c_lateral": best["c_lateral"]}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m agents.tune", description=__doc__.splitlines()[0])
    p.add_argument("--env-kwargs", type=json.loads, default={"n_cars": 1, "n_modes": 8},
                   help="JSON keyword arguments of LimBridge-v0 (default the training scenario)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", type=Path, default=Path("logs") / "skyhook_tune")
    args = p.parse_args(argv)
    table, best = search(args.env_kwargs, workers=args.workers)
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "skyhook_search.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(table[0]))
        writer.writeheader()
        writer.writerows(table)
    print(f"{'c_vertical':>11s} {'c_lateral':>10s} {'return':>9s} {'vert RMS':>9s} "
          f"{'lat RMS':>8s} {'failed':>6s}")
    for r in table:
        print(f"{r['c_vertical']:11.0f} {r['c_lateral']:10.0f} {r['return']:9.4f} "
              f"{r['carbody_vertical_rms_cms2']:9.3f} {r['carbody_lateral_rms_cms2']:8.3f} {r['failed']:6d}")
    print(f"best: c_vertical {best['c_vertical']:.0f} N s/m, c_lateral {best['c_lateral']:.0f} N s/m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
