"""One row of a sweep: a scenario, a seed and a controller, and how a worker runs it."""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, replace
from typing import Any

from limenv.sim.config import Scenario
from limenv.sim.passage import summary_row
from limenv.sweep.controllers import run_controlled

STATUS_OK = "ok"
STATUS_FAILED = "failed"


def row_key(scenario: Scenario, seed: int | None, controller: str) -> str:
    """Stable identity of a passage: a hash of every scenario field, the seed and the
    controller. A changed default in the configs changes the key, so such rows rerun."""
    text = json.dumps({"scenario": scenario_dict(scenario), "seed": seed,
                       "controller": controller}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def scenario_dict(scenario: Scenario) -> dict[str, Any]:
    """``asdict(scenario)`` with plain values: a measured profile becomes its file name and
    content hash (``profile_sha256``), imported bridge modes their name and content hash,
    an unset band of a spectrum the band it samples."""
    profile = scenario.profile
    plain = asdict(replace(scenario, irregularity="none") if profile is not None else scenario)
    bridge = scenario.bridge
    if hasattr(bridge, "digest"):  # imported modes: their name, content hash and count
        plain["bridge"] = {"modes": bridge.name, "modes_sha256": bridge.digest,
                           "n_modes": bridge.n_modes}
    if profile is None:
        plain["band"] = list(scenario.spectrum_band)
    else:
        plain["irregularity"] = profile.name
        plain["profile_sha256"] = profile.content_hash
    return plain


def scenario_columns(scenario: Scenario) -> dict[str, Any]:
    """Every scalar scenario field plus the bridge's span and mode counts, flat."""
    cols: dict[str, Any] = {}
    for name, value in scenario_dict(scenario).items():
        if name in ("bridge", "vehicle"):
            continue
        cols[name] = list(value) if isinstance(value, tuple | list) else value
    cols["n_spans"] = scenario.bridge.n_spans
    cols["n_modes"] = scenario.bridge.n_modes
    return cols


@dataclass(frozen=True)
class Task:
    """One passage to run. ``params`` are the sweep-file values that made the scenario
    (swept and fixed keys), stored with the row next to the full scenario columns."""

    key: str
    scenario: Scenario
    seed: int | None  # None for a measured profile
    controller: str
    params: dict[str, Any]

    def base_row(self) -> dict[str, Any]:
        row: dict[str, Any] = {"key": self.key, "status": STATUS_OK, "error": None,
                               "seed": self.seed, "controller": self.controller}
        row.update(scenario_columns(self.scenario))
        for name, value in self.params.items():
            row.setdefault(name, list(value) if isinstance(value, tuple) else value)
        return row


def run_task(task: Task) -> dict[str, Any]:
    """Run one passage in the current process and return its row. Any exception becomes
    a row with status 'failed' and the error message, so one bad passage never stops the
    sweep."""
    row = task.base_row()
    try:
        results = run_controlled(task.scenario, task.seed, task.controller)
        row.update(summary_row(results, task.seed))
    except Exception as exc:  # recorded in the row, the sweep goes on
        row["status"] = STATUS_FAILED
        row["error"] = f"{type(exc).__name__}: {exc}"
    return row
