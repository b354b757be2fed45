"""Time histories of a passage as a table: Parquet or CSV files, pandas frames.

One row per physics step (or every ``stride``-th step, for ``rate_hz``), one column per
scalar of ``limenv.sim.outputs.OutputSchema.columns`` (``<signal>.<labels> [unit]``). Every file carries
its own description:

- Parquet: the schema's key-value metadata ``limenv.history`` holds JSON with the scenario
  (every field of it, nested configurations as dicts), the preset it started from, the
  package version and, per column, its signal, unit and meaning; each field also has ``unit`` and
  ``meaning`` metadata. Values are the solver's float64 numbers, bit for bit.
- CSV: ``#`` comment lines first (``# limenv.history: <JSON>`` with the same content, then
  one ``# <column>: <meaning>`` line per column), then the header and the rows, printed with
  ``CSV_DIGITS`` significant digits (relative rounding error at most 5e-10).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from limenv.sim.config import FIELD_SPECS

FORMAT = "limenv passage history 1"
METADATA_KEY = "limenv.history"
CSV_DIGITS = 10  # significant digits of the CSV numbers
FORMATS = ("parquet", "csv")


SUFFIXES = {".parquet": "parquet", ".csv": "csv"}  # file name ending -> format


def history_format(path, name: str = "history") -> str:
    """'csv' for a path ending in .csv, 'parquet' for .parquet (either case); any other
    ending is refused (ValueError naming ``name``), not written in a format it does not say."""
    suffix = Path(path).suffix.lower()
    if suffix not in SUFFIXES:
        accepted = " or ".join(SUFFIXES)
        raise ValueError(f"{name}: the file name must end in {accepted} (the format it is "
                         f"written in), got {str(path)!r}")
    return SUFFIXES[suffix]


def check_history_path(path, name: str = "history") -> Path:
    """Refuse, before any simulation, a path that cannot be written, of an unknown format or
    a Parquet path without pyarrow; messages name the option ``name``. Writability is probed
    by creating (and removing) a file in the target folder, as the writer does."""
    p = Path(path)
    fmt = history_format(p, name)
    if p.is_dir():
        raise ValueError(f"{name} must be a file path, got the directory {str(p)!r}")
    folder = p.parent
    if not folder.exists():
        raise ValueError(f"{name}: the folder {str(folder)!r} does not exist")
    if not folder.is_dir():
        raise ValueError(f"{name}: {str(folder)!r} is a file, not a folder")
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{p.name}.probe-", dir=folder)
    except OSError as exc:
        raise ValueError(f"{name}: cannot write in the folder {str(folder)!r} "
                         f"({exc.strerror})") from None
    os.close(fd)
    os.unlink(probe)
    if fmt == "parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise ValueError(f"{name}: writing Parquet needs pyarrow (pip install "
                             "'limenv[sweep]'), or give a path ending in .csv") from None
    return p


def history_stride(dt: float, rate_hz: float | None) -> int:
    """Physics steps per history row for ``rate_hz`` (None: every step). The rate must
    divide the physics rate 1/dt."""
    if rate_hz is None:
        return 1
    try:
        rate = float(rate_hz)
    except (TypeError, ValueError):
        raise ValueError(f"history rate must be a number in Hz, got {rate_hz!r}") from None
    physics = 1.0 / dt
    if not (math.isfinite(rate) and 0.0 < rate <= physics * (1 + 1e-12)):
        raise ValueError(f"history rate must be in (0, {physics:g}] Hz (the physics rate "
                         f"1/dt), got {rate_hz!r}")
    stride = round(physics / rate)
    if abs(stride * rate - physics) > 1e-9 * physics:
        raise ValueError(f"history rate {rate:g} Hz must divide the physics rate {physics:g} Hz "
                         f"(e.g. {physics / max(stride, 1):g} Hz)")
    return int(stride)


def package_version() -> str | None:
    """The installed limenv's version (None when the package runs uninstalled)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("limenv")
    except PackageNotFoundError:
        return None


def _plain(value: Any) -> Any:
    """``value`` as JSON values: dataclasses as dicts, tuples and arrays as lists."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): _plain(x) for k, x in value.items()}
    if isinstance(value, tuple | list):
        return [_plain(x) for x in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


def scenario_fields(s) -> dict[str, Any]:
    """Every field of scenario ``s`` by its name, as JSON values (nested configurations as
    dicts; a measured profile by its file name, its hash is ``profile_sha256``)."""
    out = {name: _plain(getattr(s, name)) for name in FIELD_SPECS}
    out["irregularity"] = s.irregularity_label
    return out


def history_metadata(results, stride: int = 1, seed: int | None = None,
                     preset: str | None = None) -> dict[str, Any]:
    """What a history file says about itself (JSON-able): the scenario, every field of it
    (``scenario["fields"]``, units in ``scenario["units"]``), the preset it started from
    (``preset``; None: the preset the scenario equals, if any), the package version, the
    status and the columns."""
    from limenv.sim.presets import preset_of

    s = results.scenario
    profile = s.profile
    scenario = {
        "speed_kmh": s.speed_kmh, "load": s.load, "n_cars": s.n_cars,
        "irregularity": s.irregularity_label,
        "band_m": None if s.band is None else list(s.band),
        "seed": None if profile is not None else seed,
        "profile_sha256": None if profile is None else profile.content_hash,
        "run_in_m": s.run_in, "run_out_m": s.run_out, "taper_m": s.taper, "dt_s": s.dt,
        "n_spans": s.bridge.n_spans, "n_modes": s.bridge.n_modes,
        "actuator_tau_s": s.actuator_tau, "plate_follows_track": s.plate_follows_track,
        "contact": s.contact, "short_wave": s.short_wave,
        "contact_patch_length_m": s.contact_patch_length,
        "fields": scenario_fields(s),
        "units": {name: spec.unit for name, spec in FIELD_SPECS.items()},
    }
    from limenv.sim.simulator import STATUS_TEXT

    return {
        "format": FORMAT, "limenv_version": package_version(),
        "preset": preset if preset is not None else preset_of(s),
        "scenario": scenario, "status": STATUS_TEXT.get(results.status, "?"),
        "rows": "every physics step" if stride == 1 else f"every {stride}th physics step",
        "sample_interval_s": s.dt * stride,
        "axes": "x in running direction (x = 0 at the first abutment), y to the left, z up",
        "columns": [{"name": c.name, "signal": c.series.name, "unit": c.series.unit,
                     "meaning": c.series.meaning} for c in results.schema.columns()],
    }


def history_arrays(results, stride: int = 1) -> dict[str, np.ndarray]:
    """Column name -> 1-D float64 array (views of the results' rows)."""
    rows = results.rows[::stride]
    return {c.name: rows[:, c.offset] for c in results.schema.columns()}


def write_history(results, path, *, rate_hz: float | None = None, seed: int | None = None,
                  preset: str | None = None, csv_digits: int = CSV_DIGITS) -> Path:
    """Write the passage's history to ``path`` (.parquet: Parquet, .csv: CSV); returns the path.

    Written to a temporary file next to ``path`` and renamed, so a failed write leaves no
    partial file.
    """
    path = check_history_path(path)
    stride = history_stride(results.scenario.dt, rate_hz)
    meta = history_metadata(results, stride, seed, preset)
    data = history_arrays(results, stride)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        if history_format(path) == "csv":
            _write_csv(tmp, data, meta, csv_digits)
        else:
            _write_parquet(tmp, data, meta)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _write_parquet(path: Path, data: dict[str, np.ndarray], meta: dict) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    doc = {c["name"]: c for c in meta["columns"]}
    fields = [pa.field(name, pa.float64(), nullable=False,
                       metadata={"unit": doc[name]["unit"], "meaning": doc[name]["meaning"]})
              for name in data]
    schema = pa.schema(fields, metadata={METADATA_KEY: json.dumps(meta)})
    table = pa.Table.from_arrays([pa.array(np.ascontiguousarray(a)) for a in data.values()],
                                 schema=schema)
    pq.write_table(table, path)


def _write_csv(path: Path, data: dict[str, np.ndarray], meta: dict, digits: int) -> None:
    names = list(data)
    block = np.column_stack([data[n] for n in names]) if names else np.zeros((0, 0))
    with open(path, "w", newline="", encoding="utf-8") as fh:
        fh.write(f"# {METADATA_KEY}: {json.dumps(meta)}\n")
        for c in meta["columns"]:
            fh.write(f"# {c['name']}: {c['meaning']}\n")
        csv.writer(fh).writerow(names)
        np.savetxt(fh, block, fmt=f"%.{int(digits)}g", delimiter=",")


def read_history(path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read a history file back: (column name -> array, the metadata)."""
    path = Path(path)
    if history_format(path) == "csv":
        meta = None
        with open(path, encoding="utf-8") as fh:
            header = None
            for line in fh:
                if line.startswith(f"# {METADATA_KEY}: "):
                    meta = json.loads(line[len(METADATA_KEY) + 4:])
                elif not line.startswith("#"):
                    header = next(csv.reader([line]))
                    break
            values = np.loadtxt(fh, delimiter=",", ndmin=2)
        if header is None or meta is None:
            raise ValueError(f"{path}: not a limenv history CSV")
        return {n: values[:, i] for i, n in enumerate(header)}, meta
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    raw = (table.schema.metadata or {}).get(METADATA_KEY.encode())
    if raw is None:
        raise ValueError(f"{path}: not a limenv history Parquet file")
    return ({n: table.column(n).to_numpy() for n in table.column_names},
            json.loads(raw))
