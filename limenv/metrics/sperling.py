"""Sperling ride index W (Wz) of car-body accelerations.

Two forms (docs/REFERENCE-DATA.md section 4; GB 5599-85):

* classic, one frequency: ``W = 0.896 (a^3 F(f) / f)^0.1`` with ``a`` the peak
  acceleration in cm/s^2, ``f`` in Hz and the piecewise weighting ``F(f)``
  (:func:`sperling_frequency_factor`, :func:`sperling_index_sinusoid`);
* spectral, any signal: ``W = [2 * integral_{0.5}^{30 Hz} B^2(f) G(f) df]^0.15``
  with ``G`` the one-sided PSD of the acceleration in (cm/s^2)^2/Hz and the
  rational filter ``B`` (:func:`sperling_filter_gain`, :func:`sperling_index`).

Why the factor 2: the one-sided PSD of a sinusoid of peak ``A`` integrates to
its variance ``A^2 / 2``, while the classic form is written in the peak ``A``.
With the factor (as in the comfpy implementation of the Wz method) the spectral
value of a sinusoid is ``(B^2 A^2)^0.15``, which is within 2.5 % of the classic
value over 0.8-12 Hz (vertical) and 0.8-15 Hz (lateral); without it the
spectral form would read 2^0.15 = 1.11 times lower everywhere. The residual
differences come from ``B`` being a smooth fit of the piecewise ``F``: they
grow to -3.5 % (vertical) and -6 % (lateral) at 0.5 Hz and to -13 % and -8 % at
30 Hz, where ``B`` rolls off while ``F`` stays 1.
"""

from __future__ import annotations

import numpy as np

from limenv import validation as v
from limenv.metrics._arrays import finite_array, time_history

DIRECTIONS = ("vertical", "lateral")

BAND_HZ = (0.5, 30.0)  # evaluation band of the Sperling index [Hz] (GB 5599-85)
CLASSIC_COEFFICIENT = 0.896  # W = 0.896 (a^3 F/f)^0.1 with a in cm/s^2 (= 7.08 with a in g)
SPECTRAL_EXPONENT = 0.15  # W = [...]^0.15 (spectral Wz form)
PEAK_TO_VARIANCE = 2.0  # A^2 / (A^2/2): puts the spectral form on the classic peak scale
LATERAL_FILTER_RATIO = 1.25  # B_y = 1.25 B_z (docs/REFERENCE-DATA.md section 4)
CM_PER_M = 100.0  # the index is defined with accelerations in cm/s^2


def _direction(direction: str) -> str:
    return v.one_of("direction", direction, DIRECTIONS)


def _frequency(frequency) -> np.ndarray:
    f = finite_array("frequency", frequency)
    lo, hi = BAND_HZ
    if np.any((f < lo) | (f > hi)):
        raise ValueError(f"frequency must be in [{lo}, {hi}] Hz, got range "
                         f"[{f.min()!r}, {f.max()!r}]")
    return f


def sperling_frequency_factor(frequency, direction: str = "vertical") -> np.ndarray:
    """Classic weighting F(f) of the single-frequency Sperling formula (dimensionless).

    ``frequency`` in Hz, array or scalar, within the band 0.5-30 Hz.
    Vertical: 0.325 f^2 (f < 5.9), 400 / f^2 (5.9 <= f < 20), 1 (f >= 20).
    Lateral: 0.8 f^2 (f < 5.4), 650 / f^2 (5.4 <= f < 26), 1 (f >= 26).
    """
    direction = _direction(direction)
    f = _frequency(frequency)
    if direction == "vertical":
        return np.where(f < 5.9, 0.325 * f**2, np.where(f < 20.0, 400.0 / f**2, 1.0))
    return np.where(f < 5.4, 0.8 * f**2, np.where(f < 26.0, 650.0 / f**2, 1.0))


def sperling_index_sinusoid(amplitude, frequency, direction: str = "vertical") -> np.ndarray:
    """Classic Sperling index of a sinusoidal acceleration.

    ``amplitude``: peak acceleration [m/s^2] (>= 0); ``frequency`` [Hz] in 0.5-30 Hz;
    broadcast together. Returns W = 0.896 (a^3 F(f) / f)^0.1 with a in cm/s^2.
    """
    a = finite_array("amplitude", amplitude)
    if np.any(a < 0.0):
        raise ValueError("amplitude must be >= 0 (a peak value)")
    f = _frequency(frequency)
    factor = sperling_frequency_factor(f, direction)
    a_cm = CM_PER_M * a
    return CLASSIC_COEFFICIENT * (a_cm**3 * factor / f) ** 0.1


def sperling_filter_gain(frequency, direction: str = "vertical") -> np.ndarray:
    """Filter gain B(f) of the spectral Sperling form (dimensionless), any f >= 0 [Hz].

    B_z = 0.588 sqrt[(1.911 f^2 + (0.25 f^2)^2) / ((1 - 0.277 f^2)^2 + (1.563 f - 0.0368 f^3)^2)],
    B_y = 1.25 B_z (docs/REFERENCE-DATA.md section 4).
    """
    direction = _direction(direction)
    f = finite_array("frequency", frequency)
    if np.any(f < 0.0):
        raise ValueError("frequency must be >= 0 Hz")
    num = 1.911 * f**2 + (0.25 * f**2) ** 2
    den = (1.0 - 0.277 * f**2) ** 2 + (1.563 * f - 0.0368 * f**3) ** 2
    gain = 0.588 * np.sqrt(num / den)
    return gain if direction == "vertical" else LATERAL_FILTER_RATIO * gain


def acceleration_psd(acc, dt: float, segment_duration: float | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """One-sided power spectral density of a sampled signal.

    ``acc`` shape (..., n_samples) in any unit U, ``dt`` sample interval [s].
    ``segment_duration`` [s]: None uses one Hann-windowed segment covering the
    whole record (best frequency resolution for a short bridge crossing);
    otherwise Welch averaging of Hann segments of that length with 50 % overlap.
    The mean of each segment is removed. Returns ``(f [Hz], G [U^2/Hz])`` with
    ``G`` of shape (..., n_freq); ``sum(G) * (f[1] - f[0])`` is the
    window-weighted mean square of the (mean-free) signal.
    """
    x = time_history("acc", acc)
    dt = v.positive("dt", dt)
    n = x.shape[-1]
    if segment_duration is None:
        nperseg = n
    else:
        seg = v.positive("segment_duration", segment_duration)
        nperseg = int(round(seg / dt))
        if not 2 <= nperseg <= n:
            raise ValueError(f"segment_duration must cover between 2 samples and the record "
                             f"({n * dt!r} s), got {segment_duration!r}")
    from scipy import signal as sp_signal  # here: scipy.signal takes 0.5-1 s to import

    return sp_signal.welch(x, fs=1.0 / dt, window="hann", nperseg=nperseg,
                           noverlap=nperseg // 2, detrend="constant", scaling="density",
                           axis=-1)


def sperling_index(acc, dt: float, direction: str = "vertical",
                   segment_duration: float | None = None):
    """Sperling ride index of a car-body acceleration time history (spectral form).

    ``acc``: acceleration [m/s^2], shape (..., n_samples) sampled every ``dt`` [s];
    ``direction``: 'vertical' (B_z) or 'lateral' (B_y); ``segment_duration``: see
    :func:`acceleration_psd`. The record (or segment) must last at least 2 s so
    that 0.5 Hz is resolved, and ``dt <= 1/60`` s so that the band reaches 30 Hz.
    Returns W = [2 * sum over 0.5 <= f <= 30 Hz of B^2(f) G(f) df]^0.15 with G in
    (cm/s^2)^2/Hz (float, or array of shape (...)). Rate with
    :func:`limenv.metrics.sperling_rating`.
    """
    direction = _direction(direction)
    x = time_history("acc", acc)
    dt = v.positive("dt", dt)
    lo, hi = BAND_HZ
    if dt > 1.0 / (2.0 * hi):
        raise ValueError(f"dt must be <= {1.0 / (2.0 * hi)!r} s so that the band reaches "
                         f"{hi} Hz, got {dt!r}")
    duration = x.shape[-1] * dt if segment_duration is None else segment_duration
    if duration < 1.0 / lo:
        raise ValueError(f"acc must span at least {1.0 / lo} s (segment_duration too when "
                         f"given) to resolve {lo} Hz, got {duration!r} s")
    f, psd = acceleration_psd(CM_PER_M * x, dt, segment_duration)
    band = (f >= lo) & (f <= hi)
    df = f[1] - f[0]
    weighted = np.sum(sperling_filter_gain(f[band], direction) ** 2 * psd[..., band],
                      axis=-1) * df
    w = (PEAK_TO_VARIANCE * weighted) ** SPECTRAL_EXPONENT
    return float(w) if np.ndim(w) == 0 else w
