"""``limenv hunting``: wheel-rail contact data, kinematic wavelengths and the critical
(hunting) speed of one car on rigid straight track (limenv.vehicle.lateral)."""

from __future__ import annotations

import argparse
import math

import numpy as np

from limenv.cli._output import print_json
from limenv.vehicle import LOAD_CASES, VehicleConfig
from limenv.vehicle.contact import HertzContact
from limenv.vehicle.guidance import CreepContact, guidance_model
from limenv.vehicle.lateral import (
    critical_speed_eigen,
    lateral_car,
    lateral_eigenvalues,
    limit_cycle_speed,
)
from limenv.vehicle.wheel_profile import WheelProfile

PAPER_SPEEDS_KMH = (50.0, 70.0, 90.0)  # paper Sec. 3.1
SCAN_KMH = np.arange(20.0, 501.0, 10.0)
WHEELSET_Y = [9, 11, 13, 15]


def register(subparsers) -> None:
    p = subparsers.add_parser("hunting", help="creep contact data, kinematic wavelengths and "
                              "the critical (hunting) speed of one car on rigid straight track")
    p.add_argument("--load", choices=LOAD_CASES, default="AW2",
                   help="load case: AW0 tare, AW2 crush (default)")
    p.add_argument("--profile", choices=("conical", "worn_arc"), default="conical",
                   help="wheel tread: 1:20 cone (default) or an LM-type worn arc")
    p.add_argument("--friction", type=float, default=CreepContact().friction,
                   help="wheel-rail friction coefficient (default 0.3)")
    p.add_argument("--nonlinear", action="store_true",
                   help="also find the lowest speed of a flange limit cycle (time runs, slower)")
    p.add_argument("--no-tilt-gravity", dest="tilt_gravity", action="store_false",
                   help="leave out the gravitational stiffness of the tilted bodies")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def summary(load: str, profile: str = "conical", friction: float = 0.3,
            nonlinear: bool = False, cfg: VehicleConfig | None = None,
            tilt_gravity: bool = True) -> dict:
    """Everything ``limenv hunting`` prints, SI units; ``tilt_gravity``: the lateral model's
    gravitational stiffness of the tilted bodies (limenv.vehicle.lateral.lateral_car)."""
    cfg = VehicleConfig() if cfg is None else cfg
    contact = CreepContact(profile=WheelProfile(kind=profile), friction=friction)
    r0 = HertzContact().wheel_radius
    model = lateral_car(cfg, load, tilt_gravity)
    guidance = guidance_model(contact, r0, model.wheel_loads)
    geo = guidance.geometry
    lam = geo.derivative_at_centre()[0] / 2.0
    b, d = geo.half_spacing, cfg.wheelbase_half
    f11, f22, f23, f33 = guidance.coefficients[0, 0]
    ell = contact.coefficients(float(guidance.loads[0, 0]), geo).ellipse
    crit = {law: critical_speed_eigen(model, guidance, SCAN_KMH / 3.6, law)
            for law in ("tangent", "linear")}
    mode = lateral_eigenvalues(model, guidance, crit["tangent"])
    k = int(np.argmax(mode.real)) if math.isfinite(crit["tangent"]) else None
    damping = {}
    for kmh in PAPER_SPEEDS_KMH:
        ev = lateral_eigenvalues(model, guidance, kmh / 3.6)
        ev = ev[ev.imag > 1e-6]
        j = int(np.argmin(-ev.real / np.abs(ev)))
        damping[kmh] = {"damping_ratio": float(-ev[j].real / abs(ev[j])),
                        "frequency_hz": float(ev[j].imag / (2 * math.pi))}
    out = {
        "load": load,
        "tilt_gravity": tilt_gravity,
        "profile": profile,
        "friction": friction,
        "equivalent_conicity": lam,
        "wheel_load_N": float(guidance.loads[0, 0]),
        "contact_ellipse_m": {"a": ell.semi_axis_x, "b": ell.semi_axis_y},
        "kalker_coefficients": {"f11_N": f11, "f22_N": f22, "f23_Nm": f23, "f33_Nm2": f33},
        "klingel_wavelength_m": {
            "wheelset": 2 * math.pi * math.sqrt(r0 * b / lam),
            "bogie_f11_eq_f22": 2 * math.pi * math.sqrt(r0 * b / lam * (1 + (d / b) ** 2)),
            "bogie_kalker": 2 * math.pi * math.sqrt(r0 * b / lam
                                                    * (1 + f22 * d * d / (f11 * b * b)))},
        "critical_speed_m_s": {"saturated_tangent": crit["tangent"],
                               "linear_kalker": crit["linear"]},
        "hunting_frequency_hz": float(abs(mode[k].imag) / (2 * math.pi)) if k is not None
        else math.nan,
        "least_damped_mode_at_paper_speeds": damping,
    }
    if nonlinear and math.isfinite(crit["tangent"]):
        out["limit_cycle_speed_m_s"] = limit_cycle_speed(model, guidance, 1.1 * crit["tangent"],
                                                         WHEELSET_Y, tol_speed=1.0 / 3.6)
    return out


def run(args: argparse.Namespace) -> int:
    s = summary(args.load, args.profile, args.friction, args.nonlinear,
                tilt_gravity=args.tilt_gravity)
    if args.json:
        print_json(s)
        return 0
    print(f"LIM car {s['load']} on rigid straight track, {s['profile']} tread, "
          f"mu = {s['friction']}")
    e, f = s["contact_ellipse_m"], s["kalker_coefficients"]
    print(f"  equivalent conicity {s['equivalent_conicity']:.4f}; wheel load "
          f"{s['wheel_load_N'] / 1e3:.2f} kN; contact ellipse {2e3 * e['a']:.2f} x "
          f"{2e3 * e['b']:.2f} mm")
    print(f"  Kalker: f11 {f['f11_N'] / 1e6:.2f} MN, f22 {f['f22_N'] / 1e6:.2f} MN, "
          f"f23 {f['f23_Nm'] / 1e3:.2f} kN m, f33 {f['f33_Nm2']:.1f} N m^2")
    w = s["klingel_wavelength_m"]
    print(f"  kinematic wavelength [m]: wheelset {w['wheelset']:.2f}, rigid bogie "
          f"{w['bogie_f11_eq_f22']:.2f} (f11 = f22), {w['bogie_kalker']:.2f} (Kalker)")
    c = s["critical_speed_m_s"]
    print(f"  critical speed [km/h]: {3.6 * c['saturated_tangent']:.1f} (saturated law), "
          f"{3.6 * c['linear_kalker']:.1f} (linear Kalker); hunting at "
          f"{s['hunting_frequency_hz']:.2f} Hz")
    if "limit_cycle_speed_m_s" in s:
        print(f"  flange limit cycle persists down to {3.6 * s['limit_cycle_speed_m_s']:.1f} km/h")
    for kmh, m in s["least_damped_mode_at_paper_speeds"].items():
        print(f"  {kmh:.0f} km/h: least damped mode {m['frequency_hz']:.2f} Hz, "
              f"damping ratio {m['damping_ratio']:.3f}")
    return 0
