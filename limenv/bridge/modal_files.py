"""Modes files: NPZ and CSV forms of a ``ModalBridge`` (docs/BRIDGES.md "Your own bridge").

Both hold the keyword arguments of ``limenv.bridge.modal.modal_bridge``:

- per station row: ``span`` (1-based), ``x`` [m], and per mode ``lateral``, ``vertical``
  [m], ``twist`` [rad], optionally ``lateral_slope``, ``vertical_slope`` [-];
- per mode: ``frequency_hz``, ``damping_ratio``, optionally ``modal_mass`` [kg] and
  ``label``;
- scalars: ``track_eccentricity``, ``rail_height`` [m], ``mass_normalised`` (true/false),
  optionally ``mass_per_length`` [kg/m], ``polar_inertia`` [kg m^2/m], ``mass_offset_z``
  [m], ``name``.

NPZ: arrays under those names, the station arrays of shape (n_stations, n_modes), the
per-mode ones (n_modes,) (``frequencies_hz`` for the frequencies), scalars 0-d.

CSV: ``# key: value`` lines for the scalars, then a header row and one row per mode and
station, every mode listing the same stations in the same order::

    # track_eccentricity: 2.05
    # rail_height: 1.125
    # mass_normalised: true
    mode,frequency_hz,damping_ratio,span,x,lateral,vertical,twist
    1,3.05,0.02,1,0.0,0.0,0.0,0.0
    1,3.05,0.02,1,2.99,0.00061,1.2e-07,-4.1e-05
    ...
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

import numpy as np

from limenv.bridge.modal import COMPONENTS, SLOPES, ModalBridge, modal_bridge

SCALARS = ("track_eccentricity", "rail_height", "mass_normalised", "mass_per_length",
           "polar_inertia", "mass_offset_z", "name")
PER_MODE = ("frequency_hz", "damping_ratio", "modal_mass", "label")
REQUIRED_COLUMNS = ("mode", "frequency_hz", "damping_ratio", "span", "x", *COMPONENTS)
OPTIONAL_COLUMNS = ("modal_mass", "label", *SLOPES)
SUFFIXES = (".npz", ".csv")


def _flag(label: str, text: str) -> bool:
    word = str(text).strip().lower()
    if word in ("true", "1", "yes"):
        return True
    if word in ("false", "0", "no"):
        return False
    raise ValueError(f"{label}: mass_normalised must be true or false, got {text!r}")


def _scalars(label: str, raw: dict) -> dict:
    out = {}
    for key, value in raw.items():
        if key not in SCALARS:
            raise ValueError(f"{label}: unknown key {key!r}; known keys: {', '.join(SCALARS)}")
        if key == "mass_normalised":
            out[key] = _flag(label, value)
        elif key == "name":
            out[key] = str(value)
        else:
            try:
                out[key] = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"{label}: {key} must be a number, got {value!r}") from None
    for key in ("track_eccentricity", "rail_height"):
        if key not in out:
            raise ValueError(f"{label}: {key} is missing (m; 0 if the stations are on the track)")
    return out


def _read_npz(path: Path) -> dict:
    label = path.name
    with np.load(path, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    known = {"x", "span", "frequencies_hz", "damping_ratio", "modal_mass", "labels",
             *COMPONENTS, *SLOPES, *SCALARS}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ValueError(f"{label}: unknown array {unknown[0]!r}; known: {', '.join(sorted(known))}")
    for key in ("x", "span", "frequencies_hz", "damping_ratio", *COMPONENTS):
        if key not in data:
            raise ValueError(f"{label}: array {key!r} is missing")
    scalars = _scalars(label, {k: data[k][()] for k in SCALARS if k in data})
    kw = {k: data[k] for k in ("x", "span", "frequencies_hz", "damping_ratio", "modal_mass",
                               "labels", *COMPONENTS, *SLOPES) if k in data}
    return {**kw, **scalars}


def _read_csv(path: Path) -> dict:
    label = path.name
    text = path.read_text(encoding="utf-8-sig")
    header, body = {}, []
    for line in text.splitlines():
        if line.startswith("#"):
            key, sep, value = line[1:].partition(":")
            if not sep:
                raise ValueError(f"{label}: comment lines give '# key: value', got {line!r}")
            header[key.strip()] = value.strip()
        elif line.strip():
            body.append(line)
    rows = list(csv.DictReader(io.StringIO("\n".join(body))))
    if not rows:
        raise ValueError(f"{label}: no data rows")
    columns = tuple(rows[0])
    missing = [c for c in REQUIRED_COLUMNS if c not in columns]
    if missing:
        raise ValueError(f"{label}: column {missing[0]!r} is missing; required: "
                         f"{', '.join(REQUIRED_COLUMNS)}")
    unknown = [c for c in columns if c not in (*REQUIRED_COLUMNS, *OPTIONAL_COLUMNS)]
    if unknown:
        raise ValueError(f"{label}: unknown column {unknown[0]!r}")
    modes = sorted({int(r["mode"]) for r in rows})
    if modes != list(range(1, len(modes) + 1)):
        raise ValueError(f"{label}: mode must number the modes 1, 2, ..., got {modes[:10]}")
    by_mode = [[r for r in rows if int(r["mode"]) == k] for k in modes]
    stations = [(r["span"], r["x"]) for r in by_mode[0]]
    for k, group in enumerate(by_mode[1:], start=2):
        if [(r["span"], r["x"]) for r in group] != stations:
            raise ValueError(f"{label}: mode {k} lists other stations than mode 1 (every "
                             f"mode lists the same span, x rows in the same order)")

    def num(r, c, line):
        try:
            return float(r[c])
        except (TypeError, ValueError):
            raise ValueError(f"{label}: row {line}: {c} must be a number, got {r[c]!r}") from None

    kw: dict = {}
    for c in (*COMPONENTS, *(s for s in SLOPES if s in columns)):
        kw[c] = np.array([[num(r, c, i) for r in g] for i, g in enumerate(by_mode)]).T
    kw["x"] = np.array([num(r, "x", 0) for r in by_mode[0]])
    kw["span"] = np.array([int(r["span"]) for r in by_mode[0]])
    for c, key in (("frequency_hz", "frequencies_hz"), ("damping_ratio", "damping_ratio"),
                   ("modal_mass", "modal_mass")):
        if c not in columns:
            continue
        per = [{num(r, c, i) for r in g} for i, g in enumerate(by_mode)]
        bad = [k + 1 for k, s in enumerate(per) if len(s) != 1]
        if bad:
            raise ValueError(f"{label}: mode {bad[0]} has more than one {c}")
        kw[key] = np.array([s.pop() for s in per])
    if "label" in columns:
        kw["labels"] = [g[0]["label"] for g in by_mode]
    return {**kw, **_scalars(label, header)}


def read_modes(path: str | os.PathLike) -> dict:
    """The ``modal_bridge`` keyword arguments a modes file holds (NPZ or CSV)."""
    p = Path(path)
    if p.suffix.lower() not in SUFFIXES:
        raise ValueError(f"a modes file ends in .npz or .csv, got {p.name!r}")
    try:
        return _read_npz(p) if p.suffix.lower() == ".npz" else _read_csv(p)
    except OSError as exc:
        raise ValueError(f"cannot read modes file {str(p)!r}: {exc.strerror}") from None


def load_modes(path: str | os.PathLike, **overrides) -> ModalBridge:
    """The ``ModalBridge`` of a modes file; ``overrides`` replace its keyword arguments.
    Errors name the file."""
    kw = {**read_modes(path), **overrides}
    kw.setdefault("name", Path(path).stem)
    try:
        return modal_bridge(**kw)
    except ValueError as exc:
        raise ValueError(f"{Path(path).name}: {exc}") from None


def station_data(model, **scalars) -> dict:
    """The ``modal_bridge`` keyword arguments of a ``BridgeModel``'s modes at its girder
    nodes (the native model exported; values and slopes, mass-normalised)."""
    ns = np.asarray(model.node_shapes)  # (n_spans, n_st, 5, n): Y, Y', theta, Z, Z'
    n = ns.shape[-1]
    flat = ns.reshape(-1, 5, n)
    return {"x": np.asarray(model.node_x).ravel(),
            "span": np.repeat(np.arange(1, ns.shape[0] + 1), ns.shape[1]),
            "lateral": flat[:, 0], "lateral_slope": flat[:, 1], "twist": flat[:, 2],
            "vertical": flat[:, 3], "vertical_slope": flat[:, 4],
            "frequencies_hz": np.asarray(model.frequencies_hz),
            "damping_ratio": np.asarray(model.damping_ratio),
            "labels": list(model.mode_labels), "track_eccentricity": model.track_eccentricity,
            "rail_height": model.rail_height, "mass_normalised": True, **scalars}


def _header_value(value) -> str:
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, str):
        return value
    return repr(float(value))


def write_modes(path: str | os.PathLike, data: dict) -> Path:
    """Write ``modal_bridge`` keyword arguments ``data`` as a modes file (NPZ or CSV by
    the suffix); floats as ``repr`` in CSV, so a CSV reads back exactly."""
    p = Path(path)
    if p.suffix.lower() == ".npz":
        out = {k: np.asarray(val) for k, val in data.items() if val is not None}
        if "labels" in out:
            out["labels"] = np.asarray([str(s) for s in data["labels"]])
        np.savez(p, **out)
        return p
    if p.suffix.lower() != ".csv":
        raise ValueError(f"a modes file ends in .npz or .csv, got {p.name!r}")
    lines = [f"# {k}: {_header_value(data[k])}" for k in SCALARS if data.get(k) is not None]
    comps = [c for c in (*COMPONENTS, *SLOPES) if data.get(c) is not None]
    per = [c for c in ("modal_mass",) if data.get(c) is not None]
    labels = data.get("labels")
    head = ["mode", "frequency_hz", "damping_ratio", *per, *(["label"] if labels else []),
            "span", "x", *comps]
    lines.append(",".join(head))
    f = np.asarray(data["frequencies_hz"], dtype=float)
    zeta = np.broadcast_to(np.asarray(data["damping_ratio"], dtype=float), f.shape)
    for k in range(f.size):
        lead = [str(k + 1), repr(float(f[k])), repr(float(zeta[k]))]
        lead += [repr(float(np.ravel(data[c])[k])) for c in per]
        lead += [str(labels[k])] if labels else []
        for i, (s, x) in enumerate(zip(data["span"], data["x"], strict=True)):
            vals = [repr(float(np.asarray(data[c])[i, k])) for c in comps]
            lines.append(",".join([*lead, str(int(s)), repr(float(x)), *vals]))
    p.write_text("\n".join(lines) + "\n")
    return p
