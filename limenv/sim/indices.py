"""The paper's indices evaluated as the standards evaluate them (``*_filtered`` keys).

``Results.paper_maxima`` reports raw peaks of the simulated histories. Railway practice
conditions the signals first (filters in ``limenv.metrics.filters``, zero phase):

``offload_factor_filtered``       dP/P = (P_static - P) / P_static per wheel from wheel
                                  loads low-passed at 20 Hz (EN 14363 Q; GB 5599 / TB 10761
                                  wheel-load reduction rate), peak while on the bridge.
``derailment_factor_filtered``    Y/Q per wheel (EN 14363 (Y/Q)_2m): each wheel's lateral
                                  force Y (``wheel_lateral_force``) and load Q = P low-passed
                                  at 20 Hz, |Y| / Q per wheel, the worse wheel of each
                                  wheelset, then the sliding mean over 2 m of track, peak on
                                  the bridge. The same definition as the raw ``qp_wheel``
                                  series (``derailment_factor_wheel``): with ``creep`` each
                                  wheel's own force, otherwise all of H on the flange-side
                                  wheel, assigned before the filter.
``carbody_*_acceleration_cms2_filtered``  band-pass 0.4-10 Hz (EN 14363 ride quantities),
                                  peak of |a| on the bridge.
``deck_*_acceleration_cms2_filtered``     low-pass at max(30 Hz, 1.5 f1, f3) (EN 1990
                                  A2.4.4.2.1(4)); f1, f3 the lowest and third-lowest
                                  frequencies of the bridge modes labelled with that
                                  direction; peak of |a| over the passage.

The allowances of the paper's tables are checked against the filtered values; the
paper's own numbers compare with the raw peaks of its (unfiltered) simulation.
"""

from __future__ import annotations

import numpy as np

from limenv.metrics import wheel_derailment_factor
from limenv.metrics.filters import (
    CARBODY_BAND_HZ,
    QP_WINDOW_M,
    WHEEL_FORCE_CUTOFF_HZ,
    bandpass,
    deck_cutoff_hz,
    lowpass,
    sliding_mean,
    track_window_samples,
)
from limenv.metrics.peaks import peak
from limenv.sim.outputs import label_index

# The raw keys of Results.paper_maxima that have a filtered twin (raw name + '_filtered').
FILTERED_OF = ("deck_vertical_acceleration_cms2", "deck_lateral_acceleration_cms2",
               "carbody_vertical_acceleration_cms2", "carbody_lateral_acceleration_cms2",
               "derailment_factor", "offload_factor")
FILTERED_KEYS = tuple(f"{k}_filtered" for k in FILTERED_OF)


def _along_time(x: np.ndarray) -> np.ndarray:
    return np.moveaxis(x, 0, -1)


def _back(x: np.ndarray) -> np.ndarray:
    return np.moveaxis(x, -1, 0)


def deck_cutoffs_hz(bridge) -> dict[str, float]:
    """EN 1990 A2.4.4.2.1(4) upper frequency [Hz] per direction ('vertical', 'lateral')."""
    labels = np.asarray(bridge.mode_labels)
    return {d: deck_cutoff_hz(bridge.frequencies_hz[labels == d]) for d in ("vertical", "lateral")}


def filtered_indices(results) -> dict[str, float]:
    """The ``*_filtered`` indices of a passage (see the module docstring), in the units
    of the raw keys, plus the deck filters' upper frequencies [Hz]."""
    s = results.signals
    dt = float(results.scenario.dt)
    on = results.on_bridge()
    n = on.size
    cut = dict(results.passage.deck_cutoffs_hz)
    out: dict[str, float] = {f"deck_{d}_acceleration_cutoff_hz": cut[d] for d in cut}
    inputs = ("deck_acc", "carbody_acc", "dpp", "wheel_load", "wheel_lateral_force")
    if not all(np.all(np.isfinite(s[name])) for name in inputs):  # a passage that broke down
        return {**out, **{k: float("nan") for k in FILTERED_KEYS}}

    for direction in ("vertical", "lateral"):
        column = label_index("direction", direction)
        deck = lowpass(_along_time(s["deck_acc"][..., column]), dt, cut[direction])
        out[f"deck_{direction}_acceleration_cms2_filtered"] = 1e2 * float(np.abs(deck).max())

    cb = _back(bandpass(_along_time(s["carbody_acc"]), dt, *CARBODY_BAND_HZ))[on]
    n_v = label_index("point", "lateral_centre")  # vertical points first, then lateral
    out["carbody_vertical_acceleration_cms2_filtered"] = 1e2 * peak(np.abs(cb[..., :n_v]))
    out["carbody_lateral_acceleration_cms2_filtered"] = 1e2 * peak(np.abs(cb[..., n_v:]))

    out["offload_factor_filtered"] = peak(
        _back(lowpass(_along_time(s["dpp"]), dt, WHEEL_FORCE_CUTOFF_HZ))[on])

    loads = _back(lowpass(_along_time(s["wheel_load"]), dt, WHEEL_FORCE_CUTOFF_HZ))
    lateral = _back(lowpass(_along_time(s["wheel_lateral_force"]), dt, WHEEL_FORCE_CUTOFF_HZ))
    qp = wheel_derailment_factor(lateral, loads).max(axis=-1)
    out["derailment_factor_filtered"] = _sliding_peak(qp, on, window=min(
        n, track_window_samples(QP_WINDOW_M, results.scenario.speed, dt)))
    return out


def _sliding_peak(ratio: np.ndarray, on: np.ndarray, window: int) -> float:
    """Largest sliding mean of ``ratio`` (time first) over ``window`` steps whose centre
    is on the bridge; a window holding a lifted wheel (ratio inf) has mean inf."""
    lifted = ~np.isfinite(ratio)
    mean = _back(sliding_mean(_along_time(np.where(lifted, 0.0, ratio)), window))
    if lifted.any():
        hits = _back(sliding_mean(_along_time(lifted.astype(float)), window))
        mean[hits > 0.0] = np.inf
    centre = np.arange(mean.shape[0]) + (window - 1) // 2
    return peak(mean[on[centre]])
