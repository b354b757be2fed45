"""Compare controllers on held-out passages: ``python -m agents.evaluate``.

    python -m agents.evaluate                                   # paper train, classical
    python -m agents.evaluate --model logs/ppo_suspension_s0_... # + a trained model

Every controller (passive, the classical ones of the control mode, each ``--model`` run
folder) runs one passage per (seed, speed, load case) through ``gym.make("LimBridge-v0")``
with no step cut-off. The scenario is the models' training scenario (they only fit its
observations; all models must share it) or ``--env-kwargs`` (default: the paper train).

The table gives, per load case and controller: mean return; car-body vertical and lateral
acceleration RMS (on the bridge, all car-body points; mean over passages) and maxima;
Sperling indices (mean); Q/P and dP/P maxima; gap deviation (max, RMS); deck responses
(maxima); actuator effort (RMS force, mean squared action); and the change against
passive in %. Maxima are taken over the passages, as ``limenv paper`` does, so the passive
row's maxima equal that command's for the same seeds and speeds. Writes
``evaluation_passages.csv``, ``evaluation_table.csv`` and ``evaluation_table.txt`` in
``--out``.

``--json`` prints (and writes as ``evaluation_summary.json``) the statistics RL papers
report instead of the table (``json_summary``): per controller, for the return, the
car-body RMS accelerations, the Sperling indices, the Q/P and dP/P maxima and the gap
range, the interquartile mean over the passages with its 95 % stratified-bootstrap
interval (``agents.stats``). Run folders of several training seeds of one configuration
(``<algo>_<task>_s<seed>``) count as runs of one controller.

``--passages CSV`` adds the controllers of an earlier evaluation of the same passages
(its ``evaluation_passages.csv``; checked through the passive passages, which must
agree to 1e-9 relative) without running them again: a new controller joins a published comparison.
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from agents.rollout import make_env, passage

EVAL_SEEDS = (20000, 20001, 20002)  # held out: training, evaluation callback and tuning use others
EVAL_SPEEDS = (50.0, 60.0, 70.0, 80.0, 90.0)  # [km/h]
EVAL_LOADS = ("AW2", "AW0")
SCENARIO_KEYS_SET_PER_PASSAGE = ("speed_kmh", "load")
PASSIVE_RTOL = 1e-9  # passive returns of joined evaluations agree to this (merge_passages)

# (column, label, aggregation over passages)
METRICS = (
    ("return", "return (reward sum)", "mean"),
    ("carbody_vertical_rms_cms2", "car-body vertical RMS [cm/s2]", "mean"),
    ("carbody_lateral_rms_cms2", "car-body lateral RMS [cm/s2]", "mean"),
    ("carbody_vertical_acceleration_cms2", "car-body vertical max [cm/s2]", "max"),
    ("carbody_lateral_acceleration_cms2", "car-body lateral max [cm/s2]", "max"),
    ("sperling_vertical", "Sperling vertical", "mean"),
    ("sperling_lateral", "Sperling lateral", "mean"),
    ("derailment_factor", "Q/P max", "max"),
    ("offload_factor", "dP/P max", "max"),
    ("gap_deviation_max_mm", "gap deviation max [mm]", "max"),
    ("gap_deviation_rms_mm", "gap deviation RMS [mm]", "mean"),
    ("deck_vertical_displacement_mm", "deck vertical displacement max [mm]", "max"),
    ("deck_lateral_displacement_mm", "deck lateral displacement max [mm]", "max"),
    ("deck_vertical_acceleration_cms2", "deck vertical acceleration max [cm/s2]", "max"),
    ("deck_lateral_acceleration_cms2", "deck lateral acceleration max [cm/s2]", "max"),
    ("actuator_force_rms_kN", "actuator force RMS [kN]", "mean"),
    ("action_ms", "mean squared action", "mean"),
)


def build_controller(spec: tuple, env):
    """A controller for ``env`` from its picklable spec: ("classical", name), ("classical",
    name, task) (the task's gains, ``agents.controllers.TASK_GAINS``) or ("model",
    run_dir, which)."""
    from agents.controllers import controller_class, task_gains

    if spec[0] == "classical":
        task = spec[2] if len(spec) > 2 else None
        return controller_class(spec[1]).for_env(env, **task_gains(task, spec[1]))
    from agents.policy import TrainedPolicy

    return TrainedPolicy.load(spec[1], spec[2])


def _task(task) -> list[dict]:
    name, spec, env_kwargs, speed, load, seeds = task
    import torch

    from agents.controllers import controller_class

    torch.set_num_threads(1)
    if spec[0] == "classical":  # what the controller needs in the observation
        env_kwargs = {**env_kwargs, **getattr(controller_class(spec[1]), "ENV_KWARGS", {})}
    env = make_env(env_kwargs, speed, load)
    ctrl = build_controller(spec, env)
    rows = []
    for seed in seeds:
        row = passage(env, ctrl, seed)
        row["controller"] = name
        rows.append(row)
    env.close()
    return rows


def run_passages(controllers: dict[str, tuple], env_kwargs: dict, seeds=EVAL_SEEDS,
                 speeds=EVAL_SPEEDS, loads=EVAL_LOADS, workers: int = 2,
                 progress: bool = True) -> list[dict]:
    """Summary rows of every (controller, load, speed, seed) passage, in that order."""
    tasks = [(name, spec, env_kwargs, v, lo, tuple(seeds)) for name, spec in controllers.items()
             for lo in loads for v in speeds]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(tasks), desc="evaluation", unit="task")
    rows: list[dict] = []
    if workers == 1:
        results = map(_task, tasks)
        for r in results:
            rows.extend(r)
            if bar:
                bar.update(1)
    else:
        with ProcessPoolExecutor(max_workers=min(workers, len(tasks))) as pool:
            for r in pool.map(_task, tasks):
                rows.extend(r)
                if bar:
                    bar.update(1)
    if bar:
        bar.close()
    return rows


def summarize(rows: list[dict]) -> list[dict]:
    """One row per (load, controller): the METRICS aggregated over the passages, and each
    one's change against passive of the same load in % (``<metric>_pct``)."""
    out = []
    loads = list(dict.fromkeys(r["load"] for r in rows))
    names = list(dict.fromkeys(r["controller"] for r in rows))
    for load in loads:
        block = {}
        for name in names:
            sel = [r for r in rows if r["load"] == load and r["controller"] == name]
            agg = {"load": load, "controller": name, "passages": len(sel)}
            for key, _, how in METRICS:
                values = [r[key] for r in sel]
                agg[key] = float(max(values) if how == "max" else np.mean(values))
            block[name] = agg
        base = block.get("passive")
        for name in names:
            agg = block[name]
            for key, _, _ in METRICS:
                agg[f"{key}_pct"] = _pct(agg[key], base[key]) if base else float("nan")
            out.append(agg)
    return out


# the JSON summary (``--json``): output key -> passage-row column; each is taken per passage
# (maxima are the passage's own), then aggregated over the runs and cases
JSON_METRICS = {
    "return": "return",
    "carbody_vertical_rms_cms2": "carbody_vertical_rms_cms2",
    "carbody_lateral_rms_cms2": "carbody_lateral_rms_cms2",
    "sperling_vertical": "sperling_vertical",
    "sperling_lateral": "sperling_lateral",
    "qp_max": "derailment_factor",
    "dpp_max": "offload_factor",
    "gap_range_mm": "gap_range_mm",
}
RUN_SEED = re.compile(r"^(?P<group>.+)_s(?P<seed>\d+)(?:_\d{8}-\d{6})?$")


def controller_group(name: str) -> str:
    """The group of a controller: a run folder ``<algo>_<task>_s<seed>[_<time>]`` belongs
    to ``<algo>_<task>`` (its training seeds are runs of one controller); other names
    are their own group."""
    m = RUN_SEED.match(name)
    return m.group("group") if m else name


def score_matrix(rows: list[dict], column: str) -> np.ndarray:
    """(runs, cases) of one controller's passages: a run is a (training seed, evaluation
    seed) pair, a case a (load, speed) pair (the bootstrap's strata)."""
    runs = list(dict.fromkeys((r["controller"], r["seed"]) for r in rows))
    cases = list(dict.fromkeys((r["load"], r["speed_kmh"]) for r in rows))
    out = np.full((len(runs), len(cases)), np.nan)
    for r in rows:
        out[runs.index((r["controller"], r["seed"])),
            cases.index((r["load"], r["speed_kmh"]))] = r[column]
    if np.isnan(out).any():
        raise ValueError(f"the passages of {rows[0]['controller']!r} do not cover every "
                         "(run, case) pair")
    return out


def json_summary(rows: list[dict], reps: int = 2000) -> dict:
    """Per controller group: each ``JSON_METRICS`` entry's interquartile mean with its 95 %
    stratified-bootstrap interval (runs resampled within each case), the mean, the
    extreme value and the number of runs and cases; pooled over the load cases and per
    load case (``by_load``)."""
    from agents.stats import interval_estimate, iqm

    def block(sel: list[dict]) -> dict:
        out = {}
        for key, column in JSON_METRICS.items():
            s = score_matrix(sel, column)
            est = interval_estimate(s, iqm, reps=reps)
            extreme = float(s.min() if key == "return" else s.max())
            out[key] = {"iqm": est["value"], "ci95": [est["ci_low"], est["ci_high"]],
                        "mean": float(s.mean()), "worst": extreme,
                        "runs": s.shape[0], "cases": s.shape[1]}
        return out

    groups: dict[str, list[dict]] = {}
    for r in rows:
        groups.setdefault(controller_group(r["controller"]), []).append(r)
    result = {}
    for name, sel in groups.items():
        entry = block(sel)
        entry["by_load"] = {lo: block([r for r in sel if r["load"] == lo])
                            for lo in dict.fromkeys(r["load"] for r in sel)}
        result[name] = entry
    return {"controllers": result}


def markdown_table(summary: dict, load: str | None = None) -> str:
    """``json_summary``'s IQM and 95 % interval per metric (rows) and controller (columns),
    pooled or of one load case."""
    ctrls = summary["controllers"]
    names = list(ctrls)
    lines = ["| IQM [95 % CI] | " + " | ".join(names) + " |",
             "|---|" + "---:|" * len(names)]
    for key in JSON_METRICS:
        cells = []
        for name in names:
            e = ctrls[name] if load is None else ctrls[name]["by_load"][load]
            lo, hi = e[key]["ci95"]
            cells.append(f"{e[key]['iqm']:.3g} [{lo:.3g}, {hi:.3g}]")
        lines.append(f"| {key} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def normalized_scores(rows: list[dict], column: str = "return") -> dict[str, np.ndarray]:
    """Per controller group (``controller_group``), (runs, cases) of the share of passive's
    cost the controller removes on the same passage, ``1 - value / passive value`` (1: no
    cost left, 0: passive, < 0: worse than passive): scores comparable across speeds and
    loads, as performance profiles need."""
    passive = {(r["load"], r["speed_kmh"], r["seed"]): r[column] for r in rows
               if r["controller"] == "passive"}
    if not passive:
        raise ValueError("normalized scores need the passive passages")
    groups: dict[str, list[dict]] = {}
    for r in rows:
        if r["controller"] != "passive":
            base = passive[(r["load"], r["speed_kmh"], r["seed"])]
            scored = {**r, "score": 1.0 - r[column] / base}
            groups.setdefault(controller_group(r["controller"]), []).append(scored)
    return {name: score_matrix(sel, "score") for name, sel in groups.items()}


def profile_figure(rows: list[dict], path: Path, column: str = "return") -> Path:
    """Performance-profile figure of ``normalized_scores``: the fraction of runs whose
    share of passive's cost removed exceeds tau, with 95 % bootstrap bands."""
    from agents.stats import performance_profile, plot_performance_profiles

    scores = normalized_scores(rows, column)
    taus = np.linspace(min(0.0, min(s.min() for s in scores.values())), 1.0, 101)
    profiles = {name: performance_profile(s, taus) for name, s in scores.items()}
    label = "share of passive's cost removed" if column == "return" else \
        f"reduction of {column} against passive"
    return plot_performance_profiles(profiles, taus, path, xlabel=f"{label}, tau")


def _pct(value: float, base: float) -> float:
    """Change against ``base`` in % (NaN where passive is 0, e.g. actuator effort)."""
    if abs(base) < 1e-12:
        return float("nan")
    return 100.0 * (value - base) / abs(base)


def format_table(table: list[dict]) -> str:
    """Metric rows x controller columns per load case: ``value (change %)``."""
    lines = []
    for load in dict.fromkeys(r["load"] for r in table):
        block = [r for r in table if r["load"] == load]
        title = f"load {load} ({block[0]['passages']} passages each)"
        head = f"{title:40s}" + "".join(f"{r['controller'][:26]:>28s}" for r in block)
        lines += [head, "-" * len(head)]
        for key, label, _ in METRICS:
            cells = ""
            for r in block:
                pct = r[f"{key}_pct"]
                shown = r["controller"] != "passive" and np.isfinite(pct)
                tail = f" ({pct:+.1f}%)" if shown else ""
                cells += f"{_fmt(r[key]) + tail:>28s}"
            lines.append(f"{label:40s}{cells}")
        lines.append("")
    lines.append("(x%): change against passive, relative to |passive| (return: + is better)")
    return "\n".join(lines)


def _fmt(x: float) -> str:
    return f"{x:.4g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.2e}"


def write(rows: list[dict], table: list[dict], out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "evaluation_passages.csv", out / "evaluation_table.csv",
             out / "evaluation_table.txt"]
    for path, data in zip(paths[:2], (rows, table), strict=True):
        with open(path, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(data[0]))
            writer.writeheader()
            writer.writerows(data)
    paths[2].write_text(format_table(table) + "\n")
    return paths


def _cell(text: str):
    """A value of ``evaluation_passages.csv`` as ``run_passages`` gave it."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return {"True": True, "False": False}.get(text, text)


def read_passages(path: Path) -> list[dict]:
    """The passage rows of an earlier evaluation (its ``evaluation_passages.csv``)."""
    with open(path, newline="") as fh:
        rows = [{k: _cell(v) for k, v in r.items()} for r in csv.DictReader(fh)]
    if not rows or "controller" not in rows[0]:
        raise SystemExit(f"--passages {path}: not an evaluation_passages.csv of "
                         "agents.evaluate")
    return rows


def merge_passages(rows: list[dict], earlier: dict[Path, list[dict]]) -> list[dict]:
    """This evaluation's rows and the earlier evaluations' controllers that it did not run
    itself. An earlier file must hold the same passages: its passive passages equal this
    evaluation's, (load, speed, seed) for (load, speed, seed), to ``PASSIVE_RTOL`` (the
    simulation is deterministic; the tolerance leaves room for another machine's
    floating-point contractions, while another scenario, seed, speed or version of the
    physics changes the passive returns far more)."""
    def passive_of(sel):
        return {(r["load"], float(r["speed_kmh"]), int(r["seed"])): r["return"] for r in sel
                if r["controller"] == "passive"}

    ours = passive_of(rows)
    names = {r["controller"] for r in rows}
    merged = list(rows)
    for path, sel in earlier.items():
        theirs = passive_of(sel)
        if theirs.keys() != ours.keys():
            raise SystemExit(f"--passages {path}: its passages (load, speed, seed) "
                             f"{sorted(theirs)} are not this evaluation's {sorted(ours)}")
        off = [k for k in ours
               if not abs(theirs[k] - ours[k]) <= PASSIVE_RTOL * abs(ours[k])]
        if off:
            raise SystemExit(f"--passages {path}: its passive returns differ from this "
                             f"evaluation's on {len(off)} passages (e.g. {off[0]}: "
                             f"{theirs[off[0]]!r} against {ours[off[0]]!r}): another "
                             "scenario or version of the physics")
        new = [r for r in sel if r["controller"] not in names]
        merged.extend(new)
        names |= {r["controller"] for r in new}
    return merged


def passages_of(args) -> None:
    """Fill in the held-out seeds, speeds and loads left unset: the task's, else the
    defaults (``EVAL_SEEDS``, ``EVAL_SPEEDS``, ``EVAL_LOADS``)."""
    if args.task is not None:
        from limenv.env.tasks import get_task

        try:
            t = get_task(args.task)
        except ValueError as exc:
            raise SystemExit(f"--task: {exc}") from None
        own = {"seeds": t.eval_seeds, "speeds": t.eval_speeds, "loads": t.eval_loads}
    else:
        own = {"seeds": EVAL_SEEDS, "speeds": EVAL_SPEEDS, "loads": EVAL_LOADS}
    for key, value in own.items():
        if getattr(args, key) is None:
            setattr(args, key, list(value))


def add_task_statistics(summary: dict, rows: list[dict], task: str) -> None:
    """The task statistics (``agents.task_stats.task_summary``) under ``summary["task"]``,
    and each controller's ``normalized_score`` and ``probability_of_improvement`` (against
    each baseline) beside its other statistics."""
    from agents.controllers import CONTROLLERS, MODEL_BASED
    from agents.task_stats import task_summary

    try:
        stats = task_summary(rows, (*CONTROLLERS, *MODEL_BASED), controller_group)
    except ValueError as exc:  # e.g. the best classical controller loses to passive on a case
        summary["task"] = {"name": task, "error": str(exc)}
        print(f"python -m agents.evaluate: no task statistics: {exc}", file=sys.stderr)
        return
    summary["task"] = {"name": task, **stats}
    for name, entry in stats["controllers"].items():
        summary["controllers"][name]["normalized_score"] = entry["normalized_score"]
        summary["controllers"][name]["probability_of_improvement"] = \
            entry["probability_of_improvement"]


def scenario(models: list[str], env_kwargs: dict | None, task: str | None = None) -> dict:
    """The evaluation scenario: the models' common training scenario, else the given
    keyword arguments (speed and load are set per passage); ``task``: that task's under
    the given keyword arguments (the models' own task aside)."""
    from agents.policy import read_config

    kwargs = None
    for run in models:
        own = {k: v for k, v in read_config(run)["env_kwargs"].items()
               if k not in SCENARIO_KEYS_SET_PER_PASSAGE}
        if kwargs is not None and own != kwargs:
            raise SystemExit(f"the models were trained in different scenarios: {kwargs} "
                             f"and {own} ({run})")
        kwargs = own
    if kwargs is None:
        kwargs = {}
    if task is not None:
        kwargs = {"task": task, "control": kwargs.get("control", "suspension")}
    if env_kwargs:
        kwargs = {**kwargs, **env_kwargs}
    return {k: tuple(v) if isinstance(v, list) else v for k, v in kwargs.items()
            if k not in SCENARIO_KEYS_SET_PER_PASSAGE}


def controller_specs(env_kwargs: dict, models: list[str], which: str,
                     names: list[str] | None, task: str | None = None) -> dict[str, tuple]:
    from agents.controllers import applicable
    from limenv.env import EnvConfig

    # a task's evaluation adds the preview LQ (its env with the wheelbase preview)
    cfg = EnvConfig.from_kwargs(env_kwargs if task is None
                                else {**env_kwargs, "wheelbase_preview": True})
    specs = {name: ("classical", name) if task is None else ("classical", name, task)
             for name in applicable(cfg)}
    if names is not None:
        specs = {k: v for k, v in specs.items() if k in names or k == "passive"}
    for run in models:
        specs[Path(run).name] = ("model", str(run), which)
    return specs


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m agents.evaluate",
                                description=__doc__.splitlines()[0])
    p.add_argument("--model", action="append", default=[], metavar="RUN_DIR",
                   help="run folder of agents.train (repeat for several)")
    p.add_argument("--which", choices=("best", "final"), default="best",
                   help="best held-out checkpoint or final model of each run")
    p.add_argument("--controllers", nargs="+", default=None,
                   help="classical controllers to include (default all that apply)")
    p.add_argument("--env-kwargs", type=json.loads, default=None,
                   help="JSON keyword arguments of LimBridge-v0 (update the models' scenario)")
    p.add_argument("--task", default=None,
                   help="a task of limenv.env.tasks: its scenario (under --env-kwargs), "
                        "held-out passages (the defaults of --seeds, --speeds, --loads) and "
                        "tuned gains; --json then adds the task statistics (agents.task_stats)")
    p.add_argument("--seeds", type=int, nargs="+", default=None,
                   help=f"held-out seeds (default {' '.join(map(str, EVAL_SEEDS))}, or the "
                        "task's)")
    p.add_argument("--speeds", type=float, nargs="+", default=None,
                   help="speeds [km/h] (default 50 60 70 80 90, or the task's)")
    p.add_argument("--loads", nargs="+", default=None,
                   help="load cases (default AW2 AW0, or the task's)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", type=Path, default=Path("logs") / "evaluation")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--figure", action="store_true",
                   help="also draw performance_profile.png in --out (return and car-body "
                        "vertical RMS against passive)")
    p.add_argument("--passages", action="append", default=[], type=Path, metavar="CSV",
                   help="evaluation_passages.csv of an earlier evaluation of the same "
                        "passages: its controllers join the results (repeat for several)")
    p.add_argument("--json", action="store_true",
                   help="print the per-controller summary as JSON (IQM, 95%% intervals) "
                        "instead of the table")
    args = p.parse_args(argv)
    passages_of(args)
    env_kwargs = scenario(args.model, args.env_kwargs, args.task)
    specs = controller_specs(env_kwargs, args.model, args.which, args.controllers, args.task)
    rows = run_passages(specs, env_kwargs, args.seeds, args.speeds, args.loads, args.workers,
                        progress=not args.no_progress)
    rows = merge_passages(rows, {path: read_passages(path) for path in args.passages})
    table = summarize(rows)
    paths = write(rows, table, args.out)
    if args.figure:
        paths.append(profile_figure(rows, args.out / "performance_profile.png"))
        paths.append(profile_figure(rows, args.out / "performance_profile_vertical_rms.png",
                                    "carbody_vertical_rms_cms2"))
    if args.json:
        summary = {"scenario": {k: list(v) if isinstance(v, tuple) else v
                                for k, v in env_kwargs.items()},
                   "seeds": args.seeds, "speeds": args.speeds, "loads": args.loads,
                   **json_summary(rows)}
        if args.task is not None:
            add_task_statistics(summary, rows, args.task)
        text = json.dumps(summary, indent=1)
        (args.out / "evaluation_summary.json").write_text(text + "\n")
        print(text)
        return 0
    print(f"scenario: {env_kwargs or 'paper train (defaults)'}; seeds {args.seeds}; "
          f"speeds {args.speeds} km/h")
    print(format_table(table))
    for path in paths:
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
