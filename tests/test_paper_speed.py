"""What makes ``limenv paper`` fast leaves every number as it was: the passive passage in
long control steps, the passage the figures take from the grid, and the irregularity
tables, filter designs and weightings kept per process."""

import numpy as np
import pytest
from scipy import signal

from limenv.metrics import filters as F
from limenv.metrics.iso2631 import iso2631_weighted, iso2631_weighting_response
from limenv.paper import PASSIVE_CTRL_DT, PaperCase, env_passage, run_grid, run_grid_keeping
from limenv.sim import BatchSimulator, Scenario
from limenv.sim import simulator as simulator_module
from limenv.sim.presets import PAPER_CASE

TRACK = {"band": PAPER_CASE.band, "short_wave": PAPER_CASE.short_wave,
         "contact": PAPER_CASE.contact, "preset": "paper_case"}


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and bool((a.view(np.int64) == b.view(np.int64)).all())


@pytest.mark.parametrize("passage, track, stopped", [
    ((90.0, "AW0", "china_ballastless", 3), TRACK, None),
    # the default contact under a flat plate: a motor strikes it early, mid-step
    ((50.0, "AW2", "fra5", 1), {"plate_follows_track": False},
     "motor struck the reaction plate")])
def test_long_control_steps_give_the_rows_of_the_default_control_step(passage, track,
                                                                       stopped):
    assert PASSIVE_CTRL_DT / PAPER_CASE.dt >= 100
    row, res = env_passage(*passage, keep_rows=True, **track)
    ref_row, ref = env_passage(*passage, keep_rows=True, ctrl_dt=0.01, **track)
    assert row["stopped"] == ref_row["stopped"] == stopped
    assert _same_bits(res.rows, ref.rows)
    assert repr(row) == repr(ref_row)  # NaN where the train never reached the bridge


def test_the_kept_passage_is_the_grid_passage_and_the_rows_are_run_grids():
    case = PaperCase(speeds_kmh=(85.0, 90.0), loads=("AW0",), seeds=(2,), workers=1)
    rows, kept = run_grid_keeping(case, (90.0, "AW0", 2), progress=False)
    assert repr(rows) == repr(run_grid(case, progress=False))
    _, ref = env_passage(90.0, "AW0", case.irregularity, 2, keep_rows=True, **TRACK)
    assert _same_bits(kept.rows, ref.rows)
    assert kept.scenario == ref.scenario
    assert run_grid_keeping(case, (70.0, "AW0", 2), progress=False)[1] is None  # not in it


def test_a_kept_irregularity_table_is_the_draw_and_leaves_the_generator_as_the_draw():
    slow, fast = (BatchSimulator([Scenario(speed_kmh=v, **{k: TRACK[k] for k in
                                                           ("band", "short_wave")})])
                  for v in (50.0, 90.0))
    simulator_module._DRAWN.clear()
    rng = np.random.default_rng(7)
    drawn = slow.irregularity_table(slow.scenarios[0], rng)
    after = rng.random(4)
    assert len(simulator_module._DRAWN) == 1
    drawn[:] = 0.0  # the caller's copy: the kept table is not touched
    rng = np.random.default_rng(7)
    again = fast.irregularity_table(fast.scenarios[0], rng)  # another speed, same track
    assert _same_bits(rng.random(4), after)
    simulator_module._DRAWN.clear()
    fresh = fast.irregularity_table(fast.scenarios[0], np.random.default_rng(7))
    assert _same_bits(again, fresh) and np.abs(fresh).max() > 0.0
    other = fast.irregularity_table(fast.scenarios[0], np.random.default_rng(8))
    assert not np.array_equal(other, fresh)  # another seed, another draw
    rough = BatchSimulator([Scenario(irregularity="fra5", band=TRACK["band"],
                                     short_wave="sato")])
    assert not np.array_equal(rough.irregularity_table(rough.scenarios[0],
                                                       np.random.default_rng(7)), fresh)


def test_filters_equal_scipys_design_and_filter_call_after_call():
    rng = np.random.default_rng(0)
    x = rng.standard_normal((3, 4000))
    dt = 1e-3
    low = signal.sosfiltfilt(signal.butter(4, 2 * 20.0 * dt, output="sos"), x, axis=-1,
                             padlen=15)  # 3 (2 sections + 1)
    band = signal.sosfiltfilt(signal.butter(2, (2 * 0.4 * dt, 2 * 10.0 * dt), "bandpass",
                                            output="sos"), x, axis=-1, padlen=15)
    for _ in range(3):
        assert _same_bits(F.lowpass(x, dt, 20.0), low)
        assert _same_bits(F.bandpass(x, dt, 0.4, 10.0), band)


def test_weighted_acceleration_equals_the_fft_product_call_after_call():
    rng = np.random.default_rng(1)
    for n in (3001, 3000, 3001):
        x = rng.standard_normal(n)
        f = np.fft.rfftfreq(n, d=2e-3)
        ref = np.fft.irfft(np.fft.rfft(x) * iso2631_weighting_response(f, "Wd"), n=n)
        assert _same_bits(iso2631_weighted(x, 2e-3, "Wd"), ref)
    with pytest.raises(ValueError, match="weighting"):
        iso2631_weighted(x, 2e-3, "Wz")
