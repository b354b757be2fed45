"""Start-up: importing the environment and starting one CLI command import no heavy module
they do not use (a fresh interpreter's sys.modules is the oracle)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

# Modules that cost 0.1-1 s each to import and that neither the env's construction nor a
# rigid-contact passage needs.
HEAVY = ("scipy.signal", "scipy.stats", "scipy.optimize", "scipy.integrate",
         "scipy.interpolate", "torch", "rerun", "pandas", "pyarrow", "matplotlib",
         "stable_baselines3", "dask", "limenv.paper", "limenv.sweep")


def _loaded_after(code: str) -> set[str]:
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys, json\n"
                          "print(json.dumps(sorted(sys.modules)))"],
                         capture_output=True, text=True, check=True, env=os.environ.copy())
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


@pytest.mark.parametrize("code", [
    "import limenv.env",
    "import gymnasium as gym, limenv; gym.make('LimBridge-v0', contact='rigid')",
    "import contextlib, io\nfrom limenv.cli import main\n"
    "with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):\n"
    "    main(['simulate', '--help'])",
])
def test_no_heavy_module_at_start(code):
    loaded = _loaded_after(code)
    assert not [m for m in HEAVY if m in loaded]


def test_help_still_lists_every_command(capsys):
    from limenv.cli import build_parser, command_names

    names = command_names()
    assert {"bridge", "paper", "simulate", "sweep", "track", "vehicle"} <= set(names)
    with pytest.raises(SystemExit):
        build_parser().parse_args(["--help"])
    text = capsys.readouterr().out
    assert all(n in text for n in names)
