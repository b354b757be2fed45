"""Speed of the coupled solver: per step, per passage, against the dense twin, scaling.

Run ``python -m benchmarks.bench_solver`` (``--quick`` for a shorter run; ``--contact rigid
hertz creep`` measures the paper case with each wheel-rail contact, alternating, in CPU
time; ``--contact-only`` nothing else; ``--curve`` only the curved paper case against the
straight one for each mode of ``--contact``). Every figure is the median of repeats after
compilation, measured in this one process, so ratios compare like with like. Results are
printed and written to ``logs/bench_solver.json``."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from limenv.bridge import with_calibration
from limenv.sim import Scenario, Simulator
from limenv.sim.contacts import CONTACT_MODES

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))


def median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def passage(scenario: Scenario, repeats: int) -> dict:
    """Seconds per whole passage and microseconds per physics step."""
    sim = Simulator(scenario)
    sim.run(seed=1)  # compile and warm up
    sec = median_time(lambda: sim.run(seed=1), repeats)
    simulated = sim.n_steps * scenario.dt
    return {"seconds_per_passage": sec, "us_per_step": 1e6 * sec / sim.n_steps,
            "steps": sim.n_steps, "real_time_factor": simulated / sec}


def on_bridge_steps(scenario: Scenario, n: int, repeats: int,
                    timer=time.perf_counter) -> float:
    """Microseconds per step with the whole train on the bridge (the costliest steps), by
    ``timer`` (wall clock by default)."""
    sim = Simulator(scenario)
    lead = int((scenario.run_in + sim.batch.train_axle_span) / scenario.speed / scenario.dt)

    def go():
        sim.reset(1)
        sim.step(lead)
        t0 = timer()
        sim.step(n)
        return timer() - t0

    go()
    return 1e6 * float(np.median([go() for _ in range(repeats)])) / n


def dense_twin_ratio(n_steps: int, repeats: int) -> dict:
    """Kernel vs the dense full-matrix twin (tests/naive.py) over the same steps."""
    from naive import DenseTwin

    from limenv.sim import BatchSimulator

    sc = Scenario(run_in=2.0)
    batch = BatchSimulator([sc])
    currents = np.ones(batch.n_motors)
    act = np.zeros(batch.n_actuators)
    n_cars = sc.n_cars

    def kernel_run():
        batch.reset(0, np.random.default_rng(1))
        batch.step(n_steps, currents[None], act[None])

    def twin_run():
        batch.reset(0, np.random.default_rng(1))
        twin = DenseTwin(batch)
        for _ in range(n_steps):
            twin.step(currents, act.reshape(n_cars, -1))

    kernel_run()
    t_kernel = median_time(kernel_run, repeats)
    t_twin = median_time(twin_run, max(1, repeats // 2))
    return {"steps": n_steps, "kernel_us_per_step": 1e6 * t_kernel / n_steps,
            "twin_us_per_step": 1e6 * t_twin / n_steps, "speedup": t_twin / t_kernel}


def paper_sweep_wall() -> dict:
    """Wall time of the whole default ``limenv paper`` (18 passages, two workers),
    warm compilation cache, figures off."""
    cmd = [sys.executable, "-m", "limenv.cli", "paper", "--no-figures", "--json",
           "--out", tempfile.mkdtemp()]
    subprocess.run(cmd, check=True, capture_output=True)  # warm the cache
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return {"seconds": time.perf_counter() - t0, "passages": 18, "workers": 2}


def cold_start() -> dict:
    """Compilation of the kernels from an empty numba cache, in a fresh process."""
    code = ("import time; t=time.perf_counter(); from limenv.sim import Simulator, Scenario; "
            "s=Simulator(Scenario()); s.reset(1); s.step(1); print(time.perf_counter()-t)")
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                             text=True, env=env)
        cold = float(out.stdout.strip().splitlines()[-1])
        out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                             text=True, env=env)
        warm = float(out.stdout.strip().splitlines()[-1])
    return {"cold_seconds": cold, "warm_seconds": warm}


def scaling(repeats: int, quick: bool) -> dict:
    base = Scenario()
    calibrated = with_calibration(base.bridge)
    cars = [1, 2, 4, 8] if quick else [1, 2, 4, 8, 16]
    modes = [10, 20, 40, 80] if quick else [10, 20, 40, 80, 160]
    spans = [3, 10] if quick else [3, 10, 30]
    out: dict = {"cars": {}, "modes": {}, "spans": {}}
    for n in cars:
        out["cars"][n] = passage(replace(base, n_cars=n, bridge=calibrated), repeats)
    for n in modes:
        bridge = replace(calibrated, n_modes=n, elements_per_span=max(10, n // 6))
        out["modes"][n] = passage(replace(base, bridge=bridge), repeats)
    for n in spans:
        out["spans"][n] = passage(replace(base, bridge=replace(calibrated, n_spans=n)), repeats)
    return out


def _alternating(sims: dict, repeats: int) -> tuple[dict, dict]:
    """Per simulator of ``sims`` (any keys) the fixed-point passes per step of its seed-1
    passage (which also compiles it) and the CPU times of this thread of ``repeats`` runs of
    that passage, the simulators alternating within each repeat."""
    passes = {k: float(sim.run(seed=1)["lim_iters"].mean()) for k, sim in sims.items()}
    times: dict = {k: [] for k in sims}
    for _ in range(repeats):
        for k, sim in sims.items():
            t0 = time.thread_time()
            sim.run(seed=1)
            times[k].append(time.thread_time() - t0)
    return passes, times


def contact_modes(modes, repeats: int) -> dict:
    """The paper case with each wheel-rail contact mode, the modes alternating within each
    repeat. Timed by the CPU time of this thread (``time.thread_time``: what a free core
    gives, however loaded the machine), the median per mode; the ratios to the first mode
    as the median of the paired ratios of each repeat, and the fixed-point iterations per
    step."""
    sims = {mode: Simulator(Scenario(contact=mode)) for mode in modes}
    iters, times = _alternating(sims, repeats)
    first = modes[0]
    out = {}
    for mode, sim in sims.items():
        sec = float(np.median(times[mode]))
        ratio = float(np.median(np.array(times[mode]) / np.array(times[first])))
        out[mode] = {"passage": {"seconds_per_passage": sec,
                                 "us_per_step": 1e6 * sec / sim.n_steps,
                                 "steps": sim.n_steps,
                                 "real_time_factor": sim.n_steps * sim.scenario.dt / sec},
                     f"ratio_to_{first}": ratio, "iterations_per_step": iters[mode],
                     "on_bridge_us_per_step": on_bridge_steps(sim.scenario, 2000, repeats,
                                                              time.thread_time)}
    return out


def curve_modes(modes, repeats: int) -> dict:
    """``PAPER_CASE_CURVED`` (R = 300 m) against the same scenario on straight track, per
    contact mode: the four passages alternating within each repeat, CPU time of this thread,
    the median per passage, the curved/straight ratio per simulated second as the median of
    the paired ratios of each repeat, and the fixed-point passes per step."""
    import math

    from limenv.sim.presets import PAPER_CASE_CURVED

    sims = {}
    for mode in modes:
        curved = replace(PAPER_CASE_CURVED, contact=mode)
        sims[mode, "straight"] = Simulator(replace(curved, curve_radius=math.inf, cant=0.0,
                                                   transition=0.0))
        sims[mode, "curved"] = Simulator(curved)
    passes, times = _alternating(sims, repeats)
    out: dict = {}
    for mode in modes:
        per_s = {track: np.array(times[mode, track])
                 / (sims[mode, track].n_steps * sims[mode, track].scenario.dt)
                 for track in ("straight", "curved")}
        out[mode] = {track: {"passes_per_step": passes[mode, track],
                             "us_per_step": 1e6 * float(np.median(times[mode, track]))
                             / sims[mode, track].n_steps}
                     for track in ("straight", "curved")}
        out[mode]["curved_to_straight"] = float(np.median(per_s["curved"] / per_s["straight"]))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="fewer repeats and sizes")
    ap.add_argument("--out", default=str(ROOT / "logs" / "bench_solver.json"))
    ap.add_argument("--contact", nargs="+", default=["rigid"], choices=CONTACT_MODES,
                    help="wheel-rail contact modes of the paper case (default rigid)")
    ap.add_argument("--contact-only", action="store_true",
                    help="measure only the paper case per contact mode")
    ap.add_argument("--curve", action="store_true",
                    help="measure only the curved paper case (R = 300 m) against the straight "
                         "one per contact mode of --contact")
    args = ap.parse_args(argv)
    reps = 3 if args.quick else 5
    report = {"machine": {"cpus": os.cpu_count(), "load_avg": os.getloadavg()}}
    if args.curve:
        report["curve"] = curve_modes(args.contact, reps)
        for mode, r in report["curve"].items():
            cells = ", ".join(f"{track} {r[track]['us_per_step']:.1f} us/step "
                              f"{r[track]['passes_per_step']:.2f} passes/step"
                              for track in ("straight", "curved"))
            print(f"{mode}: {cells}; curved/straight x{r['curved_to_straight']:.2f}")
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(report, indent=2))
        return 0
    report["contact"] = contact_modes(args.contact, reps)
    for mode, r in report["contact"].items():
        ratio = r[f"ratio_to_{args.contact[0]}"]
        print(f"paper case, contact {mode}: {r['passage']['us_per_step']:.1f} us/step over the "
              f"passage (CPU), x{ratio:.2f} of {args.contact[0]}, "
              f"{r['iterations_per_step']:.2f} iterations/step, "
              f"{r['on_bridge_us_per_step']:.1f} us/step with the train on the bridge, "
              f"{r['passage']['seconds_per_passage']:.3f} s/passage")
    if args.contact_only:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(report, indent=2))
        return 0
    report["paper_case_passage"] = passage(Scenario(), reps)
    report["paper_case_on_bridge_us_per_step"] = on_bridge_steps(Scenario(), 2000, reps)
    report["dense_twin"] = dense_twin_ratio(200 if args.quick else 400, reps)
    report["scaling"] = scaling(max(1, reps - 2), args.quick)
    report["paper_sweep"] = paper_sweep_wall()
    report["compile"] = cold_start()
    report["machine"]["load_avg_end"] = os.getloadavg()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=2))
    p = report["paper_case_passage"]
    print(f"paper case (4 cars, 40 modes, 70 km/h): {p['us_per_step']:.1f} us/step over the "
          f"passage, {report['paper_case_on_bridge_us_per_step']:.1f} us/step with the train on "
          f"the bridge, {p['seconds_per_passage']:.3f} s/passage, real-time x"
          f"{p['real_time_factor']:.1f}")
    d = report["dense_twin"]
    print(f"dense twin: {d['twin_us_per_step']:.0f} us/step, kernel "
          f"{d['kernel_us_per_step']:.1f} us/step: speed-up x{d['speedup']:.0f}")
    for kind, rows in report["scaling"].items():
        cells = ", ".join(f"{k}: {v['us_per_step']:.1f} us" for k, v in rows.items())
        print(f"scaling with {kind}: {cells}")
    print(f"paper sweep (18 passages, 2 workers, warm cache): "
          f"{report['paper_sweep']['seconds']:.1f} s wall")
    c = report["compile"]
    print(f"start-up from an empty numba cache: {c['cold_seconds']:.1f} s "
          f"(warm cache: {c['warm_seconds']:.1f} s)")
    print(f"load average {report['machine']['load_avg']} -> {report['machine']['load_avg_end']}")
    print(f"written {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
