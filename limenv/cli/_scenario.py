"""The scenario options of the subcommands, made from the scenario's field table
(``limenv.sim.config.FIELD_SPECS``): one option per field, with the flag, type, choices and
help of the field's spec, so an option means the same in every command that takes it and
a new field gets its option without an edit here.

``add_scenario_arguments`` adds the options of every field (``limenv simulate``); their
defaults are None, the preset's value (``--preset``). A nested configuration (``bridge``,
``vehicle``, ``hertz``, ``creep``) takes ``KEY=VALUE`` pairs for its scalar fields; one with
a file form (``bridge``) takes the file's path first: ``--bridge my.yaml n_modes=20``.
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

from limenv.sim.config import FIELD_SPECS, FieldSpec
from limenv.sim.presets import DEFAULT_PRESET, PRESET_NAMES, PRESETS
from limenv.track import SPECTRUM_NAMES

# The command line takes a measured profile with its own option (``--profile``), so its
# irregularity option names spectra only
CLI_CHOICES = {"irregularity": SPECTRUM_NAMES}
BAND_METAVAR = ("LAMBDA_MIN", "LAMBDA_MAX")
TRUE_WORDS, FALSE_WORDS = ("true", "1", "yes", "on"), ("false", "0", "no", "off")


def option_dest(name: str) -> str:
    """The ``argparse`` destination of field ``name``'s option (``--speed``: 'speed')."""
    return FIELD_SPECS[name].cli_flag[2:].replace("-", "_")


def _shown(value: Any) -> str:
    if isinstance(value, tuple | list):
        return " ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in value)
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def scenario_option(parser: argparse.ArgumentParser, name: str, *, flag: str | None = None,
                    default: Any = None, default_text: str | None = None) -> argparse.Action:
    """Add the option of scenario field ``name`` (``flag``: another flag for it) with
    ``default`` (None: the preset's), its help ending in ``default_text`` (None: the
    default, or the ``paper_literal`` preset's value)."""
    spec = FIELD_SPECS[name]
    if default_text is None and spec.kind == "config":
        default_text = "default: the preset's"
    if default_text is None:
        default_text = (f"default {_shown(default)}" if default is not None else
                        f"default: the preset's, {_shown(getattr(PRESETS[DEFAULT_PRESET], name))}"
                        f" in {DEFAULT_PRESET}")
    unit = f" [{spec.unit}]" if spec.unit not in ("", "-") else ""
    kw: dict[str, Any] = {"default": default, "help": f"{spec.help}{unit} ({default_text})"}
    if flag is None:
        kw["dest"] = option_dest(name)
    if spec.kind in ("number", "integer"):
        kw["type"] = float if spec.kind == "number" else int
    elif spec.kind == "name":
        choices = CLI_CHOICES.get(name) or (spec.choices() if spec.choices else None)
        if choices is not None:
            kw["choices"] = choices
    elif spec.kind == "flag":
        kw["action"] = argparse.BooleanOptionalAction
    elif spec.kind == "band":
        kw.update(type=float, nargs=2, metavar=BAND_METAVAR)
    else:  # a nested configuration
        keys = sorted(_config_fields(name))
        start = (f"a {spec.file} PATH, then optionally " if spec.file else "")
        kw.update(nargs="+", action="extend",
                  metavar="PATH|KEY=VALUE" if spec.file else "KEY=VALUE",
                  help=f"{spec.help}: {start}set its fields KEY ({', '.join(keys)}), e.g. "
                       f"{spec.cli_flag} {keys[0]}=... ({default_text})")
    return parser.add_argument(flag or spec.cli_flag, **kw)


def add_scenario_arguments(parser: argparse.ArgumentParser,
                           exclude: tuple[str, ...] = ()) -> None:
    """Add ``--preset`` and the option of every scenario field but ``exclude``."""
    parser.add_argument("--preset", default=DEFAULT_PRESET, choices=PRESET_NAMES,
                        help=f"the named scenario the other options change "
                             f"(limenv.sim.presets; default {DEFAULT_PRESET})")
    for name in FIELD_SPECS:
        if name not in exclude:
            scenario_option(parser, name)


def _config_fields(name: str) -> dict[str, type]:
    """The scalar fields of config field ``name``: field -> type of its default."""
    out = {}
    for f in dataclasses.fields(type(getattr(PRESETS[DEFAULT_PRESET], name))):
        default = f.default
        if isinstance(default, bool | int | float | str):
            out[f.name] = type(default)
    return out


def _config_value(flag: str, key: str, kind: type, text: str) -> Any:
    if kind is bool:
        if text.lower() not in (*TRUE_WORDS, *FALSE_WORDS):
            raise ValueError(f"{flag} {key}= must be true or false, got {text!r}")
        return text.lower() in TRUE_WORDS
    try:
        return kind(text)
    except ValueError:
        raise ValueError(f"{flag} {key}= must be {'an integer' if kind is int else 'a number'}"
                         f", got {text!r}") from None


def config_base(name: str, items: list[str], base) -> tuple[Any, list[str]]:
    """The config field ``name``'s option starts from ``base``, or from the file its first
    item names (fields with a file form: the item has no '='); returns that config and the
    remaining ``KEY=VALUE`` items."""
    spec = FIELD_SPECS[name]
    if spec.file and items and "=" not in items[0]:
        return spec.check(spec.cli_flag, items[0]), items[1:]
    return base, items


def config_changes(name: str, items: list[str]) -> dict[str, Any]:
    """The ``KEY=VALUE`` pairs of config field ``name``'s option as typed values;
    ValueError naming the option and the accepted keys."""
    flag = FIELD_SPECS[name].cli_flag
    accepted = _config_fields(name)
    out = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or key not in accepted:
            raise ValueError(f"{flag} takes KEY=VALUE with KEY one of "
                             f"{', '.join(sorted(accepted))}; got {item!r}")
        out[key] = _config_value(flag, key, accepted[key], text)
    return out


def scenario_arguments(args: argparse.Namespace, base, spec_names=None) -> dict[str, Any]:
    """The scenario fields the options in ``args`` give (those not None), configs as
    ``base``'s with their ``KEY=VALUE`` changes."""
    out: dict[str, Any] = {}
    for name in FIELD_SPECS if spec_names is None else spec_names:
        value = getattr(args, option_dest(name), None)
        if value is None:
            continue
        spec: FieldSpec = FIELD_SPECS[name]
        if spec.kind == "config":
            start, pairs = config_base(name, value, getattr(base, name))
            value = dataclasses.replace(start, **config_changes(name, pairs))
        elif spec.kind == "band":
            value = tuple(value)
        out[name] = value
    return out
