"""Allowances and rating scales that results are printed against.

All values in SI. The paper's allowances (its Tables 2 and 3, quoted there
from the Chinese railway code) are the named ``*_LIMIT`` constants, collected
with units and sources in :data:`PAPER_ALLOWANCES`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from limenv import validation as v


@dataclass(frozen=True)
class Allowance:
    """One allowance: value in SI, the SI unit, where it comes from."""

    value: float  # allowance in `unit`
    unit: str  # SI unit of `value`
    source: str  # table / code it is quoted from


DECK_VERTICAL_DISPLACEMENT_LIMIT = 15.0e-3  # [m]   paper Table 2 (15.0 mm)
DECK_LATERAL_DISPLACEMENT_LIMIT = 0.15e-3  # [m]    paper Table 2 (0.15 mm)
DECK_VERTICAL_ACCELERATION_LIMIT = 5.0  # [m/s^2]   paper Table 2 (500 cm/s^2)
CARBODY_VERTICAL_ACCELERATION_LIMIT = 2.0  # [m/s^2] paper Table 3 (200 cm/s^2)
CARBODY_LATERAL_ACCELERATION_LIMIT = 1.5  # [m/s^2]  paper Table 3 (150 cm/s^2)
DERAILMENT_FACTOR_LIMIT = 0.80  # [-]               paper Table 3
OFFLOAD_FACTOR_LIMIT = 0.60  # [-]                  paper Table 3

PAPER_ALLOWANCES: dict[str, Allowance] = {
    "deck_vertical_displacement": Allowance(DECK_VERTICAL_DISPLACEMENT_LIMIT, "m",
                                            "paper Table 2 (Chinese railway code)"),
    "deck_lateral_displacement": Allowance(DECK_LATERAL_DISPLACEMENT_LIMIT, "m",
                                           "paper Table 2 (Chinese railway code)"),
    "deck_vertical_acceleration": Allowance(DECK_VERTICAL_ACCELERATION_LIMIT, "m/s^2",
                                            "paper Table 2 (Chinese railway code)"),
    "carbody_vertical_acceleration": Allowance(CARBODY_VERTICAL_ACCELERATION_LIMIT, "m/s^2",
                                               "paper Table 3 (Chinese railway code)"),
    "carbody_lateral_acceleration": Allowance(CARBODY_LATERAL_ACCELERATION_LIMIT, "m/s^2",
                                              "paper Table 3 (Chinese railway code)"),
    "derailment_factor": Allowance(DERAILMENT_FACTOR_LIMIT, "1", "paper Table 3"),
    "offload_factor": Allowance(OFFLOAD_FACTOR_LIMIT, "1", "paper Table 3"),
}

# GB 5599-85 passenger-car Sperling scale: (upper bound, rating); a value equal to a
# bound belongs to the better class only for the last bound (3.0 is still acceptable).
SPERLING_SCALE = ((2.5, "excellent"), (2.75, "good"), (3.0, "acceptable"))
SPERLING_UNACCEPTABLE = "unacceptable"

# ISO 2631-1:1997 Annex C.2.3 comfort reactions to a_w [m/s^2]: (low, high, label);
# the bands overlap on purpose (the standard gives ranges, not thresholds).
ISO2631_COMFORT_BANDS = (
    (0.0, 0.315, "not uncomfortable"),
    (0.315, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"),
    (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"),
    (2.0, np.inf, "extremely uncomfortable"),
)


def sperling_rating(index: float) -> str:
    """GB 5599-85 rating of a Sperling index: < 2.5 'excellent', [2.5, 2.75) 'good',
    [2.75, 3.0] 'acceptable', > 3.0 'unacceptable'."""
    w = v.non_negative("index", index)
    for bound, rating in SPERLING_SCALE[:-1]:
        if w < bound:
            return rating
    last_bound, last_rating = SPERLING_SCALE[-1]
    return last_rating if w <= last_bound else SPERLING_UNACCEPTABLE


def iso2631_comfort_labels(a_w: float) -> tuple[str, ...]:
    """ISO 2631-1 comfort reaction(s) to a weighted RMS acceleration ``a_w`` [m/s^2].

    Returns every band label whose [low, high) range holds ``a_w`` (one or two,
    since the standard's bands overlap), mildest first.
    """
    a = v.non_negative("a_w", a_w)
    return tuple(label for lo, hi, label in ISO2631_COMFORT_BANDS if lo <= a < hi)
