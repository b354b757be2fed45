"""The track options of the subcommands (``--irregularity``/``--spectrum``, ``--profile``,
``--band``, ``--short-wave``, ``--contact``): made from the scenario's field table
(``limenv.cli._scenario``), so that each means the same, with the same choices and help,
in every command that takes it."""

from __future__ import annotations

import argparse

from limenv.cli._scenario import scenario_option
from limenv.sim.config import DEFAULT_BAND, DEFAULT_SPECTRUM


def _numbers(values) -> str:
    return " ".join(f"{x:g}" for x in values)


def add_track_arguments(parser: argparse.ArgumentParser, *, spectrum: str = "--irregularity",
                        spectrum_default: str | None = DEFAULT_SPECTRUM,
                        profile: str | None = None,
                        band: tuple[float, float] | None = DEFAULT_BAND,
                        short_wave: str | None = "none",
                        contact: str | None = "rigid") -> None:
    """Add the track options to ``parser``.

    ``spectrum``: the option naming the irregularity spectrum (``--irregularity``, or
    ``--spectrum`` where the spectrum is all there is); ``spectrum_default``: its default
    (None: ``DEFAULT_SPECTRUM`` unless a profile is given, so a command can tell the two
    apart). ``profile``: the help of ``--profile PATH.csv`` (what the command does with a
    measured profile), None for no such option. ``band``: the default of
    ``--band LAMBDA_MIN LAMBDA_MAX`` [m]; None: the scenario's (1-80 m for a spectrum, a
    profile unfiltered). ``short_wave`` and ``contact``: the defaults of ``--short-wave`` and
    ``--contact`` (the scenario's ``short_wave`` and ``contact``), None for no such option.
    """
    shown = DEFAULT_SPECTRUM if spectrum_default is None else spectrum_default
    scenario_option(parser, "irregularity", flag=spectrum, default=spectrum_default,
                    default_text=f"default {shown}")
    if profile is not None:
        parser.add_argument("--profile", metavar="PATH.csv", default=None, help=profile)
    band_default = (f"default: {_numbers(DEFAULT_BAND)} for a spectrum, a profile unfiltered"
                    if band is None else f"default {_numbers(band)}")
    scenario_option(parser, "band", default=band, default_text=band_default)
    if short_wave is not None:
        scenario_option(parser, "short_wave", default=short_wave)
    if contact is not None:
        scenario_option(parser, "contact", default=contact)
