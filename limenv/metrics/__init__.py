"""Ride-comfort and running-safety indices of simulated time histories.

Inputs in SI (accelerations m/s^2, time step s, forces N); time along the last
axis of every signal array.

Comfort: :func:`sperling_index` (spectral Wz form), :func:`sperling_index_sinusoid`
(classic GB 5599-85 form), :func:`iso2631_weighted_rms` (Wk, Wd, Wb).
Safety: :func:`derailment_factor` (Q/P), :func:`offload_factor` and
:func:`wheelset_offload_factor` (dP/P), :func:`prudhomme_limit`.
Allowances and rating scales: :mod:`limenv.metrics.limits`.
"""

from limenv.metrics.iso2631 import (
    WEIGHTINGS,
    WeightingParameters,
    iso2631_weighted,
    iso2631_weighted_rms,
    iso2631_weighting_response,
)
from limenv.metrics.limits import (
    CARBODY_LATERAL_ACCELERATION_LIMIT,
    CARBODY_VERTICAL_ACCELERATION_LIMIT,
    DECK_LATERAL_DISPLACEMENT_LIMIT,
    DECK_VERTICAL_ACCELERATION_LIMIT,
    DECK_VERTICAL_DISPLACEMENT_LIMIT,
    DERAILMENT_FACTOR_LIMIT,
    ISO2631_COMFORT_BANDS,
    OFFLOAD_FACTOR_LIMIT,
    PAPER_ALLOWANCES,
    SPERLING_SCALE,
    Allowance,
    iso2631_comfort_labels,
    sperling_rating,
)
from limenv.metrics.safety import (
    derailment_factor,
    offload_factor,
    prudhomme_limit,
    prudhomme_ratio,
    wheel_derailment_factor,
    wheelset_offload_factor,
)
from limenv.metrics.sperling import (
    acceleration_psd,
    sperling_filter_gain,
    sperling_frequency_factor,
    sperling_index,
    sperling_index_sinusoid,
)

__all__ = [
    "CARBODY_LATERAL_ACCELERATION_LIMIT",
    "CARBODY_VERTICAL_ACCELERATION_LIMIT",
    "DECK_LATERAL_DISPLACEMENT_LIMIT",
    "DECK_VERTICAL_ACCELERATION_LIMIT",
    "DECK_VERTICAL_DISPLACEMENT_LIMIT",
    "DERAILMENT_FACTOR_LIMIT",
    "ISO2631_COMFORT_BANDS",
    "OFFLOAD_FACTOR_LIMIT",
    "PAPER_ALLOWANCES",
    "SPERLING_SCALE",
    "WEIGHTINGS",
    "Allowance",
    "WeightingParameters",
    "acceleration_psd",
    "derailment_factor",
    "iso2631_comfort_labels",
    "iso2631_weighted",
    "iso2631_weighted_rms",
    "iso2631_weighting_response",
    "offload_factor",
    "prudhomme_limit",
    "prudhomme_ratio",
    "sperling_filter_gain",
    "sperling_frequency_factor",
    "sperling_index",
    "sperling_index_sinusoid",
    "sperling_rating",
    "wheel_derailment_factor",
    "wheelset_offload_factor",
]
