"""``limenv vehicle`` output."""

from __future__ import annotations

import json

import pytest

from limenv.cli import main


def test_vehicle_json(capsys):
    assert main(["vehicle", "--load", "AW0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["load"] == "AW0"
    assert out["axle_load_N"]["paper"] == 74.95e3
    # paper's tare axle load, reproduced at its g = 10 m/s^2
    assert out["axle_load_N"]["without_lim_at_g_10"][0] == pytest.approx(74.95e3, rel=1e-4)
    assert out["axle_load_N"]["with_lim"][0] - out["axle_load_N"]["without_lim"][0] == (
        pytest.approx(31.96e3 / 2))
    assert len(out["frequencies_hz"]["with_lim"]) == 15
    assert out["mode_labels"]["without_lim"][1] == "car body bounce"


def test_vehicle_text(capsys):
    assert main(["vehicle"]) == 0
    text = capsys.readouterr().out
    assert "AW2" in text and "109.38" in text and "car body bounce" in text
