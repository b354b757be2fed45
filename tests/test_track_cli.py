"""``limenv track`` command."""

from __future__ import annotations

import json

import pytest

from limenv.cli import main


def test_track_json_fra6_band_2_50(capsys):
    assert main(["track", "--spectrum", "fra6", "--seed", "1", "--band", "2", "50",
                 "--length", "2000", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    vertical = out["components"]["vertical"]
    # Published target (docs/REFERENCE-DATA.md 3.4): 2.298 mm.
    assert vertical["target_rms_mm"] == pytest.approx(2.298, abs=5e-4)
    for row in out["components"].values():
        assert row["sample_rms_mm"] == pytest.approx(row["target_rms_mm"], rel=0.02)
    assert out["period_m"] >= 2000.0


def test_track_text_and_errors(capsys):
    assert main(["track", "--spectrum", "german_low", "--length", "500"]) == 0
    text = capsys.readouterr().out
    assert "cross_level" in text and "angle" in text
    assert main(["track", "--band", "80", "1"]) == 2
    assert "band" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["track", "--spectrum", "fra9"])
