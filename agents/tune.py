"""Gain searches of the classical controllers: ``python -m agents.tune``.

    python -m agents.tune                          # skyhook (control="suspension")
    python -m agents.tune --controller gap_pd      # gap PD (control="motor")
    python -m agents.tune --controller lqg         # the LQG's noise levels

A coordinate search on tuning seeds that the evaluation never uses: one gain at a time
over its grid, the others at the best values so far (skyhook: the vertical gain with no
lateral skyhook first, then the lateral gain at the best vertical one; gap PD: the
proportional gain at the default rate gain, then the rate gain; LQG: the track-noise
intensity, then the accelerometer noise of its Kalman filter). Each setting is scored
by the mean episode return (the environment's reward: comfort, gap, Q/P and actuator
effort) over every (seed, speed, load) passage; settings for which a passage terminated
are out. The car-body RMS accelerations and the gap deviation are reported next to it.
Too high a skyhook gain for the 100 Hz control step and the 10 ms actuator lag makes the
loop unstable (a limit cycle at the force limit, with a return far below passive), and
the return keeps rising up to that limit. A gain chosen there goes unstable under the
environment's own spread (spring and damper tolerances, sensor noise), so the feedback
gains (skyhook, gap PD) must keep a gain margin: a setting is admissible only if the same
setting with its searched gain times ``--gain-margin`` (default 1.25, about 2 dB) still
scores at least the return with that gain off and fails no passage (``margin_return``
and ``margin_ok`` in the table; ``--gain-margin 1`` turns the check off). The LQG's noise
levels are not gains and are not checked. Writes ``<controller>_search.csv`` in
``--out``; rerun it after a physics change.

``--task NAME`` (``limenv.env.tasks``) searches on the task's own tuning passages with its
grids (``TASK_GRIDS``) under the benchmark's one admissibility rule (``Admissibility``),
which applies to every controller alike, classical or learned, in place of the gain
margin: a setting is admissible only if, on the task's tuning passages with the spread
of service (``limenv.env.tasks.ROBUSTNESS``: the data-sheet sensor noise, the payload and
the suspension drawn per episode; load AW2, from which the payload is drawn), it fails
no passage and scores at least passive's return on each (``admissible`` and
``robust_below_passive`` in the table); among the admissible settings the highest mean
return on the task's tuning passages wins. The service task holds that spread already:
its rule's passages are its own.
"""

from __future__ import annotations

import argparse
import csv
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from agents.controllers import GAP_KD, controller_class
from agents.rollout import make_env, passage

TUNE_SEEDS = (30000, 30001)  # disjoint from training streams and evaluation seeds
VERTICAL_GAINS = (0.0, 60e3, 120e3, 180e3, 210e3, 240e3, 270e3, 300e3, 330e3,
                  360e3)  # [N s/m]
LATERAL_GAINS = (0.0, 80e3, 160e3, 240e3, 320e3, 400e3, 480e3, 560e3, 640e3, 960e3,
                 1.28e6, 2.56e6)  # [N s/m]
GAP_KP = (0.0, 5.0, 10.0, 20.0, 40.0, 80.0, 160.0)  # [1/m]
GAP_KD_GRID = (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0)  # [s/m]
TRACK_INTENSITY = (1e-3, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0)  # LQG track random walk [m/sqrt(s)]
ACCELEROMETER = (3e-4, 1e-3, 3e-3, 0.01, 0.03, 0.1)  # LQG accelerometer noise [m/s^2]
# controller -> (control mode, starting settings, stages: (gain, grid) searched in order)
SEARCHES = {
    "skyhook": ("suspension", {"c_lateral": 0.0},
                (("c_vertical", VERTICAL_GAINS), ("c_lateral", LATERAL_GAINS))),
    "gap_pd": ("motor", {"kd": GAP_KD}, (("kp", GAP_KP), ("kd", GAP_KD_GRID))),
    "lqg": ("suspension", {"accelerometer": 0.01},
            (("track_intensity", TRACK_INTENSITY), ("accelerometer", ACCELEROMETER))),
}
# per task: the grids that replace the defaults (the service task's sensor delay puts the
# stability limits far lower, so its grids are finer at low gains)
SERVICE_GRIDS = {"c_vertical": (0.0, 15e3, 30e3, 45e3, 60e3, 80e3, 100e3, 120e3, 150e3,
                               180e3, 240e3),
                "c_lateral": (0.0, 20e3, 40e3, 60e3, 80e3, 120e3, 160e3, 240e3, 320e3,
                              480e3),
                "kd": (0.0, 0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0)}
# the nominal task keeps the first round's grids; the curve task has the service task's
# sensors, delay and actuators
TASK_GRIDS = {"service": SERVICE_GRIDS, "curve": SERVICE_GRIDS}
CURVING_GAINS = (0.0, 1e5, 1.5e5, 2e5, 2.5e5, 3e5, 4e5, 6e5)  # skyhook curving_gain [N m]
# per task: stages searched after the controller's own (the curve task: the skyhook's
# curving force, zero on straight track)
TASK_STAGES = {"curve": {"skyhook": (("curving_gain", CURVING_GAINS),)}}
# the task searches start every gain off but the first searched one (the first round's gap
# PD search started at its rate gain 2 s/m, which no service passage admits)
TASK_START = {"gap_pd": {"kd": 0.0}}
GAIN_MARGIN = 1.25  # admissible gains stay sound at this multiple (gain margin, ~2 dB)
MARGIN_CHECKED = ("c_vertical", "c_lateral", "kp", "kd")  # the feedback gains
REPORTED = ("return", "carbody_vertical_rms_cms2", "carbody_lateral_rms_cms2",
            "gap_deviation_max_mm")


def build(name: str, env, gains: dict):
    """The controller ``name`` for ``env`` with the searched settings."""
    if name == "lqg":
        from agents.lqr import NoiseModel

        return controller_class(name).for_env(env, noise=NoiseModel(**gains))
    return controller_class(name).for_env(env, **gains)


def _score(task) -> dict:
    env_kwargs, name, gains, seed, speed, load = task
    env = make_env(env_kwargs, speed, load)
    row = passage(env, build(name, env, gains), seed)
    env.close()
    return {**gains, "seed": seed, "speed_kmh": speed, "load": load,
            "failed": float(row["terminated"]), **{k: row[k] for k in REPORTED}}


def _passages(pool, env_kwargs, name, settings, seeds, speeds, loads) -> list[dict]:
    tasks = [(env_kwargs, name, g, s, v, lo) for g in settings for s in seeds
             for v in speeds for lo in loads]
    return list(pool.map(_score, tasks))


def _evaluate(pool, env_kwargs, name, settings, seeds, speeds, loads,
              per: list | None = None) -> list[dict]:
    """Per setting the means over its passages (``per``: their rows, filled in here)."""
    per = [] if per is None else per
    per += _passages(pool, env_kwargs, name, settings, seeds, speeds, loads)
    out = []
    for g in settings:
        sel = [r for r in per if all(r[k] == x for k, x in g.items())]
        out.append({**g, **{k: float(np.mean([r[k] for r in sel])) for k in REPORTED},
                    "failed": int(sum(r["failed"] for r in sel))})
    return out


class Admissibility:
    """The benchmark's admissibility rule on the tuning passages of a task with the spread
    of service (``limenv.env.tasks.ROBUSTNESS``; load AW2, the payload drawn): a setting
    is admissible when it fails none of them and scores at least passive's return on
    every one. ``check(pool, name, settings)`` -> per setting the number of passages it
    failed or scored below passive on (0: admissible)."""

    def __init__(self, pool, env_kwargs: dict, tune_seeds, tune_speeds):
        from limenv.env.tasks import ROBUSTNESS

        self.env_kwargs = {**env_kwargs, **ROBUSTNESS}
        self.passages = (tuple(tune_seeds), tuple(tune_speeds), (ROBUSTNESS["load"],))
        rows = _passages(pool, self.env_kwargs, "passive", [{}], *self.passages)
        self.passive = {self.key(r): r["return"] for r in rows}

    @staticmethod
    def key(row: dict) -> tuple:
        return row["seed"], row["speed_kmh"], row["load"]

    def same(self, env_kwargs: dict, seeds, speeds, loads) -> bool:
        """Whether the passages of a search are this rule's own."""
        from limenv.env import EnvConfig

        return ((tuple(seeds), tuple(speeds), tuple(loads)) == self.passages
                and EnvConfig.from_kwargs(env_kwargs) == EnvConfig.from_kwargs(self.env_kwargs))

    def check(self, pool, name: str, settings: list[dict], per=None) -> list[int]:
        """Passages each setting failed or scored below passive on; ``per``: the rows of
        these passages where they ran already."""
        if per is None:
            per = _passages(pool, self.env_kwargs, name, settings, *self.passages)
        return [int(sum(r["failed"] or r["return"] < self.passive[self.key(r)]
                        for r in per if all(r[k] == x for k, x in g.items())))
                for g in settings]


def _best(scores: list[dict]) -> dict:
    """Highest mean return among the settings with no failed passage and, where the
    gain margin was checked, sound at the margin (``margin_ok``), and admissible where
    the admissibility rule was checked (``admissible``); a ``ValueError`` when none is."""
    ok = [r for r in scores if not r["failed"] and r.get("margin_ok", 1)
          and r.get("admissible", 1)]
    if not ok:
        raise ValueError("no setting of the search is admissible (each failed a passage, "
                         "was unsound at the gain margin or below passive on an "
                         "admissibility passage); start the search with the gains off")
    return max(ok, key=lambda r: r["return"])


def mark_margin(rows: list[dict], probes: list, off: dict) -> None:
    """Set ``margin_return`` and ``margin_ok`` of each row of a stage from its probe (the
    same setting with the searched gain times the margin; None for the row with the gain
    off, which needs none): sound when the probe fails no passage and scores at least
    ``off``, the stage's setting with the gain off. A row checked in an earlier stage
    stays sound only if it is sound in this one too; ``margin_return`` is the latest
    probe's return."""
    for row, probe in zip(rows, probes, strict=True):
        if probe is None:
            row["margin_return"], ok = row["return"], 1
        else:
            row["margin_return"] = probe["return"]
            ok = int(not probe["failed"] and probe["return"] >= off["return"])
        row["margin_ok"] = min(row.get("margin_ok", 1), ok)  # sound on every gain checked


def task_search(task: str, controller: str = "skyhook", env_kwargs: dict | None = None,
                workers: int = 2) -> tuple[list[dict], dict]:
    """The search of ``controller`` on the task ``task``: its tuning passages and grids,
    no gain margin, the admissibility rule (``ADMISSIBILITY``) instead."""
    from limenv.env.tasks import get_task

    t = get_task(task)
    control, start, stages = SEARCHES[controller]
    grids = TASK_GRIDS.get(task, {})
    stages = tuple((gain, grids.get(gain, grid)) for gain, grid in stages)
    extra = TASK_STAGES.get(task, {}).get(controller, ())
    stages += extra
    # the task's own stages start off too (their grids' first value), so that every row
    # of the table names them
    start = {**SEARCHES[controller][1], **TASK_START.get(controller, {}),
             **{gain: grid[0] for gain, grid in extra}}
    return search({"task": task, **(env_kwargs or {})}, controller, t.tune_seeds,
                  t.tune_speeds, t.tune_loads, workers, gain_margin=1.0,
                  admissibility=True, stages=stages, start=start)


def search(env_kwargs: dict, controller: str = "skyhook", seeds=TUNE_SEEDS,
           speeds=(60.0, 80.0), loads=("AW2", "AW0"), workers: int = 2,
           gain_margin: float = GAIN_MARGIN, admissibility: bool = False,
           stages: tuple | None = None, start: dict | None = None
           ) -> tuple[list[dict], dict]:
    """Score table of the coordinate search and the chosen settings; ``admissibility``:
    every setting also checked by the admissibility rule (``Admissibility``) on the
    searched scenario and speeds with the spread of service; ``stages``, ``start``: the
    searched (gain, grid)
    pairs and the starting settings in place of ``SEARCHES``'s."""
    if not (isinstance(gain_margin, int | float) and gain_margin >= 1.0):
        raise ValueError(f"gain_margin must be a number >= 1, got {gain_margin!r}")
    control, own_start, own = SEARCHES[controller]
    stages = own if stages is None else stages
    start = own_start if start is None else start
    env_kwargs = {**env_kwargs, "control": env_kwargs.get("control", control)}
    best = dict(start)
    table: list[dict] = []
    with ProcessPoolExecutor(max_workers=workers) as pool:
        rule = Admissibility(pool, env_kwargs, seeds, speeds) if admissibility else None
        for gain, grid in stages:
            checked = gain in MARGIN_CHECKED and gain_margin > 1.0
            if checked and grid[0] != 0.0:
                raise ValueError(f"the grid of {gain} must start at 0 (the gain off), "
                                 f"got {grid[0]!r}")
            settings = [{**best, gain: x} for x in grid
                        if not (table and {**best, gain: x} == best)]  # scored already
            # the best so far, scored in an earlier stage, is checked on this stage's gain
            carried = [r for r in table if checked and gain in best
                       and {k: r[k] for k in best} == best]
            checked_settings = settings + [dict(best)] * len(carried)
            probes = [{**g, gain: g[gain] * gain_margin} for g in checked_settings
                      if checked and g[gain] != 0.0]
            per: list[dict] = []
            scored = _evaluate(pool, env_kwargs, controller, settings + probes, seeds,
                               speeds, loads, per)
            rows, probed = scored[:len(settings)], iter(scored[len(settings):])
            if rule is not None:
                own = per if rule.same(env_kwargs, seeds, speeds, loads) else None
                for row, bad in zip(rows, rule.check(pool, controller, settings, own),
                                    strict=True):
                    row["robust_below_passive"] = bad
                    row["admissible"] = int(bad == 0)
            table += rows
            if checked:
                off = next(r for r in table if all(r[k] == v for k, v in best.items()
                                                   if k != gain) and r[gain] == 0.0)
                mark_margin(rows + carried, [next(probed) if g[gain] != 0.0 else None
                                             for g in checked_settings], off)
            chosen = _best(table)
            best = {k: chosen[k] for k in best | {gain: None}}
    for r in table:
        r.setdefault("margin_return", float("nan"))
        r.setdefault("margin_ok", 1)
    return table, best


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m agents.tune", description=__doc__.splitlines()[0])
    p.add_argument("--controller", choices=tuple(SEARCHES), default="skyhook")
    p.add_argument("--env-kwargs", type=json.loads, default=None,
                   help="JSON keyword arguments of LimBridge-v0 (default the training "
                        "scenario, with --task the task's)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--gain-margin", type=float, default=GAIN_MARGIN,
                   help="feedback gains must stay sound at this multiple (1: no check)")
    p.add_argument("--out", type=Path, default=Path("logs") / "tune")
    p.add_argument("--task", default=None,
                   help="search on this task's tuning passages and grids under the "
                        "admissibility rule (limenv.env.tasks; --env-kwargs then only "
                        "overrides the task, --gain-margin is not used)")
    args = p.parse_args(argv)
    if args.task is not None:
        table, best = task_search(args.task, args.controller, args.env_kwargs,
                                  workers=args.workers)
    else:
        table, best = search({"n_cars": 1, "n_modes": 8} if args.env_kwargs is None
                             else args.env_kwargs, args.controller, workers=args.workers,
                             gain_margin=args.gain_margin)
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / f"{args.controller}_search.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(table[0]))
        writer.writeheader()
        writer.writerows(table)
    flags = tuple(k for k in ("failed", "margin_ok", "robust_below_passive", "admissible")
                  if k in table[0])
    values = [k for k in table[0] if k not in flags]
    width = {k: max(10, len(k)) + 2 for k in table[0]}
    print("".join(f"{k:>{width[k]}s}" for k in (*values, *flags)))
    for r in table:
        print("".join(f"{r[k]:{width[k]}.6g}" for k in values)
              + "".join(f"{r[k]:{width[k]}d}" for k in flags))
    print("best: " + ", ".join(f"{k} = {v:g}" for k, v in best.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
