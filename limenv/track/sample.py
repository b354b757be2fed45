"""Random track samples by the spectral representation (docs/REFERENCE-DATA.md 3.4).

Each component c (see ``limenv.track.spectra.COMPONENTS``) is the trigonometric series

    r_c(x) = sum_k a_ck cos(W_k x + phi_ck),   a_ck = sqrt(2 * integral_{bin k} S_c dW),

i.e. sqrt(2 S(W_k) dW) with the bin variance integrated over the bin (Gauss-Legendre)
instead of the midpoint value, so that the mean square over one period equals the
integral of S over the band exactly. Phases phi_ck ~ U(0, 2 pi) are drawn independently
per component from the caller's generator.

Frequencies sit on the harmonic grid W_k = m_k * 2 pi / period inside the wavenumber
band [2 pi / lambda_max, 2 pi / lambda_min]: the sample is periodic with ``period``
(at least the run length, so it does not repeat over the run), and values on a uniform
grid are evaluated exactly by one chirp-z transform (Bluestein FFT) per quantity.
With ``jitter=True`` each W_k is drawn uniformly among the JITTER_SUBDIVISIONS
sub-harmonics inside its bin (random frequency selection); the period then becomes
JITTER_SUBDIVISIONS * period and the fast grid evaluation stays exact.

A short-wave spectrum (``limenv.track.shortwave``) is drawn on the same harmonic grid
after the long-wave one and added to it; it covers the band below 1 m, and the long-wave
spectrum the band above (``make_irregularity``); the contact-patch filter then scales the
vertical and cross-level coefficients by H(W_k), which is exact for every x.

The default band 1-80 m covers, for a metro at 50-90 km/h (14-25 m/s), excitation
from 0.17-0.31 Hz (car-body modes) up to 14-25 Hz (bogie and bridge modes) (docs/MODEL.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy import fft as sfft

from limenv.track.rails import (
    RailDeviations,
    check_deriv,
    check_grid,
    wheelset_table_from_centre,
)
from limenv.track.shortwave import contact_patch_transfer, get_short_wave
from limenv.track.spectra import COMPONENTS, NoIrregularity, check_band, get_spectrum
from limenv.validation import non_negative, positive

JITTER_SUBDIVISIONS = 32  # sub-harmonics per frequency bin when jittering [-]
_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(8)
_CHUNK_ELEMENTS = 1 << 20  # bound on (points x bins) per block in direct evaluation


class TrackComponents(NamedTuple):
    """Centre-line irregularity components [m] (or their x-derivatives); see spectra."""

    vertical: np.ndarray
    alignment: np.ndarray
    cross_level: np.ndarray
    gauge: np.ndarray


def rails_from_components(c: TrackComponents) -> RailDeviations:
    """Left/right rail deviations from the components (docs/REFERENCE-DATA.md 3.4)."""
    return RailDeviations(
        z_left=c.vertical + 0.5 * c.cross_level,
        z_right=c.vertical - 0.5 * c.cross_level,
        y_left=c.alignment + 0.5 * c.gauge,
        y_right=c.alignment - 0.5 * c.gauge,
    )


@dataclass(frozen=True, eq=False)
class SpectralIrregularity:
    """One random sample of the four components; make it with ``make_irregularity``.

    ``harmonics`` (n_bins,) are integers h_k with W_k = h_k * 2 pi / period [rad/m];
    ``coefficients`` (4, n_bins) complex are a_ck * exp(i phi_ck) [m] in the order of
    ``COMPONENTS``. Defined for every x, periodic with ``period`` [m].
    """

    spectrum_name: str
    band: tuple[float, float]  # wavelength band (lambda_min, lambda_max) [m]
    period: float  # length after which the sample repeats [m]
    harmonics: np.ndarray  # (n_bins,) int
    coefficients: np.ndarray  # (4, n_bins) complex [m]

    @property
    def base_wavenumber(self) -> float:
        """2 pi / period [rad/m]."""
        return 2.0 * math.pi / self.period

    @property
    def wavenumbers(self) -> np.ndarray:
        """W_k [rad/m]."""
        return self.harmonics * self.base_wavenumber

    @property
    def n_bins(self) -> int:
        return int(self.harmonics.size)

    def check_coverage(self, x_start: float, x_end: float) -> None:
        """Raise ValueError if the sample would repeat within [x_start, x_end]."""
        if not x_end > x_start:
            raise ValueError(f"x_end must be > x_start, got [{x_start!r}, {x_end!r}]")
        if x_end - x_start > self.period * (1.0 + 1e-12):
            raise ValueError(
                f"run length {x_end - x_start:g} m exceeds the sample period {self.period:g} m; "
                "make the sample with this x_start/x_end or a longer period"
            )

    def _weighted(self, rows: list[int], deriv: int) -> np.ndarray:
        # d^p/dx^p of Re(C e^{iWx}) is Re(C (iW)^p e^{iWx}).
        return self.coefficients[rows] * (1j * self.wavenumbers) ** deriv

    def components(self, x, deriv: int = 0) -> TrackComponents:
        """Components (or their ``deriv``-th x-derivative, deriv 0..2) at points ``x`` [m].

        Direct summation, vectorised in blocks of bounded memory; for uniform grids
        ``components_on_grid`` is much faster.
        """
        deriv = check_deriv(deriv)
        x = np.asarray(x, dtype=float)
        if not np.all(np.isfinite(x)):
            raise ValueError("x must be finite")
        flat = x.ravel()
        out = np.zeros((4, flat.size))
        if self.n_bins:
            coef = self._weighted([0, 1, 2, 3], deriv).T  # (n_bins, 4)
            w = self.wavenumbers
            block = max(1, _CHUNK_ELEMENTS // self.n_bins)
            for s in range(0, flat.size, block):
                phase = np.exp(1j * np.multiply.outer(flat[s:s + block], w))
                out[:, s:s + block] = (phase @ coef).real.T
        return TrackComponents(*(row.reshape(x.shape) for row in out))

    def rails(self, x, deriv: int = 0) -> RailDeviations:
        """Left/right rail deviations (or their x-derivatives) at ``x`` [m]."""
        return rails_from_components(self.components(x, deriv))

    def _grid(self, rows: list[int], x0: float, dx: float, n: int,
              derivs: tuple[int, ...]) -> np.ndarray:
        """(len(rows), len(derivs), n) values on x0 + i dx, exact, via one Bluestein sum."""
        out = np.zeros((len(rows), len(derivs), n))
        if not self.n_bins:
            return out
        h0 = int(self.harmonics.min())
        span = int(self.harmonics.max()) - h0 + 1
        # sum_k D_k e^{i W_k (x0 + i dx)} = e^{i h0 Wb dx i} sum_j D_j w^{ij}, w = e^{i Wb dx},
        # with j = h_k - h0 and D_k = C_k (iW_k)^p e^{i W_k x0}.
        shift = np.exp(1j * self.wavenumbers * x0)
        dense = np.zeros((len(rows) * len(derivs), span), dtype=complex)
        for r, p in enumerate(derivs):
            dense[r::len(derivs), self.harmonics - h0] = self._weighted(rows, p) * shift
        theta = self.base_wavenumber * dx
        values = _chirp_sum(dense, theta, n)
        values *= np.exp(1j * (h0 * theta) * np.arange(n))
        return values.real.reshape(len(rows), len(derivs), n)

    def components_on_grid(self, x0: float, dx: float, n: int, deriv: int = 0) -> TrackComponents:
        """Components (or d/dx, d2/dx2) at x0 + i dx, i = 0..n-1 [m]."""
        check_grid(x0, dx, n, 1.0)
        g = self._grid([0, 1, 2, 3], float(x0), float(dx), int(n), (check_deriv(deriv),))
        return TrackComponents(*g[:, 0, :])

    def wheelset_table(self, x0: float, dx: float, n: int, half_spacing: float) -> np.ndarray:
        """(n, 3, 3) table at x0 + i dx for the solver.

        Axis 1: 0 lateral (y_left + y_right)/2 [m], 1 roll (z_left - z_right)/(2 half_spacing)
        [rad], 2 vertical (z_left + z_right)/2 [m]; axis 2: value, d/dx, d2/dx2.
        ``half_spacing`` is the wheel-rail contact half spacing [m].
        """
        check_grid(x0, dx, n, half_spacing)
        g = self._grid([1, 2, 0], float(x0), float(dx), int(n), (0, 1, 2))
        return wheelset_table_from_centre(g[0], g[1], g[2], float(half_spacing))


def _chirp_sum(a: np.ndarray, theta: float, n: int) -> np.ndarray:
    """X_i = sum_j a[..., j] exp(i theta i j) for i = 0..n-1 (Bluestein, exact in exact arithmetic).

    Uses i j = (i^2 + j^2 - (i - j)^2) / 2, turning the sum into a convolution with
    a chirp; the chirp phases are computed directly so that |chirp| = 1 exactly.
    """
    m = a.shape[-1]
    size = sfft.next_fast_len(n + m - 1)
    k = np.arange(max(n, m), dtype=float)
    chirp = np.exp(0.5j * theta * k * k)
    kernel = np.zeros(size, dtype=complex)
    kernel[:n] = chirp[:n].conj()
    kernel[size - m + 1:] = chirp[1:m][::-1].conj()
    conv = sfft.ifft(sfft.fft(a * chirp[:m], size, axis=-1) * sfft.fft(kernel), axis=-1)
    return conv[..., :n] * chirp[:n]


def make_irregularity(spec_name: str, rng: np.random.Generator, x_start: float, x_end: float,
                      band=(1.0, 80.0), *, jitter: bool = False,
                      period: float | None = None, short_wave: str = "none",
                      contact_patch_length: float = 0.0) -> SpectralIrregularity:
    """Draw a sample of spectrum ``spec_name`` for a run over [x_start, x_end] [m].

    ``band`` is the wavelength band (lambda_min, lambda_max) [m], default 1-80 m.
    ``period`` [m] defaults to max(x_end - x_start, 2 lambda_max) and must be at least
    the run length; the number of frequency bins is about period / lambda_min.
    Phases (and, with ``jitter``, the frequencies inside each bin) come from ``rng``.

    ``short_wave`` (``limenv.track.shortwave.SHORT_WAVE_NAMES``) adds an independent
    short-wave component over the part of ``band`` below its longest wavelength (1 m),
    where it replaces the long-wave spectrum (whose published ranges start at 1-2 m), so
    the long-wave part covers ``(max(band[0], 1 m), band[1])``. It is drawn from ``rng``
    after the long-wave one: before the patch filter, the long-wave part of a seed's sample
    with ``band=(b, 80)`` and short waves is the sample of ``band=(1, 80)`` without them,
    for any b < 1 m. ``contact_patch_length`` (2a [m], 0 = none) multiplies the vertical
    and cross-level harmonics by the contact-patch transfer H(Omega).
    """
    spectrum = get_spectrum(spec_name)
    short = get_short_wave(short_wave)
    patch = non_negative("contact_patch_length", contact_patch_length)
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    lam_min, lam_max = check_band(band)
    x_start, x_end = float(x_start), float(x_end)
    if not (math.isfinite(x_start) and math.isfinite(x_end) and x_end > x_start):
        raise ValueError(f"need finite x_start < x_end, got [{x_start!r}, {x_end!r}]")
    run = x_end - x_start
    period = max(run, 2.0 * lam_max) if period is None else positive("period", period)
    if period < run:
        raise ValueError(f"period must be >= the run length {run:g} m, got {period!r}")
    if short is not None and lam_min >= short.longest_wavelength:
        raise ValueError(f"short_wave {short_wave!r} covers wavelengths below "
                         f"{short.longest_wavelength:g} m, but band[0] = {lam_min:g} m; "
                         f"set band[0] below {short.longest_wavelength:g} m, e.g. band=(0.1, "
                         f"{lam_max:g})")

    subdivisions = JITTER_SUBDIVISIONS if jitter else 1
    # with short waves, the long-wave spectrum stops where the short-wave one takes over
    long_min = lam_min if short is None else max(lam_min, short.longest_wavelength)
    if long_min < lam_max:
        harmonics, coefficients = _draw(spectrum, rng, band, long_min, lam_max, period,
                                        subdivisions)
    else:
        harmonics, coefficients = _draw(NoIrregularity(), rng, band, long_min, lam_max,
                                        period, subdivisions)
    if short is not None:
        h_short, c_short = _draw(short, rng, band, lam_min,
                                 min(lam_max, short.longest_wavelength), period, subdivisions)
        harmonics, coefficients = _merge(harmonics, coefficients, h_short, c_short)
    if patch > 0.0 and harmonics.size:
        gain = contact_patch_transfer(harmonics * (2.0 * math.pi / (period * subdivisions)),
                                      patch)
        coefficients = coefficients.copy()
        coefficients[[0, 2]] *= gain  # vertical and cross-level follow the patch mean
    harmonics = np.ascontiguousarray(harmonics, dtype=np.int64)
    coefficients = np.ascontiguousarray(coefficients)
    harmonics.flags.writeable = False
    coefficients.flags.writeable = False
    name = spectrum.name if short is None else f"{spectrum.name}+{short.name}"
    return SpectralIrregularity(name, (lam_min, lam_max), period * subdivisions,
                                harmonics, coefficients)


def _draw(spectrum, rng: np.random.Generator, band, lam_min: float, lam_max: float,
          period: float, subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """Harmonics and (4, n_bins) coefficients of ``spectrum`` over [lam_min, lam_max].

    A perfect track ('none') draws nothing from ``rng``, so that 'none' + a short-wave
    spectrum is the short-wave component of any long-wave spectrum + it, seed for seed.
    """
    if isinstance(spectrum, NoIrregularity):
        return np.zeros(0, dtype=np.int64), np.zeros((len(COMPONENTS), 0), dtype=complex)
    base = 2.0 * math.pi / (period * subdivisions)
    w0 = base * subdivisions
    w_lo, w_hi = 2.0 * math.pi / lam_max, 2.0 * math.pi / lam_min
    m_lo, m_hi = math.ceil(w_lo / w0), math.floor(w_hi / w0)
    if m_hi < m_lo:
        raise ValueError(f"band {band!r} holds no harmonic of the period {period:g} m; "
                         "use a longer period")
    centres = np.arange(m_lo, m_hi + 1)
    # Bin k spans halfway to its neighbours; the end bins stop at the band edges.
    edges = np.concatenate(([w_lo], (centres[:-1] + 0.5) * w0, [w_hi]))
    half = 0.5 * np.diff(edges)
    nodes = (0.5 * (edges[:-1] + edges[1:]))[:, None] + half[:, None] * _GAUSS_NODES
    variance = np.stack([(spectrum.psd(c, nodes) @ _GAUSS_WEIGHTS) * half for c in COMPONENTS])
    phases = rng.uniform(0.0, 2.0 * math.pi, size=variance.shape)
    coefficients = np.sqrt(2.0 * variance) * np.exp(1j * phases)

    if subdivisions > 1:
        j = subdivisions
        low = centres * j - j // 2
        high = centres * j + j // 2 - 1
        low[0] = math.ceil(w_lo / base)
        high[-1] = math.floor(w_hi / base)
        harmonics = rng.integers(low, high + 1)
    else:
        harmonics = centres
    keep = np.any(variance > 0.0, axis=0)
    return harmonics[keep], coefficients[:, keep]


def _merge(h_a: np.ndarray, c_a: np.ndarray, h_b: np.ndarray,
           c_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The sum of two samples on one harmonic grid: coefficients of shared harmonics add."""
    harmonics, index = np.unique(np.concatenate([h_a, h_b]), return_inverse=True)
    coefficients = np.zeros((c_a.shape[0], harmonics.size), dtype=complex)
    np.add.at(coefficients, (slice(None), index[:h_a.size]), c_a)
    np.add.at(coefficients, (slice(None), index[h_a.size:]), c_b)
    return harmonics, coefficients
