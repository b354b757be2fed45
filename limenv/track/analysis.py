"""Which class is a track? RMS and PSD of a measured profile against the named spectra.

The profile's four components (docs/REFERENCE-DATA.md 3.4: vertical (z_l + z_r)/2, alignment
(y_l + y_r)/2, cross-level z_l - z_r, gauge y_l - y_r) are band-filtered
(``MeasuredProfile.band_filtered``) and their RMS compared with sqrt(integral of S over the
band) of every spectrum. The one-sided PSD [m^2/(rad/m)] of each component is estimated
by Welch's method (Hann window, segments of 2 lambda_max, half overlap, linear detrend) on
the band-filtered profile; its mean log10 ratio to each spectrum over the band is reported.
"""

from __future__ import annotations

import math

import numpy as np

from limenv.track.profile import MeasuredProfile
from limenv.track.spectra import COMPONENTS, SPECTRUM_NAMES, band_rms, check_band, get_spectrum


def profile_components(profile: MeasuredProfile, x: np.ndarray) -> dict[str, np.ndarray]:
    """The four centre-line components [m] of ``profile`` at ``x`` [m]."""
    z_l, z_r, y_l, y_r = profile.rails(x)
    return {"vertical": 0.5 * (z_l + z_r), "alignment": 0.5 * (y_l + y_r),
            "cross_level": z_l - z_r, "gauge": y_l - y_r}


def profile_psd(profile: MeasuredProfile, band) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Wavenumbers [rad/m] inside ``band`` and the Welch PSD of each component there."""
    lam_min, lam_max = check_band(band)
    filtered = profile.band_filtered((lam_min, lam_max))
    x = filtered.x
    dx = float(x[1] - x[0])
    comps = profile_components(filtered, x)
    nperseg = min(x.size, int(round(2.0 * lam_max / dx)))
    out = {}
    for name in COMPONENTS:
        from scipy import signal  # here: scipy.signal takes 0.5-1 s to import

        omega, p = signal.welch(comps[name], fs=2.0 * math.pi / dx, window="hann",
                                nperseg=nperseg, detrend="linear")
        out[name] = p
    inside = (omega >= 2.0 * math.pi / lam_max) & (omega <= 2.0 * math.pi / lam_min)
    return omega[inside], {k: v[inside] for k, v in out.items()}


def summarize_profile(profile: MeasuredProfile, band=(1.0, 80.0)) -> dict:
    """RMS per component (raw and in the band) and the comparison with every spectrum."""
    band = check_band(band)
    length = profile.x_end - profile.x_start
    if length < 2.0 * band[1]:
        raise ValueError(f"profile {profile.name} is {length:g} m long; the band's longest "
                         f"wavelength {band[1]:g} m needs at least {2 * band[1]:g} m")
    filtered = profile.band_filtered(band)
    raw = profile_components(profile, filtered.x)
    inband = profile_components(filtered, filtered.x)
    omega, psd = profile_psd(profile, band)
    rms = {c: {"rms_mm": 1e3 * float(np.sqrt(np.mean(raw[c] ** 2))),
               "band_rms_mm": 1e3 * float(np.sqrt(np.mean(inband[c] ** 2)))}
           for c in COMPONENTS}
    spectra = {}
    for name in SPECTRUM_NAMES:
        if name == "none":
            continue
        spectrum = get_spectrum(name)
        per = {}
        for c in COMPONENTS:
            target = 1e3 * band_rms(spectrum, c, band)
            s = spectrum.psd(c, omega)
            ok = (s > 0) & (psd[c] > 0)
            per[c] = {"target_rms_mm": target,
                      "rms_ratio": rms[c]["band_rms_mm"] / target if target > 0 else None,
                      "mean_log10_psd_ratio":
                          float(np.mean(np.log10(psd[c][ok] / s[ok]))) if ok.any() else None}
        spectra[name] = per
    closest = min(spectra, key=lambda n: sum(abs(math.log10(v["rms_ratio"]))
                                             for v in spectra[n].values() if v["rms_ratio"]))
    return {"profile": profile.name, "profile_sha256": profile.content_hash,
            "x_range_m": [profile.x_start, profile.x_end], "points": int(profile.x.size),
            "band_m": list(band), "components": rms, "spectra": spectra,
            "closest_spectrum": closest}


def write_psd_figure(profile: MeasuredProfile, band, path) -> None:
    """The profile's PSD per component against every spectrum over the band (matplotlib)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    omega, psd = profile_psd(profile, band)
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.5), sharex=True)
    for ax, c in zip(axes.ravel(), COMPONENTS, strict=True):
        ax.loglog(omega, psd[c], "k", lw=1.2, label=profile.name)
        for name in SPECTRUM_NAMES:
            if name != "none":
                ax.loglog(omega, get_spectrum(name).psd(c, omega), lw=0.8, label=name)
        ax.set_title(c)
        ax.set_ylabel("PSD [m^2/(rad/m)]")
        ax.grid(alpha=0.3, which="both")
    for ax in axes[1]:
        ax.set_xlabel("wavenumber [rad/m]")
    axes[0, 0].legend(fontsize=6)
    fig.suptitle(f"{profile.name}: Welch PSD, band {band[0]:g}-{band[1]:g} m")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
