"""Signal conditioning of the indices as railway practice evaluates them.

Every filter here is a digital Butterworth design (``scipy.signal.butter``, bilinear
transform with pre-warped edges, second-order sections) run forward and backward
(``sosfiltfilt``): zero phase, so that forces filtered separately stay aligned (Y and Q
of one wheel, the two wheels of a wheelset) and a peak stays where it happened; a
record is post-processed whole, as measured test data are. The two passes square the
magnitude. With t(f) = tan(pi f dt), a low-pass of design order n at f_c has

    G(f) = 1 / (1 + (t(f) / t(f_c))^(2 n))                 (G(0) = 1, G(f_c) = 1/2)

and a band-pass of prototype order n between f_l and f_h

    G(f) = 1 / (1 + ((t^2 - t_l t_h) / (t (t_h - t_l)))^(2 n))   (1/2 at both edges).

Time runs along the last axis of every signal.

Where the indices use them (``limenv.sim.results.Results.filtered_indices``):

* wheel forces Q (vertical) and Y (lateral): low-pass at 20 Hz (EN 14363, signal
  processing of the on-track test quantities Q and Y; GB 5599 and TB 10761 evaluate
  the wheel-load reduction and the derailment coefficient from low-passed forces too,
  and the 20 Hz of EN 14363 is used for both here); Y/Q additionally as a sliding mean
  over 2 m of track (EN 14363 (Y/Q)_2m), evaluated at every time step (the standard's
  0.5 m stepping picks a subset of these means);
* car-body accelerations: band-pass 0.4-10 Hz (EN 14363 ride quantities y*, z*);
* deck accelerations: low-pass at max(30 Hz, 1.5 f1, f3) (EN 1990 Annex A2,
  A2.4.4.2.1(4)), f1 and f3 the first and third frequencies of the girder in the
  direction considered.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from limenv.validation import integer, positive

WHEEL_FORCE_CUTOFF_HZ = 20.0  # EN 14363 low-pass of Q and Y [Hz]
QP_WINDOW_M = 2.0  # EN 14363 sliding mean of Y/Q over the track [m]
CARBODY_BAND_HZ = (0.4, 10.0)  # EN 14363 car-body acceleration band [Hz]
DECK_MIN_CUTOFF_HZ = 30.0  # EN 1990 A2.4.4.2.1(4) lower bound of the deck band [Hz]
FILTER_ORDER = 4  # Butterworth low-pass design order per pass (G = 1/(1 + (t/tc)^8)) [-]


def _scipy_signal():
    """``scipy.signal``, imported at the first filter (its import takes 0.5-1 s)."""
    from scipy import signal

    return signal


def _signal(x) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim == 0 or a.shape[-1] < 1:
        raise ValueError("signal must have at least one sample along its last axis")
    if not np.all(np.isfinite(a)):
        raise ValueError("signal must be finite")
    return a


def _nyquist_fraction(name: str, f: float, dt: float) -> float:
    w = 2.0 * positive(name, f) * positive("dt", dt)
    if w >= 1.0:
        raise ValueError(f"{name} = {f:g} Hz must be below the Nyquist frequency "
                         f"{0.5 / dt:g} Hz of dt = {dt:g} s")
    return w


@lru_cache(maxsize=64)
def _design(order: int, wn: float | tuple[float, float], btype: str) -> np.ndarray:
    sos = _scipy_signal().butter(order, wn, btype=btype, output="sos")
    sos.flags.writeable = False
    return sos


def _butter(order: int, wn: float | tuple[float, float], btype: str) -> np.ndarray:
    """``scipy.signal.butter(order, wn, btype, output="sos")``, designed once per
    process for each design (the passages of a sweep share a handful; a design takes
    about 1 ms); a fresh copy (``sosfilt`` needs a writable one)."""
    return _design(order, wn, btype).copy()


def _run(sos: np.ndarray, x: np.ndarray) -> np.ndarray:
    # sosfiltfilt needs a record longer than its edge padding: shorter ones are padded
    # as far as they allow (odd extension keeps a constant a constant).
    pad = min(3 * (2 * sos.shape[0] + 1), x.shape[-1] - 1)
    return _scipy_signal().sosfiltfilt(sos, x, axis=-1, padlen=pad)


def lowpass(x, dt: float, cutoff_hz: float, order: int = FILTER_ORDER) -> np.ndarray:
    """Zero-phase Butterworth low-pass of ``x`` sampled every ``dt`` [s] (gain in the
    module docstring: 1 at DC, 1/2 at ``cutoff_hz``)."""
    x = _signal(x)
    sos = _butter(integer("order", order, 1, 8), _nyquist_fraction("cutoff_hz", cutoff_hz, dt),
                  "lowpass")
    return _run(sos, x)


def bandpass(x, dt: float, low_hz: float, high_hz: float,
             order: int = FILTER_ORDER // 2) -> np.ndarray:
    """Zero-phase Butterworth band-pass [low_hz, high_hz] of ``x`` sampled every ``dt``.

    ``order`` is that of the low-pass prototype (the band-pass has 2 ``order`` poles);
    gain in the module docstring: 1/2 at both edges, 1 at the warped centre.
    """
    x = _signal(x)
    lo = _nyquist_fraction("low_hz", low_hz, dt)
    hi = _nyquist_fraction("high_hz", high_hz, dt)
    if not lo < hi:
        raise ValueError(f"need low_hz < high_hz, got {low_hz!r}, {high_hz!r}")
    sos = _butter(integer("order", order, 1, 8), (lo, hi), "bandpass")
    return _run(sos, x)


def sliding_mean(x, window: int) -> np.ndarray:
    """Means of ``x`` over every run of ``window`` consecutive samples (last axis).

    Output length n - window + 1; entry i is the mean of x[i : i + window], i.e. the
    centred mean at sample i + (window - 1) / 2. Raises if the record is shorter than
    one window.
    """
    x = _signal(x)
    w = integer("window", window, 1)
    n = x.shape[-1]
    if w > n:
        raise ValueError(f"window = {w} samples is longer than the record ({n} samples)")
    c = np.cumsum(x, axis=-1, dtype=float)
    head = c[..., w - 1:w]
    return np.concatenate([head, c[..., w:] - c[..., :-w]], axis=-1) / w


def track_window_samples(length_m: float, speed: float, dt: float) -> int:
    """Samples covering ``length_m`` of track at ``speed`` [m/s] and step ``dt`` [s]
    (rounded to the nearest integer, at least 1)."""
    n = positive("length_m", length_m) / (positive("speed", speed) * positive("dt", dt))
    return max(1, int(math.floor(n + 0.5)))


def deck_cutoff_hz(frequencies_hz) -> float:
    """EN 1990 A2.4.4.2.1(4): max(30 Hz, 1.5 f1, f3) from the girder's frequencies in
    the direction considered (ascending or not; f3 omitted if fewer than three)."""
    f = np.sort(np.asarray(frequencies_hz, dtype=float).ravel())
    f = f[np.isfinite(f)]
    candidates = [DECK_MIN_CUTOFF_HZ]
    if f.size:
        candidates.append(1.5 * float(f[0]))
    if f.size >= 3:
        candidates.append(float(f[2]))
    return max(candidates)
