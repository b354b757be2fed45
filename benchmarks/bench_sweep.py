"""Sweep throughput: passages per second of the paper scenario on 1 and 2 workers.

The paper scenario (70 km/h, AW2, 4 cars, 40 modes, default irregularity) runs through the
local process pool (and with ``--dask`` a LocalCluster) after one warm-up round, so the
timings are steady state: workers started, kernels loaded from numba's cache, the bridge
built. Reports the median over repeats, the speed-up and the scaling efficiency
(rate with n workers / (n x rate with 1)), with the load average of the machine.

    .venv/bin/python -m benchmarks.bench_sweep [--repeats 3] [--per-worker 4] [--dask]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from pathlib import Path

from limenv.sweep import default_workers, open_backend, parse_sweep


def paper_tasks(seeds):
    spec = parse_sweep({"seeds": list(seeds), "parameters": {"speed_kmh": [70.0]},
                        "fixed": {"load": "AW2", "n_cars": 4, "n_modes": 40}})
    return spec.tasks()


def measure(scheduler: str, workers: int, repeats: int, per_worker: int) -> dict:
    n = per_worker * workers
    rates, loads = [], []
    seed = 1000
    with open_backend(scheduler, workers) as backend:
        warm = paper_tasks(range(seed, seed + 2 * workers))
        seed += 2 * workers
        assert all(r["status"] == "ok" for r in backend.run(warm))
        for _ in range(repeats):
            tasks = paper_tasks(range(seed, seed + n))
            seed += n
            t0 = time.perf_counter()
            rows = list(backend.run(tasks))
            wall = time.perf_counter() - t0
            assert len(rows) == n and all(r["status"] == "ok" for r in rows)
            rates.append(n / wall)
            loads.append(os.getloadavg()[0])
        description = backend.description
    return {"scheduler": scheduler, "workers": workers, "passages": n, "backend": description,
            "rates": rates, "median_passages_per_s": statistics.median(rates),
            "load_average_1min": loads}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--per-worker", type=int, default=4,
                        help="passages per worker and repeat (default 4)")
    parser.add_argument("--dask", action="store_true", help="also a dask LocalCluster")
    parser.add_argument("--out", default="logs/bench_sweep.json")
    args = parser.parse_args()

    load_before = os.getloadavg()
    results = []
    for scheduler in ("process", "dask") if args.dask else ("process",):
        base = None
        for workers in (1, 2):
            r = measure(scheduler, workers, args.repeats, args.per_worker)
            base = base or r["median_passages_per_s"]
            r["speedup"] = r["median_passages_per_s"] / base
            r["efficiency"] = r["speedup"] / workers
            results.append(r)
            print(f"{scheduler:8s} {workers} worker(s): {r['median_passages_per_s']:.3f} "
                  f"passages/s (median of {args.repeats} x {r['passages']}), speed-up "
                  f"{r['speedup']:.2f}x, efficiency {r['efficiency']:.0%}, 1-min load "
                  f"{', '.join(f'{x:.2f}' for x in r['load_average_1min'])}")
    report = {"benchmark": "sweep throughput, paper scenario (70 km/h, AW2, 4 cars, 40 modes)",
              "cores": default_workers(), "platform": platform.platform(),
              "load_average_before": load_before, "load_average_after": os.getloadavg(),
              "results": results}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=2))
    print(f"written {out}")


if __name__ == "__main__":
    main()
