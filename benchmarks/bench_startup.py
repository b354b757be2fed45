"""Start-up times: imports, ``gym.make`` + ``reset``, a warm ``limenv simulate`` against the
import of numpy, scipy.linalg and numba, and the bridge build with and without its disk cache.

Every figure is the median of ``--repeats`` fresh processes (wall clock around the whole
process), after one unmeasured warm-up run of each (numba kernels and the bridge cache warm);
the simulate/import pair runs alternately and its ratio is the median of the per-pair ratios,
so that machine load moves both alike. The bridge builds run in fresh processes too: with
the cache switched off (``LIMENV_BRIDGE_CACHE=0``, every eigenproblem solved) and with a warm
cache in a scratch folder. Prints a table and writes logs/bench_startup.json.

    .venv/bin/python -m benchmarks.bench_startup [--repeats 7]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable
SIMULATE = [PY, "-m", "limenv.cli", "simulate", "--cars", "1", "--modes", "8", "--json"]
YARDSTICK = [PY, "-c", "import numpy, scipy.linalg, numba"]
IMPORT_ENV = [PY, "-c", "import limenv.env"]
# seconds inside the process from before gym.make to after reset (limenv.env imported before)
MAKE_RESET = [PY, "-c", (
    "import time, gymnasium as gym, limenv, limenv.env\n"
    "t = time.perf_counter(); env = gym.make('LimBridge-v0'); env.reset(seed=0)\n"
    "print(time.perf_counter() - t)")]
# seconds of build_bridge(BridgeConfig(n_modes=8)) inside the process
BUILD = [PY, "-c", (
    "import time; from limenv.bridge import BridgeConfig, build_bridge\n"
    "t = time.perf_counter(); build_bridge(BridgeConfig(n_modes=8))\n"
    "print(time.perf_counter() - t)")]


def wall(cmd: list[str], env: dict | None = None) -> tuple[float, str]:
    """Wall seconds of the whole process and its stdout."""
    t0 = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, cwd=ROOT, env=env)
    return time.perf_counter() - t0, out.stdout


def median_of(cmd: list[str], repeats: int, env: dict | None = None,
              inner: bool = False) -> float:
    """Median wall seconds (``inner``: of the figure the process prints) of ``repeats``
    runs after a warm-up."""
    wall(cmd, env)
    runs = [wall(cmd, env) for _ in range(repeats)]
    return statistics.median(float(o.split()[-1]) if inner else w for w, o in runs)


def paired(a: list[str], b: list[str], repeats: int) -> dict:
    """Medians of ``a`` and ``b`` run alternately, and the median of the ratios a/b."""
    wall(a)
    wall(b)
    ta, tb = [], []
    for _ in range(repeats):
        ta.append(wall(a)[0])
        tb.append(wall(b)[0])
    return {"a_s": statistics.median(ta), "b_s": statistics.median(tb),
            "ratio": statistics.median(x / y for x, y in zip(ta, tb, strict=True))}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="runs per figure (default 7)")
    args = parser.parse_args(argv)
    n = args.repeats
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    os.environ.update(env)
    load0 = os.getloadavg()[0]
    sim = paired(SIMULATE, YARDSTICK, n)
    res = {
        "import limenv.env s": median_of(IMPORT_ENV, n),
        "gym.make + reset s (in process)": median_of(MAKE_RESET, n, inner=True),
        "limenv simulate --cars 1 --modes 8 --json s": sim["a_s"],
        "import numpy, scipy.linalg, numba s": sim["b_s"],
        "simulate / import ratio (median of pairs)": sim["ratio"],
    }
    with tempfile.TemporaryDirectory() as scratch:
        off = {**env, "LIMENV_BRIDGE_CACHE": "0"}
        warm = {**env, "LIMENV_CACHE_DIR": scratch, "LIMENV_BRIDGE_CACHE": "1"}
        res["bridge build s, cache off"] = median_of(BUILD, n, off, inner=True)
        res["bridge build s, cache warm"] = median_of(BUILD, n, warm, inner=True)
    res["load average (start, end)"] = [round(load0, 2), round(os.getloadavg()[0], 2)]
    width = max(map(len, res))
    for k, v in res.items():
        print(f"{k:<{width}}  {v if isinstance(v, list) else f'{v:.3f}'}")
    out = ROOT / "logs" / "bench_startup.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps({"machine": platform.processor() or platform.machine(),
                               "cores": os.cpu_count(), "repeats": n, "results": res},
                              indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
