"""Sweep files: parsing, validation and the design (grid or random) they describe.

A sweep file is YAML (or the same mapping in Python)::

    name: paper_grid              # names the default output file <name>.parquet
    design: grid                  # 'grid' (every combination) or 'random'
    seeds: [1, 2, 3]              # irregularity seeds, or {start: 1, count: 3}
    preset: paper_literal         # optional (default); the named scenario the keys change
    controller: passive           # optional; or sweep it under parameters
    parameters:                   # swept keys: grid -> non-empty lists of values
      speed_kmh: [50, 70, 90]
      load: [AW0, AW2]
    fixed:                        # optional: one value per key for every row
      n_cars: 4
      n_modes: 40
    out: results/paper.parquet    # optional; relative to the current directory

``design: random`` draws ``samples`` points with ``numpy.random.default_rng(random_seed)``;
each parameter is then a list (uniform choice), ``{choice: [...]}``,
``{uniform: [lo, hi]}`` (numbers) or ``{integers: [lo, hi]}`` (integers, both ends
included). Every point runs with every seed.

Keys (``PARAMETER_KEYS``, made from ``limenv.sim.config.FIELD_SPECS``) are the scalar
fields of :class:`limenv.sim.Scenario` (``speed_kmh``, ``load``, ``n_cars``,
``irregularity``, ``band``, ``short_wave``, ``contact``, ``run_in``, ``run_out``,
``taper``, ``dt``, ``lim_tol``, ``plate_follows_track``, ...; ``irregularity`` is a
spectrum name or the path of a measured profile CSV, relative to the current directory,
e.g. ``irregularity: [track/up.csv, track/down.csv]``), the scalar fields of
:class:`limenv.bridge.BridgeConfig` (``n_spans``, ``n_modes``, ``span_length``,
``damping_ratio``, ...), ``bridge`` (the path of a bridge file, relative to the current
directory, or a shipped name; docs/BRIDGES.md "Your own bridge"; the bridge keys above then change
that file's bridge), those of the other nested configurations under their field's name
(``hertz.wheel_radius``, ``creep.friction``, ``vehicle.car_body_mass``, ...),
``preset`` (``limenv.sim.presets.PRESETS``: the scenario the other keys change, default
``paper_literal``) and ``controller``. Everything is checked, and every scenario built,
before any passage runs; errors name the key.
"""

from __future__ import annotations

import itertools
from dataclasses import MISSING, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from limenv import validation as v
from limenv.sim.config import FIELD_SPECS, Scenario
from limenv.sim.passage import scenario_from
from limenv.sim.presets import DEFAULT_PRESET, PRESET_NAMES, PRESETS
from limenv.sweep.controllers import resolve_controller
from limenv.sweep.task import Task, row_key
from limenv.track.source import resolve_irregularity

DESIGNS = ("grid", "random")
TOP_KEYS = ("name", "description", "design", "seeds", "preset", "controller", "parameters",
            "fixed", "samples", "random_seed", "out")
RANDOM_RULES = ("choice", "uniform", "integers")


def _scalar_fields(cls) -> dict[str, type]:
    """Field name -> type of the default, for the fields of a config a sweep may set."""
    out = {}
    for f in fields(cls):
        default = f.default if f.default is not MISSING else None
        if isinstance(default, bool | int | float | str):
            out[f.name] = type(default)
    return out


# The type of a sweep value per kind of scenario field (limenv.sim.config.FieldSpec)
_KIND_TYPES = {"number": float, "integer": int, "name": str, "flag": bool, "band": tuple}
# Scenario fields of a scalar kind: key -> field and key -> type (FieldSpec.sweep_key)
SCENARIO_FIELDS = {spec.sweep_key: name for name, spec in FIELD_SPECS.items()
                   if spec.kind != "config"}
SCENARIO_KEYS = {key: _KIND_TYPES[FIELD_SPECS[name].kind]
                 for key, name in SCENARIO_FIELDS.items()}
# The scalar sub-fields of the nested configs (bridge, vehicle, hertz, creep): key ->
# (config field, sub-field), under the config's prefix (FieldSpec.sweep_key: '' for the
# bridge, whose keys are flat: n_modes, n_spans, ...; 'hertz.' for the others: hertz.
# wheel_radius, ...)
CONFIG_FIELDS = {f"{spec.sweep_key}{sub}": (name, sub)
                 for name, spec in FIELD_SPECS.items() if spec.kind == "config"
                 for sub in _scalar_fields(type(getattr(Scenario(), name)))
                 if f"{spec.sweep_key}{sub}" not in SCENARIO_FIELDS}
CONFIG_KEYS = {key: _scalar_fields(type(getattr(Scenario(), name)))[sub]
               for key, (name, sub) in CONFIG_FIELDS.items()}
BRIDGE_KEYS = {k: CONFIG_KEYS[k] for k, (name, _sub) in CONFIG_FIELDS.items()
               if name == "bridge"}
# The configs a file gives (FieldSpec.file), under the field's name: key -> field
FILE_FIELDS = {name: name for name, spec in FIELD_SPECS.items()
               if spec.kind == "config" and spec.file}
PARAMETER_KEYS = {**SCENARIO_KEYS, **CONFIG_KEYS, **dict.fromkeys(FILE_FIELDS, str),
                  "controller": str, "preset": str}
CHOICES = {**{spec.sweep_key: spec.choices() for spec in FIELD_SPECS.values()
              if spec.choices is not None}, "preset": PRESET_NAMES}


def check_value(where: str, key: str, value: Any) -> Any:
    """``value`` converted to the type of scenario key ``key``; ValueError naming ``where``."""
    kind = PARAMETER_KEYS[key]
    if kind is bool:
        if not isinstance(value, bool):
            raise ValueError(f"{where} must be true or false, got {value!r}")
        return value
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{where} must be an integer, got {value!r}")
        return value
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{where} must be a number, got {value!r}")
        return float(value)
    if kind is tuple:
        if (not isinstance(value, list | tuple) or len(value) != 2
                or any(isinstance(x, bool) or not isinstance(x, int | float) for x in value)):
            raise ValueError(f"{where} must be a pair of numbers [shortest, longest], "
                             f"got {value!r}")
        return (float(value[0]), float(value[1]))
    if not isinstance(value, str):
        raise ValueError(f"{where} must be a string, got {value!r}")
    if key in CHOICES:
        v.one_of(where, value, CHOICES[key])
    if key == "irregularity":  # a spectrum name or a profile CSV path: read and checked here
        resolve_irregularity(where, value)
    if key in FILE_FIELDS:  # a file (e.g. a bridge file): read and checked here
        FIELD_SPECS[FILE_FIELDS[key]].check(where, value)
    if key == "controller":
        try:
            resolve_controller(value)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
    return value


def _check_key(section: str, key: Any) -> None:
    if key not in PARAMETER_KEYS:
        raise ValueError(f"{section}: unknown key {key!r}; known keys: "
                         f"{', '.join(sorted(PARAMETER_KEYS))}")


def build_scenario(params: dict[str, Any]) -> Scenario:
    """The scenario of one design point (scenario and config keys from the preset
    ``params['preset']``, default ``DEFAULT_PRESET``; not 'controller')."""
    base = PRESETS[params.get("preset", DEFAULT_PRESET)]
    scenario_fields = {SCENARIO_FIELDS[k]: params[k] for k in params if k in SCENARIO_FIELDS}
    # a config from its file (key FILE_FIELDS), then its sub-keys on top
    starts = {name: FIELD_SPECS[name].check(key, params[key])
              for key, name in FILE_FIELDS.items() if key in params}
    configs: dict[str, dict[str, Any]] = {name: {} for name in starts}
    for key in params:
        if key in CONFIG_FIELDS:
            name, sub = CONFIG_FIELDS[key]
            configs.setdefault(name, {})[sub] = params[key]
    for name, subs in configs.items():
        scenario_fields[name] = replace(starts.get(name, getattr(base, name)), **subs)
    return scenario_from(base, **scenario_fields)


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: the design points crossed with the seeds, in row order."""

    name: str
    design: str
    seeds: tuple[int, ...]
    points: tuple[dict[str, Any], ...]  # swept + fixed values per point, incl. 'controller'
    swept: tuple[str, ...]  # keys under 'parameters' (the groups of the statistics)
    source: dict[str, Any] = field(default_factory=dict)  # the mapping as read
    description: str = ""
    out: str | None = None

    def tasks(self) -> list[Task]:
        """One task per (point, seed), seeds fastest; identical passages appear once (a
        measured profile, which no seed changes, runs once with seed None)."""
        out, seen = [], set()
        for params in self.points:
            scenario = build_scenario(params)
            controller = params["controller"]
            for seed in (None,) if scenario.profile is not None else self.seeds:
                key = row_key(scenario, seed, controller)
                if key not in seen:
                    seen.add(key)
                    out.append(Task(key, scenario, seed, controller, dict(params)))
        return out

    @property
    def group_by(self) -> tuple[str, ...]:
        """Columns the statistics over seeds group by: the swept keys."""
        return self.swept

    def default_out(self) -> Path:
        return Path(self.out) if self.out else Path(f"{self.name}.parquet")


def _seeds(value: Any) -> tuple[int, ...]:
    if isinstance(value, dict):
        unknown = sorted(set(value) - {"start", "count"})
        if unknown:
            raise ValueError(f"seeds: unknown key {unknown[0]!r}; use start and count")
        start = v.integer("seeds.start", value.get("start", 1), 0)
        count = v.integer("seeds.count", value.get("count"), 1)
        return tuple(range(start, start + count))
    if not isinstance(value, list) or not value:
        raise ValueError(f"seeds must be a non-empty list of integers or {{start, count}}, "
                         f"got {value!r}")
    seeds = tuple(v.integer(f"seeds[{i}]", s, 0) for i, s in enumerate(value))
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds has repeated values: {list(seeds)}")
    return seeds


def _grid_values(key: str, value: Any) -> list[Any]:
    where = f"parameters.{key}"
    if not isinstance(value, list):
        raise ValueError(f"{where} must be a list of values for design 'grid', got {value!r}")
    if not value:
        raise ValueError(f"{where} is empty: a grid needs at least one value")
    values = [check_value(f"{where}[{i}]", key, x) for i, x in enumerate(value)]
    if len(set(values)) != len(values):
        raise ValueError(f"{where} has repeated values: {value!r}")
    return values


def _random_rule(key: str, value: Any) -> tuple[str, list[Any]]:
    where = f"parameters.{key}"
    if isinstance(value, list):
        value = {"choice": value}
    if not isinstance(value, dict) or len(value) != 1:
        raise ValueError(f"{where} must be a list or one of {{choice: [...]}}, "
                         f"{{uniform: [lo, hi]}}, {{integers: [lo, hi]}}; got {value!r}")
    (rule, args), = value.items()
    if rule not in RANDOM_RULES:
        raise ValueError(f"{where}: unknown rule {rule!r}; use one of {', '.join(RANDOM_RULES)}")
    where = f"{where}.{rule}"
    if not isinstance(args, list) or not args:
        raise ValueError(f"{where} must be a non-empty list, got {args!r}")
    if rule == "choice":
        return rule, [check_value(f"{where}[{i}]", key, x) for i, x in enumerate(args)]
    if PARAMETER_KEYS[key] is not (float if rule == "uniform" else int):
        raise ValueError(f"{where}: {key} is not {'a number' if rule == 'uniform' else 'an integer'} "
                         f"parameter")
    if len(args) != 2:
        raise ValueError(f"{where} must be [lo, hi], got {args!r}")
    lo, hi = (check_value(f"{where}[{i}]", key, x) for i, x in enumerate(args))
    if hi < lo:
        raise ValueError(f"{where} must have lo <= hi, got {args!r}")
    return rule, [lo, hi]


def _draw(rng: np.random.Generator, key: str, rule: str, args: list[Any]) -> Any:
    if rule == "choice":
        return args[int(rng.integers(len(args)))]
    if rule == "uniform":
        return float(rng.uniform(args[0], args[1]))
    return int(rng.integers(args[0], args[1], endpoint=True))


def parse_sweep(data: Any, *, name: str = "sweep") -> SweepSpec:
    """Validate a sweep mapping (as loaded from YAML) and build every scenario of it.

    Raises ValueError naming the offending key before any passage runs.
    """
    if not isinstance(data, dict):
        raise ValueError(f"a sweep file must be a mapping of keys, got {type(data).__name__}")
    for key in data:
        if key not in TOP_KEYS:
            raise ValueError(f"unknown key {key!r}; known keys: {', '.join(TOP_KEYS)}")
    for key in ("name", "description", "out"):
        if key in data and not isinstance(data[key], str):
            raise ValueError(f"{key} must be a string, got {data[key]!r}")
    design = data.get("design", "grid")
    v.one_of("design", design, DESIGNS)
    if "seeds" not in data:
        raise ValueError("seeds is missing: give a list of irregularity seeds or {start, count}")
    seeds = _seeds(data["seeds"])
    parameters = data.get("parameters", {})
    fixed = data.get("fixed") or {}
    for section, value in (("parameters", parameters), ("fixed", fixed)):
        if not isinstance(value, dict):
            raise ValueError(f"{section} must be a mapping of keys to values, got {value!r}")
        for key in value:
            _check_key(section, key)
    if not parameters:
        raise ValueError("parameters is empty: a sweep needs at least one swept key")
    top = {k for k in ("controller", "preset") if k in data}
    both = sorted(set(parameters) & (set(fixed) | top))
    if both:
        raise ValueError(f"{both[0]!r} is both swept (parameters) and fixed")
    clash = sorted(top & set(fixed))
    if clash:
        raise ValueError(f"{clash[0]} is given both at the top level and under fixed")
    base = {k: check_value(f"fixed.{k}", k, x) for k, x in fixed.items()}
    base.setdefault("controller", check_value("controller", "controller",
                                              data.get("controller", "passive")))
    if "preset" not in parameters:  # every row names the preset it starts from
        base.setdefault("preset", check_value("preset", "preset",
                                              data.get("preset", DEFAULT_PRESET)))

    if design == "grid":
        for key in ("samples", "random_seed"):
            if key in data:
                raise ValueError(f"{key} is only used by design 'random'")
        axes = {k: _grid_values(k, x) for k, x in parameters.items()}
        points = [{**base, **dict(zip(axes, combo, strict=True))}
                  for combo in itertools.product(*axes.values())]
    else:
        if "samples" not in data:
            raise ValueError("samples is missing: design 'random' needs the number of points")
        samples = v.integer("samples", data["samples"], 1)
        random_seed = v.integer("random_seed", data.get("random_seed", 0), 0)
        rules = {k: _random_rule(k, x) for k, x in parameters.items()}
        rng = np.random.default_rng(random_seed)
        points = [{**base, **{k: _draw(rng, k, *r) for k, r in rules.items()}}
                  for _ in range(samples)]

    for params in points:
        try:
            build_scenario(params)
        except ValueError as exc:
            point = {k: params[k] for k in parameters}
            raise ValueError(f"point {point}: {exc}") from None
    return SweepSpec(name=data.get("name", name), design=design, seeds=seeds,
                     points=tuple(points), swept=tuple(parameters), source=dict(data),
                     description=data.get("description", ""), out=data.get("out"))


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a YAML sweep file; the name defaults to the file's stem."""
    import yaml

    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ValueError(f"cannot read sweep file {str(path)!r}: {exc.strerror}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f"{path}: not valid YAML: {exc}") from None
    try:
        return parse_sweep(data, name=path.stem)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
