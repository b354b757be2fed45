"""The track options of ``limenv simulate``, ``paper`` and ``track``: one declaration
(``limenv.cli._track.add_track_arguments``), the same choices everywhere, and each
command's defaults as its help states them."""

from __future__ import annotations

import argparse

import pytest

from limenv.cli import build_parser
from limenv.paper import PAPER_BAND, PAPER_CONTACT, PAPER_SHORT_WAVE
from limenv.sim.contacts import CONTACT_MODES
from limenv.track import SPECTRUM_NAMES
from limenv.track.shortwave import SHORT_WAVE_NAMES

COMMANDS = ("simulate", "paper", "track")
TRACK_OPTIONS = ("--irregularity", "--spectrum", "--profile", "--band", "--short-wave",
                 "--contact")


def _subparser(command: str) -> argparse.ArgumentParser:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[command]


def _options(command: str) -> dict[str, argparse.Action]:
    return {s: a for a in _subparser(command)._actions for s in a.option_strings
            if s in TRACK_OPTIONS}


def test_each_command_has_its_track_options_with_its_defaults():
    parse = build_parser().parse_args
    sim = parse(["simulate"])
    assert (sim.irregularity, sim.profile, sim.band, sim.short_wave, sim.contact) == (
        None, None, None, None, None)  # None: the preset's (--preset, paper_literal)
    assert sim.preset == "paper_literal"
    paper = parse(["paper"])
    assert (paper.irregularity, tuple(paper.band), paper.short_wave, paper.contact) == (
        "china_ballastless", PAPER_BAND, PAPER_SHORT_WAVE, PAPER_CONTACT)
    track = parse(["track"])
    assert (track.spectrum, track.profile, tuple(track.band)) == ("fra6", None, (1.0, 80.0))
    assert set(_options("simulate")) == {"--irregularity", "--profile", "--band",
                                         "--short-wave", "--contact"}
    assert set(_options("paper")) == {"--irregularity", "--band", "--short-wave", "--contact"}
    assert set(_options("track")) == {"--spectrum", "--profile", "--band"}


def test_the_track_options_parse_the_same_in_every_command():
    parse = build_parser().parse_args
    for command in ("simulate", "paper"):
        args = parse([command, "--irregularity", "fra6", "--band", "0.1", "60",
                      "--short-wave", "sato", "--contact", "hertz"])
        assert (args.irregularity, args.band, args.short_wave, args.contact) == (
            "fra6", [0.1, 60.0], "sato", "hertz"), command
    args = parse(["track", "--spectrum", "german_low", "--band", "2", "50", "--profile", "p.csv"])
    assert (args.spectrum, args.band, args.profile) == ("german_low", [2.0, 50.0], "p.csv")
    assert parse(["simulate", "--profile", "p.csv"]).profile == "p.csv"
    for argv in (["paper", "--contact", "soft"], ["simulate", "--short-wave", "gravel"],
                 ["track", "--spectrum", "fra9"], ["paper", "--band", "1"]):
        with pytest.raises(SystemExit):
            parse(argv)


def test_a_track_option_is_one_declaration_in_every_command():
    """Choices, arity, type and metavar of each option are the same wherever it appears."""
    seen: dict[str, tuple] = {}
    for command in COMMANDS:
        for name, action in _options(command).items():
            shape = (action.choices, action.nargs, action.type, action.metavar)
            assert seen.setdefault(name, shape) == shape, (command, name)
    assert seen["--irregularity"][0] == seen["--spectrum"][0] == SPECTRUM_NAMES
    assert seen["--short-wave"][0] == SHORT_WAVE_NAMES
    assert seen["--contact"][0] == CONTACT_MODES
    assert seen["--band"][1:] == (2, float, ("LAMBDA_MIN", "LAMBDA_MAX"))
