"""Bridge files: the YAML form of a ``BridgeConfig`` (docs/BRIDGES.md "Your own bridge").

``load_bridge(path)`` reads a bridge file and returns the ``BridgeConfig`` it describes;
``bridge_yaml(cfg)`` writes one. The paper's bridge ships as ``data/paper.yaml``
(``PAPER_BRIDGE_FILE``, shipped name ``paper``) and loads as ``BridgeConfig()``.

The file describes spans, girder sections, piers, bearings, secondary load, track,
modes, damping and calibration. The frame model (``limenv.bridge.fem``) builds equal
simply supported spans of one section on equal piers; a file that asks for more (spans
of different lengths or sections, continuous girders, piers of different heights) is
refused with a message that says so. Every error is one line ``FILE:LINE: FIELD ...``
with the line of the offending entry (YAML node marks, 1-based).
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, fields
from functools import lru_cache
from pathlib import Path

from limenv.bridge.config import DAMPING_MODELS, BoxSectionConfig, BridgeConfig, PierConfig
from limenv.validation import file_version

FORMAT = "limenv-bridge 1"
DATA = Path(__file__).resolve().parent / "data"
PAPER_BRIDGE_FILE = DATA / "paper.yaml"
CONTINUITY = ("simply_supported", "continuous")
BEARINGS = ("fixed_sliding",)
# plain YAML 1.1 scalars PyYAML leaves as strings, such as 3.45e10 (no point, no sign)
_FLOAT = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


class BridgeFileError(ValueError):
    """A bad bridge file: one line ``FILE:LINE: FIELD must be ..., got ...``."""


@dataclass(frozen=True)
class _Num:
    """A number in [lo, hi] (open ends as flagged) in ``unit``; ``integer``: an int."""

    lo: float
    hi: float
    unit: str = ""
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False
    optional_null: bool = False  # null is accepted (kept as None)

    def text(self) -> str:
        kind = "an integer" if self.integer else "a number"
        left, right = "(" if self.lo_open else "[", ")" if self.hi_open else "]"
        unit = f" {self.unit}" if self.unit else ""
        null = " or null" if self.optional_null else ""
        return f"{kind} in {left}{self.lo:g}, {self.hi:g}{right}{unit}{null}"


_LENGTH = _Num(0.0, 200.0, "m", lo_open=True)
_THICK = _Num(0.0, 5.0, "m", lo_open=True)
_HAUNCH = _Num(0.0, 5.0, "m")
_WIDTH = _Num(0.0, 50.0, "m", lo_open=True)
_DENSITY = _Num(0.0, 20000.0, "kg/m^3", lo_open=True)
_MODULUS = _Num(0.0, 1e12, "Pa", lo_open=True)
_POISSON = _Num(-1.0, 0.5, "", lo_open=True, hi_open=True)
_HZ = _Num(0.0, 1000.0, "Hz", lo_open=True)

SECTION_KEYS = {
    "height": _Num(0.0, 20.0, "m", lo_open=True), "top_width": _WIDTH, "bottom_width": _WIDTH,
    "web_top_spacing": _WIDTH, "top_thickness": _THICK, "cantilever_thickness": _THICK,
    "bottom_thickness": _THICK, "web_thickness": _THICK, "top_haunch_width": _HAUNCH,
    "top_haunch_depth": _HAUNCH, "bottom_haunch_width": _HAUNCH,
    "bottom_haunch_depth": _HAUNCH, "density": _DENSITY}
PIER_SECTION_KEYS = {"depth": _WIDTH, "width": _WIDTH, "elastic_modulus": _MODULUS,
                     "poisson_ratio": _POISSON, "density": _DENSITY}
GROUPS = {
    "girder": {"continuity": CONTINUITY, "elements_per_span": _Num(1, 200, integer=True),
               "elastic_modulus": _MODULUS, "poisson_ratio": _POISSON},
    "secondary": {"load": _Num(0.0, 1e7, "N/m"), "height": _Num(0.0, 20.0, "m"),
                  "gravity": _Num(0.0, 100.0, "m/s^2", lo_open=True)},
    "track": {"eccentricity": _Num(0.0, 50.0, "m"), "rail_height": _Num(0.0, 20.0, "m")},
    "damping": {"model": DAMPING_MODELS, "ratio": _Num(0.0, 1.0, "", hi_open=True),
                "rayleigh_upper_hz": _Num(0.0, 1000.0, "Hz", lo_open=True,
                                          optional_null=True)},
    "calibration": {"enabled": bool, "vertical_hz": _HZ, "lateral_hz": _HZ},
}
TOP_KEYS = ("format", "name", "description", "spans", "girder", "sections", "piers",
            "pier_sections", "bearings", "secondary", "track", "modes", "damping",
            "calibration")
# BridgeConfig field of each group entry (the others: sections, piers)
_CONFIG_FIELD = {
    ("girder", "elements_per_span"): "elements_per_span",
    ("girder", "elastic_modulus"): "girder_elastic_modulus",
    ("girder", "poisson_ratio"): "girder_poisson_ratio",
    ("secondary", "load"): "secondary_load", ("secondary", "height"): "secondary_height",
    ("secondary", "gravity"): "gravity", ("track", "eccentricity"): "track_eccentricity",
    ("track", "rail_height"): "rail_height", ("damping", "model"): "damping_model",
    ("damping", "ratio"): "damping_ratio", ("damping", "rayleigh_upper_hz"): "rayleigh_upper_hz",
    ("calibration", "enabled"): "calibrate", ("calibration", "vertical_hz"): "target_vertical_hz",
    ("calibration", "lateral_hz"): "target_lateral_hz",
}


class _Reader:
    """Walks the composed YAML nodes of one file, raising ``BridgeFileError`` with marks."""

    def __init__(self, label: str):
        import yaml

        self.label = label
        self.yaml = yaml
        self.constructor = yaml.constructor.SafeConstructor()

    def fail(self, node, text: str) -> BridgeFileError:
        line = node.start_mark.line + 1 if node is not None else 1
        return BridgeFileError(f"{self.label}:{line}: {text}")

    def scalar(self, node):
        if not isinstance(node, self.yaml.ScalarNode):
            return node  # a mapping or sequence where a value belongs: named by the caller
        return self.constructor.construct_object(node, deep=True)

    def mapping(self, where: str, node, required=(), optional=(), at=None) -> dict:
        """The entries of a mapping node: key -> (key node, value node); a missing key is
        reported at ``at`` (the key naming the mapping), else at the mapping's start."""
        if not isinstance(node, self.yaml.MappingNode):
            raise self.fail(node, f"{where} must be a mapping of keys, got {self._shown(node)}")
        out = {}
        accepted = tuple(dict.fromkeys((*required, *optional)))
        for key_node, value_node in node.value:
            key = self.scalar(key_node)
            if accepted and key not in accepted:
                raise self.fail(key_node, f"{where + ': ' if where else ''}unknown key "
                                          f"{key!r}; known keys: {', '.join(accepted)}")
            if key in out:
                raise self.fail(key_node, f"{where}: key {key!r} is given twice")
            out[key] = (key_node, value_node)
        for key in required:
            if key not in out:
                raise self.fail(at or node, f"{self._join(where, key)} is missing")
        return out

    def sequence(self, where: str, node) -> list:
        if not isinstance(node, self.yaml.SequenceNode) or not node.value:
            raise self.fail(node, f"{where} must be a non-empty list, got {self._shown(node)}")
        return list(node.value)

    def number(self, where: str, node, rule: _Num):
        value = self.scalar(node)
        if value is None and rule.optional_null:
            return None
        if (isinstance(value, str) and node.style is None and _FLOAT.fullmatch(value)
                and not rule.integer):
            value = float(value)
        ok_type = (isinstance(value, int) if rule.integer else isinstance(value, int | float))
        if isinstance(value, bool) or not ok_type:
            raise self.fail(node, f"{where} must be {rule.text()}, got {self._shown(node)}")
        x = float(value)
        bad_lo = x <= rule.lo if rule.lo_open else x < rule.lo
        bad_hi = x >= rule.hi if rule.hi_open else x > rule.hi
        if bad_lo or bad_hi or x != x:
            raise self.fail(node, f"{where} must be {rule.text()}, got {value!r}")
        return int(value) if rule.integer else x

    def name(self, where: str, node, choices) -> str:
        value = self.scalar(node)
        if not isinstance(value, str) or value not in choices:
            raise self.fail(node, f"{where} must be one of {', '.join(choices)}, "
                                  f"got {self._shown(node)}")
        return value

    def flag(self, where: str, node) -> bool:
        value = self.scalar(node)
        if not isinstance(value, bool):
            raise self.fail(node, f"{where} must be true or false, got {self._shown(node)}")
        return value

    def value(self, where: str, node, rule):
        if isinstance(rule, _Num):
            return self.number(where, node, rule)
        if rule is bool:
            return self.flag(where, node)
        return self.name(where, node, rule)

    def _shown(self, node) -> str:
        if isinstance(node, self.yaml.MappingNode):
            return "a mapping"
        if isinstance(node, self.yaml.SequenceNode):
            return "a list"
        return repr(self.scalar(node))

    @staticmethod
    def _join(where: str, key: str) -> str:
        return f"{where}.{key}" if where else key


def _named_block(r: _Reader, where: str, entries: dict, keys: dict) -> dict:
    """The named sections of ``sections`` / ``pier_sections``: name -> (config kwargs, its
    node, key -> value node)."""
    out = {}
    block = r.mapping(where, entries[where][1])
    for name, (key_node, node) in block.items():
        items = r.mapping(f"{where}.{name}", node, required=tuple(keys), at=key_node)
        out[name] = ({k: r.value(f"{where}.{name}.{k}", n, keys[k])
                      for k, (_kn, n) in items.items()}, node,
                     {k: n for k, (_kn, n) in items.items()})
    return out


def _same(r: _Reader, where: str, items: list, what: str, why: str) -> None:
    """Every entry of ``items`` ((value, node)) equals the first, else refused."""
    first = items[0][0]
    for i, (value, node) in enumerate(items[1:], start=1):
        if value != first:
            raise r.fail(node, f"{where}[{i}].{what} {value!r} differs from {where}[0].{what} "
                               f"{first!r}: {why}")


def _section_name(r: _Reader, label: str, node, sections: dict, table: str) -> tuple:
    """(name, node) of a reference ``label`` to an entry of the file's ``table`` of
    sections, or the error naming the entries."""
    name = r.scalar(node)
    if not isinstance(name, str) or name not in sections:
        raise r.fail(node, f"{label} must name an entry of {table} "
                           f"({', '.join(sections) or 'none given'}), got {name!r}")
    return name, node


def _spans(r: _Reader, entries: dict, sections: dict) -> tuple[int, float, str]:
    nodes = r.sequence("spans", entries["spans"][1])
    lengths, names = [], []
    for i, node in enumerate(nodes):
        items = r.mapping(f"spans[{i}]", node, required=("length", "section"))
        lengths.append((r.number(f"spans[{i}].length", items["length"][1], _LENGTH),
                        items["length"][1]))
        names.append(_section_name(r, f"spans[{i}].section", items["section"][1], sections,
                                   "sections"))
    _same(r, "spans", lengths, "length", "the frame model builds equal spans; give every "
                                          "span the same length")
    _same(r, "spans", names, "section", "the frame model builds one girder section; give "
                                         "every span the same section")
    return len(nodes), lengths[0][0], names[0][0]


def _piers(r: _Reader, entries: dict, n_spans: int, pier_sections: dict):
    """PierConfig kwargs of the (equal) piers and their section's name; None, None without
    piers."""
    if n_spans == 1:
        if "piers" in entries:
            raise r.fail(entries["piers"][0], "piers: a single span has no intermediate "
                                              "support; leave piers out")
        return None, None
    if "piers" not in entries:
        raise r.fail(None, f"piers is missing: {n_spans} spans need {n_spans - 1} piers")
    nodes = r.sequence("piers", entries["piers"][1])
    if len(nodes) != n_spans - 1:
        raise r.fail(entries["piers"][0], f"piers must list {n_spans - 1} piers (one per "
                                          f"intermediate support of {n_spans} spans), got "
                                          f"{len(nodes)}")
    heights, names, elements = [], [], []
    for i, node in enumerate(nodes):
        items = r.mapping(f"piers[{i}]", node, required=("height", "section"),
                          optional=("elements",))
        heights.append((r.number(f"piers[{i}].height", items["height"][1], _LENGTH),
                        items["height"][1]))
        names.append(_section_name(r, f"piers[{i}].section", items["section"][1],
                                   pier_sections, "pier_sections"))
        n_el = (r.number(f"piers[{i}].elements", items["elements"][1],
                         _Num(1, 100, integer=True))
                if "elements" in items else PierConfig.n_elements)
        elements.append((n_el, items.get("elements", items["height"])[1]))
    why = "the frame model builds equal piers"
    _same(r, "piers", heights, "height", why + "; give every pier the same height")
    _same(r, "piers", names, "section", why + "; give every pier the same section")
    _same(r, "piers", elements, "elements", why + "; give every pier the same elements")
    return {"height": heights[0][0], "n_elements": elements[0][0],
            **pier_sections[names[0][0]][0]}, names[0][0]


def _groups(r: _Reader, entries: dict) -> tuple[dict, dict]:
    """BridgeConfig kwargs of the optional groups and the node of each config field."""
    kwargs, where = {}, {}
    for group, keys in GROUPS.items():
        if group not in entries:
            continue
        items = r.mapping(group, entries[group][1], optional=tuple(keys))
        for key, (_kn, node) in items.items():
            value = r.value(f"{group}.{key}", node, keys[key])
            if (group, key) == ("girder", "continuity"):
                if value != "simply_supported":
                    raise r.fail(node, "girder.continuity 'continuous' is not built: the frame "
                                       "model has simply supported spans only (give "
                                       "simply_supported, or import the modes of a continuous "
                                       "girder: docs/BRIDGES.md \"Your own bridge\")")
                continue
            kwargs[_CONFIG_FIELD[group, key]] = value
            where[_CONFIG_FIELD[group, key]] = (f"{group}.{key}", node)
    return kwargs, where


def _parse(r: _Reader, root) -> BridgeConfig:
    entries = r.mapping("", root, required=("format", "spans", "sections"),
                        optional=TOP_KEYS)
    fmt = r.scalar(entries["format"][1])
    if fmt != FORMAT:
        raise r.fail(entries["format"][1], f"format must be {FORMAT!r}, got {fmt!r}")
    for key in ("name", "description"):
        if key in entries and not isinstance(r.scalar(entries[key][1]), str):
            raise r.fail(entries[key][1], f"{key} must be a string")
    sections = _named_block(r, "sections", entries, SECTION_KEYS)
    pier_sections = (_named_block(r, "pier_sections", entries, PIER_SECTION_KEYS)
                     if "pier_sections" in entries else {})
    n_spans, length, section = _spans(r, entries, sections)
    pier, pier_name = _piers(r, entries, n_spans, pier_sections)
    if "bearings" in entries:
        r.name("bearings", entries["bearings"][1], BEARINGS)
    kwargs, where = _groups(r, entries)
    if pier is not None:
        for key, node in pier_sections[pier_name][2].items():
            where[f"pier.{key}"] = (f"pier_sections.{pier_name}.{key}", node)
    if "modes" in entries:
        kwargs["n_modes"] = r.number("modes", entries["modes"][1], _Num(1, 100000, integer=True))
        where["n_modes"] = ("modes", entries["modes"][1])
    section_kw, section_node, section_items = sections[section]
    for key, node in section_items.items():
        where[f"section.{key}"] = (f"sections.{section}.{key}", node)
    try:
        box = BoxSectionConfig(**section_kw)
        pier_cfg = PierConfig(**pier) if pier is not None else PierConfig()
        return BridgeConfig(n_spans=n_spans, span_length=length, section=box, pier=pier_cfg,
                            **kwargs)
    except ValueError as exc:  # the checks that involve several fields
        text = str(exc)
        field = text.split(" ", 1)[0]
        name, node = where.get(field, (field, section_node if field.startswith("section")
                                       else root))
        raise r.fail(node, text.replace(field, name, 1)) from None


def parse_bridge(text: str, label: str = "<bridge>") -> BridgeConfig:
    """The ``BridgeConfig`` of the bridge-file text ``text`` (``label`` names it in errors)."""
    r = _Reader(label)
    try:
        root = r.yaml.compose(text)
    except r.yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else 1
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise BridgeFileError(f"{label}:{line}: not valid YAML: {problem}") from None
    if root is None:
        raise BridgeFileError(f"{label}:1: the file is empty; a bridge file starts with "
                              f"format: {FORMAT}")
    return _parse(r, root)


def shipped_bridges() -> tuple[str, ...]:
    """The names of the bridge files shipped with the package (``data/*.yaml``)."""
    return tuple(sorted(p.stem for p in DATA.glob("*.yaml")))


def bridge_path(value: str | os.PathLike) -> Path:
    """The file a bridge value names: a path, or the name of a shipped file."""
    path = Path(value)
    if not path.exists() and isinstance(value, str) and value in shipped_bridges():
        return DATA / f"{value}.yaml"
    return path


@lru_cache(maxsize=16)
def _load(path: str, mtime_ns: int, size: int) -> BridgeConfig:
    return parse_bridge(Path(path).read_text(encoding="utf-8-sig"), Path(path).name)


def load_bridge(path: str | os.PathLike) -> BridgeConfig:
    """The ``BridgeConfig`` of the bridge file at ``path`` (or of a shipped file by name,
    e.g. ``'paper'``); read again only when the file changed. Raises ``BridgeFileError``
    (a ValueError) with ``FILE:LINE:`` for a bad file."""
    p = bridge_path(path)
    return _load(*file_version(p, "bridge file"))


def _yaml_number(x) -> str:
    if isinstance(x, bool) or x is None:
        return "null" if x is None else str(x).lower()
    if isinstance(x, int):
        return str(x)
    text = repr(float(x))
    return text.replace("e", ".0e", 1) if "e" in text and "." not in text.split("e")[0] \
        else text


def bridge_yaml(cfg: BridgeConfig, name: str = "") -> str:
    """The bridge file of ``cfg`` (``load`` of it gives ``cfg`` back, float for float)."""
    if cfg.plan_curvature:
        raise ValueError("plan_curvature: a curved girder has no bridge-file form (the file "
                         "describes a straight bridge; set BridgeConfig.plan_curvature, or "
                         "Scenario.curved_girder on a curved alignment)")
    n = _yaml_number
    sec = cfg.section
    pier = cfg.pier
    lines = [f"format: {FORMAT}"] + ([f"name: {name}"] if name else []) + ["spans:"]
    lines += [f"  - {{length: {n(cfg.span_length)}, section: girder}}"] * cfg.n_spans
    lines += ["girder:", "  continuity: simply_supported",
              f"  elements_per_span: {cfg.elements_per_span}",
              f"  elastic_modulus: {n(cfg.girder_elastic_modulus)}",
              f"  poisson_ratio: {n(cfg.girder_poisson_ratio)}", "sections:", "  girder:"]
    lines += [f"    {f.name}: {n(getattr(sec, f.name))}" for f in fields(BoxSectionConfig)]
    if cfg.n_spans > 1:
        lines += ["piers:"]
        lines += [f"  - {{height: {n(pier.height)}, section: pier, "
                  f"elements: {pier.n_elements}}}"] * (cfg.n_spans - 1)
        lines += ["pier_sections:", "  pier:"]
        lines += [f"    {k}: {n(getattr(pier, k))}" for k in PIER_SECTION_KEYS]
    lines += ["bearings: fixed_sliding"]
    for group in ("secondary", "track", "damping", "calibration"):
        lines.append(f"{group}:")
        for key in GROUPS[group]:
            value = getattr(cfg, _CONFIG_FIELD[group, key])
            lines.append(f"  {key}: {value if isinstance(value, str) else n(value)}")
    lines.insert(lines.index("damping:"), f"modes: {cfg.n_modes}")
    return "\n".join(lines) + "\n"
