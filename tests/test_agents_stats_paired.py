"""Paired statistics of the benchmark's tasks against closed forms and naive twins:
normalised scores, rliable's probability of improvement, paired passage-bootstrap
intervals (coverage), speed bands."""

import math

import numpy as np
import pytest
from scipy import stats as sps

from agents.stats import (
    PAIRED_REPS,
    SPEED_BANDS,
    batch_iqm,
    batch_mean,
    improvement_fraction,
    iqm,
    normalized_scores,
    paired_comparison,
    paired_interval,
    probability_of_improvement,
    speed_band,
)


def test_normalised_score_is_zero_at_passive_and_one_at_the_reference():
    passive = np.array([-3.0, -2.0, -5.0])
    ref = np.array([-1.0, -1.5, -1.0])
    runs = np.array([passive, ref, 0.5 * (passive + ref), ref + (ref - passive)])
    assert np.allclose(normalized_scores(runs, passive, ref),
                       [[0, 0, 0], [1, 1, 1], [0.5, 0.5, 0.5], [2, 2, 2]])
    assert normalized_scores(passive, passive, ref).shape == (1, 3)
    with pytest.raises(ValueError, match="passage 1: reference"):
        normalized_scores(runs, passive, np.array([-1.0, -2.0, -1.0]))  # ties passive
    with pytest.raises(ValueError, match="one return per passage"):
        normalized_scores(runs, passive[:2], ref[:2])


def test_iqm_of_known_sets():
    assert batch_iqm(np.arange(1.0, 9.0)[None, None, :])[0] == pytest.approx(4.5)
    # 12 values pooled over 3 runs x 4 passages: 3 cut on each side
    s = np.array([[1.0, 100.0, 2.0, 3.0], [4.0, 5.0, 6.0, -50.0], [7.0, 8.0, 9.0, 10.0]])
    assert batch_iqm(s[None])[0] == pytest.approx(np.mean([3, 4, 5, 6, 7, 8])) == iqm(s)


def naive_poi(x, y) -> float:
    """rliable's definition written out: mean over tasks m of
    1/(N M') sum_i sum_j S(x_im, y_jm), S = 1 if x > y, 1/2 if equal, else 0."""
    total = 0.0
    for m in range(x.shape[1]):
        s = 0.0
        for i in range(x.shape[0]):
            for j in range(y.shape[0]):
                s += 1.0 if x[i, m] > y[j, m] else 0.5 if x[i, m] == y[j, m] else 0.0
        total += s / (x.shape[0] * y.shape[0])
    return total / x.shape[1]


def test_probability_of_improvement_against_its_definition_and_closed_forms():
    rng = np.random.default_rng(0)
    x = rng.integers(0, 4, size=(5, 7)).astype(float)  # many ties
    y = rng.integers(0, 4, size=(3, 7)).astype(float)
    assert probability_of_improvement(x, y) == pytest.approx(naive_poi(x, y), abs=1e-15)
    assert probability_of_improvement(y, x) == pytest.approx(1.0 - naive_poi(x, y))
    same = rng.normal(size=(1, 50))
    assert probability_of_improvement(same, same) == 0.5  # every pair a tie
    # paired passages: a common passage effect c_m cancels; X = c + d + e, Y = c + f with
    # e, f ~ N(0, 1): P(X > Y) = Phi(d / sqrt 2)
    n, d = 40_000, 0.6
    c = rng.normal(scale=5.0, size=n)
    px = c + d + rng.normal(size=n)
    py = c + rng.normal(size=n)
    expected = sps.norm.cdf(d / math.sqrt(2.0))
    assert probability_of_improvement(px[None], py[None]) == pytest.approx(expected, abs=0.01)
    assert improvement_fraction(px[None], py[None]).shape == (n,)


def test_paired_interval_covers_the_true_mean_difference_95_percent_of_the_time():
    rng = np.random.default_rng(1)
    n, trials, delta, hits = 60, 300, 0.3, 0
    for t in range(trials):
        c = rng.normal(scale=3.0, size=n)  # the passage effect, shared: paired
        x = c + delta + rng.normal(size=n)
        y = c + rng.normal(size=n)
        est = paired_interval(lambda a, b: batch_mean(a) - batch_mean(b), (x[None], y[None]),
                              reps=1000, seed=t)
        hits += est["ci_low"] <= delta <= est["ci_high"]
    # percentile bootstrap of a mean at n = 60: close to nominal (binomial sd 1.3 %)
    assert 0.91 <= hits / trials <= 0.98


def test_paired_interval_width_follows_the_standard_error_and_the_default_reps():
    assert PAIRED_REPS == 50_000
    rng = np.random.default_rng(2)
    n = 80
    c = rng.normal(scale=10.0, size=n)
    x, y = c + 1.0 + rng.normal(size=n), c + rng.normal(size=n)
    est = paired_interval(lambda a, b: batch_mean(a) - batch_mean(b), (x[None], y[None]))
    diff = x - y
    se = diff.std() / math.sqrt(n)  # the bootstrap's (plug-in) standard error
    assert est["value"] == pytest.approx(diff.mean(), rel=1e-12)
    assert est["ci_high"] - est["ci_low"] == pytest.approx(2 * 1.95996 * se, rel=0.03)
    # unpaired, the passage effect would swamp it: the paired interval is 10x narrower
    assert est["ci_high"] - est["ci_low"] < 0.2 * 2 * 1.96 * x.std() / math.sqrt(n)
    same = paired_interval(batch_mean, (np.full((2, 5), 3.0),), reps=100)
    assert same == {"value": 3.0, "ci_low": 3.0, "ci_high": 3.0}
    with pytest.raises(ValueError, match="same passages"):
        paired_interval(batch_mean, (x[None], y[None, :10]))
    with pytest.raises(ValueError, match="reps must be an integer >= 1"):
        paired_interval(batch_mean, (x[None],), reps=0)


def test_paired_comparison_of_a_shifted_copy():
    rng = np.random.default_rng(3)
    y = rng.normal(size=(1, 64))
    out = paired_comparison(y + 0.25, y, reps=500)
    assert out["mean_difference"]["value"] == pytest.approx(0.25)
    assert out["mean_difference"]["ci_low"] == pytest.approx(0.25)  # every passage +0.25
    assert out["iqm_difference"]["value"] == pytest.approx(0.25)
    assert out["probability_of_improvement"] == {"value": 1.0, "ci_low": 1.0, "ci_high": 1.0}


def test_speed_bands():
    assert SPEED_BANDS == {"40-55": (40.0, 55.0), "60-75": (60.0, 75.0),
                           "80-100": (80.0, 100.0)}
    assert [speed_band(v) for v in (40, 55, 57.5, 60, 75, 80, 100, 101)] == [
        "40-55", "40-55", None, "60-75", "60-75", "80-100", "80-100", None]


def test_normalised_score_by_case_scales_with_the_case_mean_improvement():
    passive = np.array([-3.0, -3.0, -6.0, -6.0])
    ref = np.array([-1.0, -3.0, -2.0, -4.0])  # ties passive on passage 1
    cases = [50.0, 50.0, 90.0, 90.0]  # mean improvement 1 and 3
    got = normalized_scores(ref, passive, ref, cases)
    assert np.allclose(got, [[2.0, 0.0, 4 / 3, 2 / 3]])
    assert got[0, :2].mean() == pytest.approx(1.0) == got[0, 2:].mean()
    assert np.allclose(normalized_scores(passive, passive, ref, cases), 0.0)
    with pytest.raises(ValueError, match="case 90.0: mean improvement"):
        normalized_scores(ref, passive, np.array([-1.0, -3.0, -7.0, -6.0]), cases)
    with pytest.raises(ValueError, match="one label per passage"):
        normalized_scores(ref, passive, ref, cases[:3])
