"""Statistics of a sweep over its seeds, their files and the figure of maxima vs speed."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from limenv.sim.passage import PAPER_TABLE
from limenv.sweep.spec import PARAMETER_KEYS
from limenv.sweep.task import STATUS_OK

STATS = ("mean", "std", "p95")
# Columns that describe a row rather than measure it.
_NOT_METRICS = {"key", "status", "error", "seed", "stopped", "solver_status",
                *PARAMETER_KEYS}
PRINTED = (*PAPER_TABLE, "sperling_vertical", "sperling_lateral")


def metric_columns(table: pa.Table, params: set[str]) -> list[str]:
    """Floating-point result columns (maxima and indices), in table order."""
    return [f.name for f in table.schema
            if pa.types.is_floating(f.type) and f.name not in params | _NOT_METRICS]


def _group_value(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


def summarize(table: pa.Table, by: tuple[str, ...] | list[str],
              params: set[str] | None = None) -> list[dict[str, Any]]:
    """Per group of ``by`` values (e.g. speed and load): the number of passages, of
    failed ones, and mean, standard deviation (ddof 1; NaN for one passage) and 95th
    percentile (linear interpolation) of each metric over the passages that ran.

    ``params``: further columns that are parameters, not metrics (besides ``by`` and
    the sweep keys).
    """
    by = list(by)
    missing = [b for b in by if b not in table.column_names]
    if missing:
        raise ValueError(f"cannot group by {missing[0]!r}: no such column")
    metrics = metric_columns(table, set(params or ()) | set(by))
    cols = {n: table.column(n).to_pylist() for n in [*by, "status", *metrics]}
    groups: dict[tuple, list[int]] = {}
    for i in range(table.num_rows):
        groups.setdefault(tuple(_group_value(cols[b][i]) for b in by), []).append(i)
    out = []
    for gkey in sorted(groups, key=lambda g: tuple((str(type(x)), x) for x in g)):
        idx = groups[gkey]
        ok = [i for i in idx if cols["status"][i] == STATUS_OK]
        row: dict[str, Any] = dict(zip(by, gkey, strict=True))
        row["n"] = len(ok)
        row["n_failed"] = len(idx) - len(ok)
        for m in metrics:
            x = np.array([cols[m][i] for i in ok if cols[m][i] is not None], dtype=float)
            row[f"{m}_mean"] = float(x.mean()) if x.size else math.nan
            row[f"{m}_std"] = float(x.std(ddof=1)) if x.size > 1 else math.nan
            row[f"{m}_p95"] = float(np.percentile(x, 95)) if x.size else math.nan
        out.append(row)
    return out


def _plain(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, tuple):
        return list(value)
    return value


def write_summary(stats: list[dict[str, Any]], stem: str | Path) -> tuple[Path, Path]:
    """Write ``STEM.summary.csv`` and ``STEM.summary.json``; returns both paths."""
    stem = Path(stem)
    csv_path = stem.with_name(stem.name + ".summary.csv")
    json_path = stem.with_name(stem.name + ".summary.json")
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    names = list(dict.fromkeys(k for row in stats for k in row))
    with csv_path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=names)
        writer.writeheader()
        for row in stats:
            writer.writerow({k: _plain(v) for k, v in row.items()})
    json_path.write_text(json.dumps([{k: _plain(v) for k, v in row.items()} for row in stats],
                                    indent=2))
    return csv_path, json_path


def format_summary(stats: list[dict[str, Any]], by: list[str] | tuple[str, ...]) -> str:
    """The paper's maxima and the Sperling indices per group, as text."""
    lines = []
    for row in stats:
        head = ", ".join(f"{b} {_plain(row[b])}" for b in by)
        lines.append(f"{head}: {row['n']} passage(s), {row['n_failed']} failed")
        shown = [m for m in PRINTED if f"{m}_mean" in row]
        if not shown or row["n"] == 0:
            continue
        lines.append(f"  {'quantity':38s} {'mean':>10s} {'std':>10s} {'p95':>10s}")
        for m in shown:
            vals = (row[f"{m}_{s}"] for s in STATS)
            lines.append(f"  {m:38s} " + " ".join(f"{x:10.4g}" for x in vals))
    return "\n".join(lines)


def plot_summary(stats: list[dict[str, Any]], by: list[str] | tuple[str, ...],
                 path: str | Path) -> Path | None:
    """Figure of the paper's maxima against speed: mean per group with a band of one
    standard deviation and the 95th percentile dotted; one line per combination of the
    other grouping keys. Returns None (and draws nothing) when ``speed_kmh`` is not a
    grouping key; raises ImportError without matplotlib."""
    if "speed_kmh" not in by:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    others = [b for b in by if b != "speed_kmh"]
    lines: dict[tuple, list[dict[str, Any]]] = {}
    for row in stats:
        if row["n"]:
            lines.setdefault(tuple(row[b] for b in others), []).append(row)
    quantities = [m for m in PAPER_TABLE if stats and f"{m}_mean" in stats[0]]
    fig, axes = plt.subplots(2, 4, figsize=(16, 7), sharex=True, squeeze=False)
    for ax, m in zip(axes.flat, quantities, strict=False):
        for label, rows in lines.items():
            rows = sorted(rows, key=lambda r: r["speed_kmh"])
            x = np.array([r["speed_kmh"] for r in rows])
            mean = np.array([r[f"{m}_mean"] for r in rows])
            std = np.nan_to_num(np.array([r[f"{m}_std"] for r in rows]))
            p95 = np.array([r[f"{m}_p95"] for r in rows])
            name = ", ".join(f"{b} {_plain(val)}" for b, val in zip(others, label, strict=True))
            (line,) = ax.plot(x, mean, marker="o", label=name or "mean")
            ax.fill_between(x, mean - std, mean + std, color=line.get_color(), alpha=0.2)
            ax.plot(x, p95, ls=":", color=line.get_color())
        ax.set_title(m, fontsize=9)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("speed [km/h]")
    for ax in list(axes.flat)[len(quantities):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=8)
    fig.suptitle("maxima over seeds: mean, mean +/- std (band), 95th percentile (dotted)")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
