"""ISO 2631-1 frequency-weighted RMS acceleration (and the EN 12299 Wb weighting).

The weighting is the product of four analog transfer functions (ISO 2631-1:1997
Annex A, s = j 2 pi f, w_i = 2 pi f_i):

* band-limiting high-pass, Butterworth 2nd order at f1:  1 / (1 + sqrt(2) w1/s + (w1/s)^2)
* band-limiting low-pass, Butterworth 2nd order at f2:   1 / (1 + sqrt(2) s/w2 + (s/w2)^2)
* acceleration-velocity transition:  (1 + s/w3) / (1 + s/(Q4 w4) + (s/w4)^2)
* upward step:  K (1 + s/(Q5 w5) + (s/w5)^2) / (1 + s/(Q6 w6) + (s/w6)^2)

ISO writes the upward step with unit high-frequency gain, i.e. K = (f5/f6)^2;
EN 12299 gives Wb with K = 0.4 (parameters as in the comfpy implementation).
Wd has no upward step. The filter is applied in the frequency domain (FFT of
the record times H(f), inverse FFT), i.e. as a circular, linear filter over the
record: the RMS of the weighted signal is exact for periodic records and needs
no transient run-in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from limenv import validation as v
from limenv.metrics._arrays import finite_array, time_history


@dataclass(frozen=True)
class WeightingParameters:
    """Corner frequencies [Hz], quality factors [-] and gain [-] of one weighting."""

    f1: float  # band-limiting high-pass corner [Hz]
    f2: float  # band-limiting low-pass corner [Hz]
    f3: float  # transition numerator corner [Hz]
    f4: float  # transition denominator corner [Hz]
    q4: float  # transition quality factor [-]
    f5: float | None = None  # upward-step numerator corner [Hz]; None: no step
    q5: float | None = None  # upward-step numerator quality factor [-]
    f6: float | None = None  # upward-step denominator corner [Hz]
    q6: float | None = None  # upward-step denominator quality factor [-]
    k: float = 1.0  # upward-step gain [-]

    def __post_init__(self):
        for name in ("f1", "f2", "f3", "f4", "q4"):
            v.positive(name, getattr(self, name))
        step = (self.f5, self.q5, self.f6, self.q6)
        if any(p is not None for p in step):
            for name in ("f5", "q5", "f6", "q6"):
                v.positive(name, getattr(self, name))
        v.positive("k", self.k)


WEIGHTINGS: dict[str, WeightingParameters] = {
    # ISO 2631-1:1997 Table A.2: vertical whole-body (seated, standing, recumbent z)
    "Wk": WeightingParameters(f1=0.4, f2=100.0, f3=12.5, f4=12.5, q4=0.63,
                              f5=2.37, q5=0.91, f6=3.35, q6=0.91, k=(2.37 / 3.35) ** 2),
    # ISO 2631-1:1997 Table A.2: horizontal whole-body (x, y)
    "Wd": WeightingParameters(f1=0.4, f2=100.0, f3=2.0, f4=2.0, q4=0.63),
    # EN 12299:2009 vertical comfort weighting (comfpy filters.Wb)
    "Wb": WeightingParameters(f1=0.4, f2=100.0, f3=16.0, f4=16.0, q4=0.63,
                              f5=2.5, q5=0.8, f6=4.0, q6=0.8, k=0.4),
}


def _parameters(weighting: str) -> WeightingParameters:
    return WEIGHTINGS[v.one_of("weighting", weighting, WEIGHTINGS)]


def iso2631_weighting_response(frequency, weighting: str = "Wk") -> np.ndarray:
    """Complex analog response H(j 2 pi f) of a weighting; ``frequency`` [Hz] >= 0.

    ``weighting``: 'Wk' (vertical), 'Wd' (horizontal) of ISO 2631-1 or 'Wb'
    (EN 12299 vertical). H(0) = 0 (the high-pass removes the mean).
    """
    p = _parameters(weighting)
    f = finite_array("frequency", frequency)
    if np.any(f < 0.0):
        raise ValueError("frequency must be >= 0 Hz")
    s = 2j * math.pi * f
    w1, w2, w3, w4 = (2.0 * math.pi * fc for fc in (p.f1, p.f2, p.f3, p.f4))
    # high-pass multiplied through by s^2 so that it is finite at f = 0
    high = s**2 / (s**2 + math.sqrt(2.0) * w1 * s + w1**2)
    low = 1.0 / (1.0 + math.sqrt(2.0) * s / w2 + (s / w2) ** 2)
    transition = (1.0 + s / w3) / (1.0 + s / (p.q4 * w4) + (s / w4) ** 2)
    response = high * low * transition
    if p.f5 is not None:
        w5 = 2.0 * math.pi * p.f5
        w6 = 2.0 * math.pi * p.f6
        response = response * p.k * ((1.0 + s / (p.q5 * w5) + (s / w5) ** 2)
                                     / (1.0 + s / (p.q6 * w6) + (s / w6) ** 2))
    return response


def iso2631_weighted(acc, dt: float, weighting: str = "Wk") -> np.ndarray:
    """Frequency-weighted acceleration time history [m/s^2], same shape as ``acc``.

    ``acc``: acceleration [m/s^2], shape (..., n_samples) sampled every ``dt`` [s].
    Circular filtering: FFT, multiply by H(f), inverse FFT.
    """
    x = time_history("acc", acc)
    dt = v.positive("dt", dt)
    n = x.shape[-1]
    weighting = str(v.one_of("weighting", weighting, WEIGHTINGS))
    spectrum = np.fft.rfft(x, axis=-1) * _record_response(n, dt, weighting)
    return np.fft.irfft(spectrum, n=n, axis=-1)


@lru_cache(maxsize=32)
def _record_response(n: int, dt: float, weighting: str) -> np.ndarray:
    """The weighting's response at the FFT frequencies of a record of ``n`` samples every
    ``dt`` [s], computed once per process for each (the cars of a passage, the passages of
    a sweep share it), read-only."""
    response = iso2631_weighting_response(np.fft.rfftfreq(n, d=dt), weighting)
    response.flags.writeable = False
    return response


def iso2631_weighted_rms(acc, dt: float, weighting: str = "Wk"):
    """Weighted RMS acceleration a_w [m/s^2] (ISO 2631-1 Eq. 1) of a time history.

    ``acc`` [m/s^2] shape (..., n_samples), ``dt`` [s], ``weighting`` 'Wk' | 'Wd' | 'Wb'.
    Returns a float, or an array of shape (...). Rate with
    :func:`limenv.metrics.iso2631_comfort_labels`.
    """
    rms = np.sqrt(np.mean(iso2631_weighted(acc, dt, weighting) ** 2, axis=-1))
    return float(rms) if np.ndim(rms) == 0 else rms
