"""Sweep files: parsing, validation and the design (grid or random) they describe.

A sweep file is YAML (or the same mapping in Python)::

    name: paper_grid              # names the default output file <name>.parquet
    design: grid                  # 'grid' (every combination) or 'random'
    seeds: [1, 2, 3]              # irregularity seeds, or {start: 1, count: 3}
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

Keys are the scalar fields of :class:`limenv.sim.Scenario` (``speed_kmh``, ``load``,
``n_cars``, ``irregularity``, ``band``, ``short_wave``, ``contact``, ``run_in``, ``run_out``, ``taper``,
``dt``, ...; ``irregularity`` is a spectrum name or the path of a measured profile CSV,
relative to the current directory, e.g. ``irregularity: [track/up.csv, track/down.csv]``),
the scalar fields of :class:`limenv.bridge.BridgeConfig` (``n_spans``, ``n_modes``,
``span_length``, ``damping_ratio``, ...) and ``controller``. Everything is checked,
and every scenario built, before any passage runs; errors name the key.
"""

from __future__ import annotations

import itertools
from dataclasses import MISSING, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from limenv import validation as v
from limenv.bridge import BridgeConfig
from limenv.sim.config import Scenario
from limenv.sim.contacts import CONTACT_MODES
from limenv.sim.passage import scenario_from
from limenv.sweep.controllers import resolve_controller
from limenv.sweep.task import Task, row_key
from limenv.track.shortwave import SHORT_WAVE_NAMES
from limenv.track.source import resolve_irregularity
from limenv.vehicle import LOAD_CASES

DESIGNS = ("grid", "random")
TOP_KEYS = ("name", "description", "design", "seeds", "controller", "parameters", "fixed",
            "samples", "random_seed", "out")
RANDOM_RULES = ("choice", "uniform", "integers")


def _scalar_fields(cls) -> dict[str, type]:
    """Field name -> type of the default, for the fields a sweep may set."""
    out = {}
    for f in fields(cls):
        default = f.default if f.default is not MISSING else None
        if isinstance(default, bool | int | float | str | tuple):
            out[f.name] = type(default)
    return out


SCENARIO_KEYS = {**_scalar_fields(Scenario), "band": tuple}  # band's default is None
BRIDGE_KEYS = {k: t for k, t in _scalar_fields(BridgeConfig).items() if k not in SCENARIO_KEYS}
PARAMETER_KEYS = {**SCENARIO_KEYS, **BRIDGE_KEYS, "controller": str}
CHOICES = {"load": LOAD_CASES, "short_wave": SHORT_WAVE_NAMES, "contact": CONTACT_MODES}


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
    """The scenario of one design point (scenario and bridge keys; not 'controller')."""
    bridge_fields = {k: params[k] for k in params if k in BRIDGE_KEYS}
    scenario_fields = {k: params[k] for k in params if k in SCENARIO_KEYS}
    return scenario_from(bridge=replace(BridgeConfig(), **bridge_fields), **scenario_fields)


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
    both = sorted(set(parameters) & (set(fixed) | ({"controller"} if "controller" in data
                                                    else set())))
    if both:
        raise ValueError(f"{both[0]!r} is both swept (parameters) and fixed")
    if "controller" in fixed and "controller" in data:
        raise ValueError("controller is given both at the top level and under fixed")
    base = {k: check_value(f"fixed.{k}", k, x) for k, x in fixed.items()}
    base.setdefault("controller", check_value("controller", "controller",
                                              data.get("controller", "passive")))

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
