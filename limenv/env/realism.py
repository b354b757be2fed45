"""Checks of the keyword arguments that make LimBridge-v0 closer to a vehicle in service.

Sensor noise and delay, the actuator rate limit and the track preview
(``limenv.env.interface``), and the vehicle parameters drawn per episode
(``limenv.env.randomize``). Each check names the argument and its accepted range; every
feature is off at its default, which leaves the environment bit for bit as without it.
"""

from __future__ import annotations

import numpy as np

from limenv import validation as v

MAX_DELAY = 1000  # longest sensor delay [control steps]
MAX_PREVIEW_POINTS = 1000  # preview points ahead of the front wheelset
MAX_TOLERANCE = 0.5  # largest relative half-width of a parameter draw
NOISE_FIELDS = ("acc_noise_density", "rate_noise_density", "displacement_noise_density")


def _flag(name: str, value) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise v.ArgumentTypeError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def _rate_limit(cfg, name: str, applies: bool, control_modes: str) -> float | None:
    value = getattr(cfg, name)
    if value is None:
        return None
    rate = v.positive(name, value)
    if not applies:
        raise ValueError(f"{name} limits an action of control={control_modes}, "
                         f"got control={cfg.control!r}")
    return rate


def preview_points(distance: float, spacing: float) -> int:
    """Preview points 0, spacing, 2 spacing, ... up to ``distance`` (0 without preview)."""
    if distance <= 0.0:
        return 0
    return int(np.floor(distance / spacing + 1e-9)) + 1


def check_interface(cfg, checked: dict) -> dict:
    """Sensor noise and delay, rate limits and preview of ``cfg`` (an ``EnvConfig``; the
    fields already in ``checked`` are valid), as the plain values they are kept as."""
    out = {name: v.non_negative(name, getattr(cfg, name)) for name in NOISE_FIELDS}
    if checked["observation"] != "sensors" and any(out.values()):
        noisy = [name for name in NOISE_FIELDS if out[name]]
        raise ValueError(f"{', '.join(noisy)}: sensor noise applies to observation="
                         f"'sensors' only (the 'full' observation is the mechanical state itself); set "
                         f"it to 0 or use observation='sensors', got "
                         f"observation={checked['observation']!r}")
    out["sensor_bandwidth"] = (None if cfg.sensor_bandwidth is None
                               else v.in_range("sensor_bandwidth", cfg.sensor_bandwidth,
                                               0.0, 1e6, lo_open=True))
    out["sensor_delay"] = v.integer("sensor_delay", cfg.sensor_delay, 0, MAX_DELAY)
    out["force_rate_limit"] = _rate_limit(cfg, "force_rate_limit",
                                          checked["control"] in ("suspension", "both"),
                                          "'suspension' or 'both'")
    out["current_rate_limit"] = _rate_limit(cfg, "current_rate_limit",
                                            checked["control"] in ("motor", "both"),
                                            "'motor' or 'both'")
    out["preview_distance"] = v.in_range("preview_distance", cfg.preview_distance, 0.0, 1e4)
    out["preview_spacing"] = v.in_range("preview_spacing", cfg.preview_spacing, 0.0, 1e3,
                                        lo_open=True)
    n = preview_points(out["preview_distance"], out["preview_spacing"])
    if n > MAX_PREVIEW_POINTS:
        raise ValueError(f"preview_distance / preview_spacing must give at most "
                         f"{MAX_PREVIEW_POINTS} preview points, got {cfg.preview_distance!r} / "
                         f"{cfg.preview_spacing!r} ({n} points)")
    out["wheelbase_preview"] = _flag("wheelbase_preview", cfg.wheelbase_preview)
    return out


def check_randomization(cfg, checked: dict) -> dict:
    """Payload range and suspension tolerances of ``cfg``, as kept."""
    out = {}
    if cfg.payload_range is None:
        out["payload_range"] = None
    else:
        lo, hi = v.pair("payload_range", cfg.payload_range,
                        "a (low, high) payload fraction, 0 = tare AW0, 1 = crush AW2")
        lo = v.in_range("payload_range[0]", lo, 0.0, 1.0)
        hi = v.in_range("payload_range[1]", hi, lo, 1.0)
        out["payload_range"] = (lo, hi)
        if checked["load"] != "AW2":
            raise ValueError(f"payload_range draws the car-body mass between the tare (AW0) "
                             f"and crush (AW2) masses itself: leave load at 'AW2', got "
                             f"load={checked['load']!r}")
    for name in ("stiffness_tolerance", "damping_tolerance"):
        out[name] = v.in_range(name, getattr(cfg, name), 0.0, MAX_TOLERANCE)
    return out
