"""Parametric sweeps: many passages over a grid or random design, resumable, in Parquet.

>>> from limenv.sweep import load_sweep, run_sweep, read_results, summarize
>>> spec = load_sweep(example_path("paper_grid"))             # doctest: +SKIP
>>> report = run_sweep(spec, "paper_grid.parquet")             # all cores   # doctest: +SKIP
>>> stats = summarize(read_results(report.out), spec.group_by)  # doctest: +SKIP

The same from the shell: ``limenv sweep paper_grid.yaml [--scheduler tcp://HOST:8786]``.
The sweep file format is described in :mod:`limenv.sweep.spec`.
"""

from pathlib import Path

from limenv.sweep.backends import BACKENDS, default_workers, open_backend
from limenv.sweep.controllers import (
    CONTROLLERS,
    register_controller,
    resolve_controller,
    run_controlled,
)
from limenv.sweep.runner import SweepReport, run_sweep
from limenv.sweep.spec import PARAMETER_KEYS, SweepSpec, load_sweep, parse_sweep
from limenv.sweep.stats import format_summary, plot_summary, summarize, write_summary
from limenv.sweep.store import ResultStore, read_results
from limenv.sweep.task import Task, row_key, run_task

EXAMPLES = Path(__file__).with_name("examples")


def example_path(name: str) -> Path:
    """Path of a sweep file shipped with limenv (``paper_grid``, ``random_speeds``)."""
    path = EXAMPLES / f"{name}.yaml"
    if not path.exists():
        names = sorted(p.stem for p in EXAMPLES.glob("*.yaml"))
        raise ValueError(f"example must be one of {', '.join(map(repr, names))}; got {name!r}")
    return path


__all__ = ["BACKENDS", "CONTROLLERS", "EXAMPLES", "PARAMETER_KEYS", "ResultStore",
           "SweepReport", "SweepSpec", "Task", "default_workers", "example_path",
           "format_summary", "load_sweep", "open_backend", "parse_sweep", "plot_summary",
           "read_results", "register_controller", "resolve_controller", "row_key",
           "run_controlled", "run_sweep", "run_task", "summarize", "write_summary"]
