"""``limenv bridge`` output."""

from __future__ import annotations

import json

from limenv.cli import main


def test_bridge_json(capsys):
    assert main(["bridge", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["modes"]) == 12
    assert {"area_m2", "I_y_m4", "I_z_m4", "J_m4"} <= set(out["section"])
    assert {"girder_elastic_modulus_Pa", "pier_width_m"} <= set(out["calibration"])
    labels = [m["label"] for m in out["modes"]]
    first_vertical = out["modes"][labels.index("vertical")]["frequency_hz"]
    assert abs(first_vertical - 3.16) < 0.005 * 3.16


def test_bridge_table(capsys):
    assert main(["bridge", "--modes", "5"]) == 0
    out = capsys.readouterr().out
    for key in ("I_y", "I_z", "J", "girder E", "pier width", "t/m"):
        assert key in out
    assert out.count("Hz") >= 2


def test_bridge_rejects_bad_mode_count(capsys):
    assert main(["bridge", "--modes", "0"]) == 2
    assert "--modes" in capsys.readouterr().err
