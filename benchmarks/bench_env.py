"""Throughput of LimBridge-v0 against the bare solver kernel, per wheel-rail contact mode.

Zero action, whole passages (the train off and on the bridge), after compilation; each
figure is the median over ``--repeats`` passages, the kernel and the environment measured
alternately, and with several ``--contact`` modes the modes in turn within each repeat, so
that machine load affects all alike. ``--scenario paper``: paper fidelity (4 cars, 40 modes,
70 km/h); ``--scenario training``: the RL training scenario of agents/hyperparams (1 car,
8 modes, 50-90 km/h, AW0/AW2). Both at 100 Hz control with 10 physics steps. Prints a table
and writes logs/bench_env.json.

    .venv/bin/python benchmarks/bench_env.py [--repeats 5] [--envs 8 64]
        [--scenario paper|training] [--contact rigid hertz]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import limenv
from limenv.env import LimBridgeEnv, LimBridgeVectorEnv
from limenv.sim import BatchSimulator
from limenv.sim.contacts import CONTACT_MODES

# env keyword arguments of each benchmarked scenario (training: agents/hyperparams/*.yml)
SCENARIOS = {
    "paper": {},
    "training": {"n_cars": 1, "n_modes": 8, "speed_kmh": (50.0, 90.0), "load": ("AW0", "AW2")},
}


def kernel_passage(sim, steps: int, substeps: int) -> float:
    """Seconds for ``steps`` control steps of the bare ``BatchSimulator.step``."""
    for b in range(sim.size):
        sim.reset(b, np.random.default_rng(b))
    cur = np.ones((sim.size, sim.n_motors))
    act = np.zeros((sim.size, sim.n_actuators))
    out = np.zeros((sim.size, substeps, sim.layout.width))
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step(substeps, cur, act, out=out)
    return time.perf_counter() - t0


def env_passage(env, steps: int) -> float:
    """Seconds for ``steps`` control steps of a single environment (reset with seed 0, so
    that a sampled speed and load are the same passage every time; reset excluded)."""
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    t0 = time.perf_counter()
    for _ in range(steps):
        env.step(zero)
    return time.perf_counter() - t0


class SingleBench:
    """The bare kernel, the unwrapped env and gym.make's env of one configuration."""

    def __init__(self, kwargs: dict):
        self.env = LimBridgeEnv(**kwargs)
        self.env.reset(seed=0)
        self.steps = self.env.episode_steps - 1  # every step a full one (the last may be short)
        self.sub = self.env.config.substeps
        self.wrapped = gym.make(limenv.ENV_ID, **kwargs)
        self.kernel = BatchSimulator(self.env.batch.scenarios, parallel=False)
        self.times: dict[str, list[float]] = {"kernel": [], "env": [], "wrapped": []}
        kernel_passage(self.kernel, 20, self.sub)  # compile / warm up every path once
        env_passage(self.env, 20)
        env_passage(self.wrapped, 20)

    def repeat(self) -> None:
        self.times["kernel"].append(kernel_passage(self.kernel, self.steps, self.sub))
        self.times["env"].append(env_passage(self.env, self.steps))
        self.times["wrapped"].append(env_passage(self.wrapped, self.steps))

    def rows(self, contact: str) -> list[dict]:
        med = {k: statistics.median(t) for k, t in self.times.items()}
        n = self.steps
        return [
            {"contact": contact, "setup": "kernel, 1 passage", "envs": 1,
             "steps_per_s": n / med["kernel"]},
            {"contact": contact, "setup": "LimBridgeEnv (unwrapped)", "envs": 1,
             "steps_per_s": n / med["env"], "overhead": med["env"] / med["kernel"] - 1.0},
            {"contact": contact, "setup": "gym.make('LimBridge-v0')", "envs": 1,
             "steps_per_s": n / med["wrapped"], "overhead": med["wrapped"] / med["kernel"] - 1.0},
        ]


class VectorBench:
    """The native vector env of ``n`` sub-envs and the parallel kernel on as many passages."""

    def __init__(self, n: int, kwargs: dict, steps: int, substeps: int):
        self.n, self.steps, self.sub = n, steps, substeps
        self.venv = LimBridgeVectorEnv(n, **kwargs)
        self.kernel = BatchSimulator([self.venv.batch.scenarios[0]] * n, parallel=True)
        kernel_passage(self.kernel, 5, substeps)
        self.venv.reset(seed=0)
        zero = np.zeros(self.venv.action_space.shape, dtype=np.float32)
        for _ in range(5):
            self.venv.step(zero)
        self.times: dict[str, list[float]] = {"kernel": [], "env": []}

    def repeat(self) -> None:
        self.times["kernel"].append(kernel_passage(self.kernel, self.steps, self.sub))
        self.times["env"].append(env_passage(self.venv, self.steps))

    def rows(self, contact: str, single_rate: float) -> list[dict]:
        tk, te = (statistics.median(self.times[k]) for k in ("kernel", "env"))
        n, steps = self.n, self.steps
        return [{"contact": contact, "setup": f"kernel, {n} passages, parallel", "envs": n,
                 "steps_per_s": n * steps / tk},
                {"contact": contact, "setup": f"LimBridgeVectorEnv({n})", "envs": n,
                 "steps_per_s": n * steps / te, "overhead": te / tk - 1.0,
                 "speedup_vs_single_env": n * steps / te / single_rate}]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--envs", type=int, nargs="*", default=[8, 64])
    ap.add_argument("--scenario", choices=tuple(SCENARIOS), default="paper")
    ap.add_argument("--contact", nargs="+", choices=CONTACT_MODES, default=["rigid"],
                   help="wheel-rail contact modes, measured in turn (default rigid)")
    ap.add_argument("--out", default="logs/bench_env.json")
    args = ap.parse_args()

    base = SCENARIOS[args.scenario]
    singles = {c: SingleBench({**base, "contact": c}) for c in args.contact}
    for _ in range(args.repeats):
        for bench in singles.values():
            bench.repeat()
    rows = [r for c, bench in singles.items() for r in bench.rows(c)]
    for n in args.envs:
        vectors = {c: VectorBench(n, {**base, "contact": c}, singles[c].steps, singles[c].sub)
                   for c in args.contact}
        for _ in range(args.repeats):
            for bench in vectors.values():
                bench.repeat()
        for c, bench in vectors.items():
            single_rate = singles[c].steps / statistics.median(singles[c].times["env"])
            rows += bench.rows(c, single_rate)
    rows.sort(key=lambda r: args.contact.index(r["contact"]))

    print(f"{'contact':8s} {'setup':34s} {'envs':>5s} {'steps/s':>10s} {'overhead':>9s} "
          f"{'x single':>9s}")
    for r in rows:
        ov = f"{100 * r['overhead']:8.1f}%" if "overhead" in r else " " * 9
        sp = f"{r['speedup_vs_single_env']:8.2f}x" if "speedup_vs_single_env" in r else ""
        print(f"{r['contact']:8s} {r['setup']:34s} {r['envs']:5d} {r['steps_per_s']:10.0f} "
              f"{ov} {sp}")
    first = next(iter(singles.values()))
    report = {
        "config": {"scenario": args.scenario, "env_kwargs": base, "contact": args.contact,
                   "n_cars": first.env.config.scenario.n_cars,
                   "n_modes": first.env.batch.bridge.frequencies_hz.shape[0],
                   "coupled_modes": int(first.env.batch.shared.diag_a.shape[0]),
                   "substeps": first.sub, "ctrl_dt": first.env.config.ctrl_dt,
                   "steps": {c: b.steps for c, b in singles.items()},
                   "repeats": args.repeats, "action": "zero"},
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                    "load_average": os.getloadavg()},
        "results": rows,
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=2))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
