"""Allowances in SI against the paper tables' units; rating-scale boundaries."""

import pytest

from limenv.metrics import PAPER_ALLOWANCES, iso2631_comfort_labels, sperling_rating

# paper Tables 2 and 3 as printed: (value, factor from the printed unit to SI)
PRINTED = {
    "deck_vertical_displacement": (15.0, 1e-3),  # mm
    "deck_lateral_displacement": (0.15, 1e-3),  # mm
    "deck_vertical_acceleration": (500.0, 1e-2),  # cm/s^2
    "carbody_vertical_acceleration": (200.0, 1e-2),  # cm/s^2
    "carbody_lateral_acceleration": (150.0, 1e-2),  # cm/s^2
    "derailment_factor": (0.80, 1.0),
    "offload_factor": (0.60, 1.0),
}


def test_allowances_are_the_paper_values_in_si():
    assert set(PAPER_ALLOWANCES) == set(PRINTED)
    for key, (printed, to_si) in PRINTED.items():
        assert PAPER_ALLOWANCES[key].value == pytest.approx(printed * to_si, rel=1e-12), key


@pytest.mark.parametrize("w, rating", [
    (1.9, "excellent"), (2.4999, "excellent"), (2.5, "good"), (2.7499, "good"),
    (2.75, "acceptable"), (3.0, "acceptable"), (3.0001, "unacceptable"),
])
def test_sperling_rating(w, rating):
    assert sperling_rating(w) == rating


@pytest.mark.parametrize("a_w, labels", [
    (0.1, ("not uncomfortable",)),
    (0.315, ("a little uncomfortable",)),
    (0.55, ("a little uncomfortable", "fairly uncomfortable")),
    (0.9, ("fairly uncomfortable", "uncomfortable")),
    (1.4, ("uncomfortable", "very uncomfortable")),
    (2.2, ("very uncomfortable", "extremely uncomfortable")),
    (5.0, ("extremely uncomfortable",)),
])
def test_iso2631_comfort_labels(a_w, labels):
    assert iso2631_comfort_labels(a_w) == labels


def test_rating_bad_input():
    with pytest.raises(ValueError, match="index"):
        sperling_rating(-1.0)
    with pytest.raises(ValueError, match="a_w"):
        iso2631_comfort_labels(float("nan"))
