"""``limenv curve`` and limenv.curving: the grid's cants, EN 14363's sliding mean, one
passage's indices against their definitions, the CLI's checks."""

from __future__ import annotations

import json

import numpy as np
import pytest

from limenv.cli import main
from limenv.curving import (
    CurveCase,
    case_scenario,
    curve_cases,
    equilibrium_cant_mm,
    passage_indices,
    sliding_mean,
)
from limenv.sim import Simulator
from limenv.sim.presets import CURVED_CANT_MM, CURVED_DESIGN_SPEED_KMH, CURVED_RADIUS


def test_equilibrium_cant_closed_form():
    # 2 b0 V^2 / (g R): 1.493 m, 60 km/h, 300 m -> 141.0 mm
    assert equilibrium_cant_mm(60.0, 300.0, 0.7465, 9.81) == pytest.approx(
        1e3 * 1.493 * (60 / 3.6) ** 2 / (9.81 * 300.0), rel=1e-12)
    assert equilibrium_cant_mm(CURVED_DESIGN_SPEED_KMH, CURVED_RADIUS, 0.7465, 9.81) == \
        pytest.approx(CURVED_CANT_MM, abs=0.05)


def test_cases_leave_the_deficiency_and_skip_unreachable_cants():
    cases = curve_cases((150.0, 600.0), (0.0, 110.0), (30.0, 60.0, 100.0), max_cant_mm=120.0)
    assert len(cases) == 12
    for c in cases:
        h_eq = equilibrium_cant_mm(c.speed_kmh, c.radius, 0.7465, 9.81)
        assert h_eq - c.cant_mm == pytest.approx(c.deficiency_mm, abs=1e-9)
        assert c.runs == (0.0 <= c.cant_mm <= 120.0)
    by = {(c.radius, c.deficiency_mm, c.speed_kmh): c.runs for c in cases}
    assert not by[(150.0, 0.0, 60.0)]  # needs 282 mm of cant
    assert not by[(600.0, 110.0, 30.0)]  # would need a negative cant
    assert by[(600.0, 110.0, 100.0)]


@pytest.mark.parametrize("kw, name", [({"max_cant_mm": 0.0}, "max_cant"),
                                      ({"max_cant_mm": 250.0}, "max_cant"),
                                      ({"radii": (10.0,)}, "radius"),
                                      ({"deficiencies_mm": (-5.0,)}, "deficiency"),
                                      ({"speeds_kmh": (0.0,)}, "speed")])
def test_bad_grid_names_the_parameter(kw, name):
    with pytest.raises(ValueError, match=name):
        curve_cases(**kw)


def test_sliding_mean_against_a_naive_loop():
    rng = np.random.default_rng(3)
    x = rng.standard_normal((50, 4))
    for n in (1, 7, 50, 80):
        got = sliding_mean(x, n)
        m = min(n, 50)
        want = np.array([x[i:i + m].mean(axis=0) for i in range(50 - m + 1)])
        assert np.allclose(got, want, rtol=0, atol=1e-12)


def test_passage_indices_follow_their_definitions():
    case = CurveCase(300.0, 65.0, 60.0,
                     equilibrium_cant_mm(60.0, 300.0, 0.7465, 9.81) - 65.0, True)
    sc = case_scenario(case, n_cars=1, irregularity="none", short_wave="none")
    res = Simulator(sc).run(seed=1)
    out = passage_indices(res, sc)
    s = res.signals
    assert out["status"] == 0
    assert out["qp_wheel"] == pytest.approx(float(s["qp_wheel"].max()), rel=0)
    # EN 14363's (Y/Q)_2m: per wheel, the mean of Y/Q over 2 m of track, then the largest
    ratio = (np.abs(s["wheel_lateral_force"]) / s["wheel_load"]).reshape(len(s["t"]), -1)
    n = round(2.0 / (60 / 3.6 * sc.dt))
    naive = max(ratio[i:i + n].mean(axis=0).max() for i in range(len(ratio) - n + 1))
    assert out["qp_2m"] == pytest.approx(naive, rel=1e-9)
    assert out["qp_2m"] <= out["qp_wheel"] + 1e-12
    # quasi-static car-body acceleration in the track plane ~ a_nc on the arc
    a_nc = (60 / 3.6) ** 2 / 300.0 - 9.81 * case.cant_mm * 1e-3 / 1.493
    assert out["carbody_lateral_acc"] >= 0.95 * a_nc
    assert out["deck_lateral_disp"] > 0.0


def test_cli_json_and_files(tmp_path, capsys):
    out_csv, fig = tmp_path / "c.csv", tmp_path / "c.png"
    code = main(["curve", "--radius", "600", "--deficiency", "110", "--speeds", "30", "100",
                 "--json", "--csv", str(out_csv), "--figure", str(fig)])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    rows = doc["rows"]
    assert [r["run"] for r in rows] == [False, True]  # 30 km/h would need a negative cant
    assert rows[1]["status"] == 0 and 0.0 < rows[1]["qp_2m"] < 0.8
    assert out_csv.read_text().splitlines()[0].startswith("radius_m,deficiency_mm")
    assert fig.stat().st_size > 1000


@pytest.mark.parametrize("argv, word", [(["--csv", "x.txt"], "--csv"),
                                        (["--figure", "/nonexistent/x.png"], "--figure"),
                                        (["--max-cant", "300"], "max_cant")])
def test_cli_refuses_bad_options(argv, word, capsys):
    assert main(["curve", *argv]) == 2
    err = capsys.readouterr().err
    assert word in err and len(err.strip().splitlines()) == 1
