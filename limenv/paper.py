"""Reproduction of the paper's passive case (Tables 2 and 3, Figs. 12, 13, 16, 17).

Every passage runs through ``gym.make("LimBridge-v0")`` with zero action, which is the
passive solver to the last bit (tests/test_paper.py shows it). Passages run in a pool of
worker processes.
"""

from __future__ import annotations

import csv
import json
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from limenv.sim.config import DEFAULT_SPECTRUM, Scenario
from limenv.sim.indices import FILTERED_OF
from limenv.sim.passage import PAPER_TABLE, summary_row
from limenv.sim.presets import PAPER_CASE
from limenv.validation import in_range, integer, one_of

LOADS = ("AW2", "AW0")  # the paper's columns: crush, tare
# Ten irregularity samples: the paper's measured profile is one track, a spectrum is a family
# of them, so each reproduced maximum is reported as the mean and range over these samples.
PAPER_SEEDS = tuple(range(1, 11))
# The paper case's track and contact (docs/PAPER-CASE.md "Track and contact of the paper
# case"; the preset PAPER_CASE of limenv.sim.presets): the default spectrum over 1-80 m with
# Sato's short waves from 0.1 m to 1 m on the elastic contact, chosen over these ten seeds as
# the closest to the paper's Tables 2 and 3.
PAPER_PRESET = "paper_case"
PAPER_BAND = PAPER_CASE.band  # wavelength band [m]
PAPER_SHORT_WAVE = PAPER_CASE.short_wave  # short-wave component (limenv.track.shortwave)
PAPER_CONTACT = PAPER_CASE.contact  # wheel-rail contact (limenv.vehicle.contact)
# Control step of a passive passage [s] (1000 physics steps of 1 ms): with zero action the
# actuators hold zero force and the motors their full current whatever the control step,
# so the passage's rows are those of the default 0.01 s bit for bit (tests/test_paper.py),
# in 18 env steps at 70 km/h instead of 1224 (the env's own work per control step, about
# 0.1 ms, was a fifth of a passage's CPU time; benchmarks/README.md, limenv paper).
PASSIVE_CTRL_DT = 1.0


@dataclass(frozen=True)
class PaperCase:
    """The grid of passages of the reproduction."""

    speeds_kmh: tuple[float, ...] = tuple(float(v) for v in range(50, 95, 5))  # [km/h]
    loads: tuple[str, ...] = LOADS
    irregularity: str = DEFAULT_SPECTRUM
    seeds: tuple[int, ...] = PAPER_SEEDS  # irregularity seeds: every speed runs on each sample
    band: tuple[float, float] = PAPER_BAND  # irregularity wavelength band [m]
    short_wave: str = PAPER_SHORT_WAVE  # short-wave component (limenv.track.shortwave)
    contact: str = PAPER_CONTACT  # wheel-rail contact 'hertz' or 'rigid' (limenv.vehicle.contact)
    workers: int = 2  # worker processes

    def __post_init__(self) -> None:
        if not self.speeds_kmh:
            raise ValueError("speeds_kmh must hold at least one speed")
        for v in self.speeds_kmh:
            in_range("speeds_kmh", v, 0.0, 400.0, lo_open=True)
        if not self.loads:
            raise ValueError("loads must hold at least one load case")
        for load in self.loads:
            one_of("loads", load, LOADS)
        if not self.seeds:
            raise ValueError("seeds must hold at least one seed")
        for seed in self.seeds:
            integer("seeds", seed, 0)
        integer("workers", self.workers, 1)
        for v in self.speeds_kmh:  # band and short waves checked as the passages take them
            Scenario(speed_kmh=v, irregularity=self.irregularity, band=tuple(self.band),
                     short_wave=self.short_wave, contact=self.contact)


def env_passage(speed_kmh: float, load: str, irregularity: str, seed: int,
                keep_rows: bool = False, band=(1.0, 80.0), short_wave: str = "none",
                contact: str = "rigid", preset: str = "training_task",
                ctrl_dt: float = PASSIVE_CTRL_DT, plate_follows_track: bool = True):
    """One passive passage through ``gym.make("LimBridge-v0", preset=preset)`` with the
    given track and contact, in control steps of ``ctrl_dt`` [s] (``PASSIVE_CTRL_DT``;
    zero action, so the rows do not depend on it); returns its summary row, which names
    the preset (and the ``Results`` when ``keep_rows``)."""
    import gymnasium as gym

    import limenv  # noqa: F401  (registers LimBridge-v0)
    from limenv.env.rollout import rollout

    env = gym.make("LimBridge-v0", preset=preset, speed_kmh=speed_kmh, load=load,
                   irregularity=irregularity, band=tuple(band), short_wave=short_wave,
                   contact=contact, ctrl_dt=ctrl_dt, plate_follows_track=plate_follows_track)
    results = rollout(env, None, seed).results
    env.close()
    row = summary_row(results, seed, preset=preset)
    return (row, results) if keep_rows else row


def history_name(speed_kmh: float, load: str, seed: int) -> str:
    """File name of a passage's time histories under ``--history DIR``."""
    return f"passage_{load}_{speed_kmh:g}kmh_seed{seed}.parquet"


def _task(args):
    *passage, history_dir, keep = args
    speed, load, irregularity, seed, band, short_wave, contact = passage
    row, results = env_passage(speed, load, irregularity, seed, keep_rows=True, band=band,
                               short_wave=short_wave, contact=contact, preset=PAPER_PRESET)
    if history_dir is not None:
        path = Path(history_dir) / history_name(speed, load, seed)
        results.write_history(path, seed=seed, preset=PAPER_PRESET)
    return (row, results) if keep else (row, None)


def run_grid(case: PaperCase, progress: bool = True,
             history_dir: str | os.PathLike | None = None) -> list[dict]:
    """Summary rows of every (load, seed, speed) passage of the case, in grid order; with
    ``history_dir``, each passage's time histories are written there too (Parquet)."""
    return run_grid_keeping(case, None, progress, history_dir)[0]


def run_grid_keeping(case: PaperCase, keep: tuple[float, str, int] | None,
                     progress: bool = True, history_dir: str | os.PathLike | None = None
                     ) -> tuple[list[dict], object]:
    """``run_grid``, and the ``Results`` of the passage ``keep`` = (speed [km/h], load,
    seed) of the grid (None if ``keep`` is None or not in the grid): the figures and the
    recording take it from the grid instead of running it again."""
    tasks = [(v, load, case.irregularity, seed, tuple(case.band), case.short_wave,
              case.contact, history_dir, (v, load, seed) == keep)
             for load in case.loads for seed in case.seeds for v in case.speeds_kmh]
    bar = _progress(len(tasks), progress)
    rows: list[dict] = []
    kept = None
    if case.workers == 1:
        done = map(_task, tasks)
    else:
        pool = ProcessPoolExecutor(max_workers=min(case.workers, len(tasks)))
        done = pool.map(_task, tasks)
    try:
        for row, results in done:
            rows.append(row)
            kept = results if results is not None else kept
            bar.update(1)
    finally:
        if case.workers != 1:
            pool.shutdown(cancel_futures=True)
    bar.close()
    return rows, kept


class _NoBar:
    def update(self, n):
        pass

    def close(self):
        pass


def _progress(total: int, enabled: bool):
    if not enabled:
        return _NoBar()
    try:
        from tqdm import tqdm
    except ImportError:
        return _NoBar()
    return tqdm(total=total, desc="passages", unit="passage")


def table(rows: list[dict]) -> dict[str, dict[str, float]]:
    """Per load case: the maximum of each paper quantity over the speeds, for each seed,
    then its mean over the seeds (``key``) and range (``key_min``, ``key_max``); and the
    speed where the seed-mean deck vertical displacement peaks."""
    out: dict[str, dict[str, float]] = {}
    present = {r["load"] for r in rows}
    for load in [lo for lo in LOADS if lo in present]:  # the paper's order, run to run
        sel = [r for r in rows if r["load"] == load]
        filtered = [f"{k}_filtered" for k in FILTERED_OF if all(f"{k}_filtered" in r for r in sel)]
        seeds = sorted({r.get("seed") for r in sel}, key=str)
        per_seed = {k: [_nanmax([r[k] for r in sel if r.get("seed") == s]) for s in seeds]
                    for k in (*PAPER_TABLE, *filtered)}
        tab: dict[str, float] = {"n_seeds": len(seeds), "n_passages": len(sel),
                                 "n_stopped": sum(r.get("stopped") is not None for r in sel)}
        for k, maxima in per_seed.items():
            tab[k] = _nanmean(maxima)
            tab[f"{k}_min"], tab[f"{k}_max"] = -_nanmax([-m for m in maxima]), _nanmax(maxima)
        speeds = sorted({r["speed_kmh"] for r in sel})
        mean_disp = [np.mean([r["deck_vertical_displacement_mm"] for r in sel
                              if r["speed_kmh"] == v]) for v in speeds]
        tab["speed_of_max_deck_vertical_displacement_kmh"] = speeds[int(np.argmax(mean_disp))]
        out[load] = tab
    return out


def _nanmax(values: list[float]) -> float:
    """Largest of ``values`` that is not NaN (NaN if none)."""
    kept = [x for x in values if not np.isnan(x)]
    return float(max(kept)) if kept else float("nan")


def _nanmean(values: list[float]) -> float:
    kept = [x for x in values if not np.isnan(x)]
    return float(np.mean(kept)) if kept else float("nan")


def paper_distance(tab: dict[str, dict[str, float]]) -> float:
    """Mean |ln(simulated / paper)| over the irregularity-driven quantities of Tables 2 and 3
    (every row but the gravity-driven deck vertical displacement) and both load cases, on
    the seed means: how close a spectrum's passages come to the paper's measured track."""
    logs = [abs(np.log(tab[lo][k] / paper[i]))
            for k, (*paper, _allow) in PAPER_TABLE.items() if k != "deck_vertical_displacement_mm"
            for i, lo in enumerate(LOADS) if lo in tab]
    return float(np.mean(logs))


def _cell(tab: dict[str, float], key: str) -> str:
    if key not in tab:
        return "-"
    if tab.get("n_seeds", 1) == 1 or f"{key}_min" not in tab:
        return f"{tab[key]:.4g}"
    return f"{tab[key]:.4g} ({tab[key + '_min']:.3g}-{tab[key + '_max']:.3g})"


def format_table(tab: dict[str, dict[str, float]]) -> str:
    """The reproduced maxima (raw peaks and, where the standards filter, filtered; the mean
    over the seeds with the range in brackets) next to the paper's values and allowances."""
    loads = [lo for lo in LOADS if lo in tab]
    width = 24 if any(t.get("n_seeds", 1) > 1 for t in tab.values()) else 10
    head = f"{'quantity':38s}{'allowance':>10s}" + "".join(
        f"{lo + ' raw':>{width}s}{lo + ' filt':>{width}s}{lo + ' paper':>11s}" for lo in loads)
    lines = [head, "-" * len(head)]
    for key, (aw2, aw0, allow) in PAPER_TABLE.items():
        paper = {"AW2": aw2, "AW0": aw0}
        allow_s = f"{allow:10.3g}" if allow is not None else f"{'-':>10s}"
        cells = "".join(f"{_cell(tab[lo], key):>{width}s}"
                        f"{_cell(tab[lo], key + '_filtered'):>{width}s}{paper[lo]:11.4g}"
                        for lo in loads)
        lines.append(f"{key:38s}{allow_s}{cells}")
    for lo in loads:
        if tab[lo].get("n_stopped"):
            lines.append(f"{lo}: {tab[lo]['n_stopped']} of {tab[lo]['n_passages']} passages "
                         f"stopped early (a motor struck its plate or the state broke down); "
                         f"their maxima are over the part that ran, and the quantities taken "
                         f"on the bridge are left out where the train never reached it")
    n = max(t.get("n_seeds", 1) for t in tab.values())
    if n > 1:
        lines.append(f"mean over {n} irregularity seeds of the maxima over the speeds "
                     f"(range over the seeds in brackets)")
    lines.append("raw: peaks of the simulated histories (as the paper's values); filt: as the "
                 "standards evaluate them (limenv.sim.indices), which the allowances apply to")
    for lo in loads:
        lines.append(f"deck vertical displacement peaks at "
                     f"{tab[lo]['speed_of_max_deck_vertical_displacement_kmh']:g} km/h ({lo}); "
                     f"paper: 70 km/h")
    if all(lo in tab for lo in LOADS):
        lines.append(f"distance to the paper (mean |ln ratio|, irregularity-driven rows): "
                     f"{paper_distance(tab):.3f}")
    return "\n".join(lines)


def write_outputs(rows: list[dict], tab: dict, out_dir: Path) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / "paper_passages.csv", out_dir / "paper_table.json"]
    with open(paths[0], "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    paper = {k: {"AW2": v[0], "AW0": v[1], "allowance": v[2]} for k, v in PAPER_TABLE.items()}
    with open(paths[1], "w") as fh:
        json.dump({"simulated": tab, "paper": paper, "passages": rows}, fh, indent=2)
    return paths


FIGURES = {
    "fig12_deck_displacement.png": ("deck_vertical_displacement_mm", "deck_lateral_displacement_mm",
                                    "deck midspan displacement [mm]"),
    "fig13_deck_acceleration.png": ("deck_vertical_acceleration_cms2",
                                    "deck_lateral_acceleration_cms2",
                                    "deck midspan acceleration [cm/s^2]"),
    "fig16_carbody_acceleration.png": ("carbody_vertical_acceleration_cms2",
                                       "carbody_lateral_acceleration_cms2",
                                       "car-body acceleration [cm/s^2]"),
    "fig17_safety.png": ("derailment_factor", "offload_factor", "Q/P and dP/P"),
}


def write_figures(rows: list[dict], history, out_dir: Path) -> list[Path]:
    """Maxima against speed (paper Figs. 12, 13, 16, 17) and the deck midspan history at
    the design speed. Needs matplotlib (the ``figures`` extra)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for name, (key_a, key_b, ylabel) in FIGURES.items():
        fig, ax = plt.subplots(figsize=(5.5, 3.6))
        for load, style in (("AW2", "-"), ("AW0", "--")):
            sel = sorted((r for r in rows if r["load"] == load), key=lambda r: r["speed_kmh"])
            if not sel:
                continue
            v = [r["speed_kmh"] for r in sel]
            ax.plot(v, [r[key_a] for r in sel], "o" + style, label=f"{key_a} ({load})")
            ax.plot(v, [r[key_b] for r in sel], "s" + style, label=f"{key_b} ({load})")
        ax.set_xlabel("train speed [km/h]")
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=6)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(out_dir / name, dpi=120)
        plt.close(fig)
        paths.append(out_dir / name)
    if history is not None:
        t = history.time
        fig, axes = plt.subplots(2, 1, figsize=(6.5, 4.6), sharex=True)
        for s in range(history["deck_disp"].shape[1]):
            axes[0].plot(t, 1e3 * history["deck_disp"][:, s, 1], label=f"span {s + 1}")
            axes[1].plot(t, 1e3 * history["deck_disp"][:, s, 0], label=f"span {s + 1}")
        axes[0].plot(t, 1e3 * history["deck_static"][:, 1, 1], "k:", lw=1,
                     label="span 2 quasi-static")
        axes[0].set_ylabel("vertical [mm]")
        axes[1].set_ylabel("lateral [mm]")
        axes[1].set_xlabel("time [s]")
        axes[0].set_title(f"deck midspan displacement, {history.scenario.speed_kmh:g} km/h "
                          f"{history.scenario.load} (z up)")
        axes[0].legend(fontsize=7)
        for a in axes:
            a.grid(alpha=0.3)
        fig.tight_layout()
        path = out_dir / "deck_midspan_history.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        paths.append(path)
    return paths


def default_out_dir() -> Path:
    return Path(os.environ.get("LIMENV_LOGS", "logs")) / "paper"


def check_out_dir(path: str | os.PathLike) -> Path:
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ValueError(f"out must be a directory, got the file {str(p)!r}")
    return p


