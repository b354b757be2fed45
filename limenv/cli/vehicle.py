"""``limenv vehicle``: masses, static loads and rigid-track natural frequencies of one car."""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from limenv.cli._output import print_json
from limenv.vehicle import LOAD_CASES, VehicleConfig, build_car, rigid_track_modes

# paper Sec. 3.1: average static axle loads (without the LIM attraction)
_PAPER_AXLE_LOAD = {"AW0": 74.95e3, "AW2": 109.38e3}  # [N]


def register(subparsers) -> None:
    p = subparsers.add_parser("vehicle", help="masses, static wheel loads and natural "
                              "frequencies of one LIM car on a rigid track")
    p.add_argument("--load", choices=LOAD_CASES, default="AW2",
                   help="load case: AW0 tare, AW2 crush (default)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def summary(load: str, cfg: VehicleConfig | None = None) -> dict:
    """Everything ``limenv vehicle`` prints, SI units."""
    cfg = VehicleConfig() if cfg is None else cfg
    car = build_car(cfg, load)
    car_lim = build_car(cfg, load, include_lim_stiffness=True)
    car_g10 = build_car(dataclasses.replace(cfg, gravity=10.0), load)
    modes, modes_lim = rigid_track_modes(car), rigid_track_modes(car_lim)
    return {
        "load": load,
        "gravity_m_s2": cfg.gravity,
        "mass_kg": {"car_body": cfg.car_body_mass_for(load), "bogie": cfg.bogie_mass,
                    "wheelset": cfg.wheelset_mass, "car": car.mass},
        "car_body_inertia_kg_m2": dict(zip(("roll", "pitch", "yaw"),
                                           cfg.car_body_inertia_for(load), strict=True)),
        "lim_attraction_per_motor_N": float(car.static_lim_force[0]),
        "axle_load_N": {"without_lim": car.static_wheel_loads_without_lim.sum(axis=1),
                        "with_lim": car.static_axle_loads, "paper": _PAPER_AXLE_LOAD[load],
                        # the paper's values are reproduced with g = 10 m/s^2
                        "without_lim_at_g_10": car_g10.static_wheel_loads_without_lim.sum(axis=1)},
        "wheel_load_N": {"without_lim": car.static_wheel_loads_without_lim,
                         "with_lim": car.static_wheel_loads},
        "car_weight_on_track_N": float(-car.f_static.sum()),
        "frequencies_hz": {"without_lim": modes.frequencies_hz, "with_lim": modes_lim.frequencies_hz},
        "mode_labels": {"without_lim": modes.labels, "with_lim": modes_lim.labels},
    }


def run(args: argparse.Namespace) -> int:
    s = summary(args.load)
    if args.json:
        print_json(s)
        return 0
    m = s["mass_kg"]
    print(f"LIM car, load case {s['load']} (g = {s['gravity_m_s2']} m/s^2)")
    print(f"  masses [t]: car body {m['car_body'] / 1e3:.3f}, bogie {m['bogie'] / 1e3:.3f}, "
          f"wheelset {m['wheelset'] / 1e3:.3f}, car {m['car'] / 1e3:.3f}")
    print(f"  LIM attraction per motor {s['lim_attraction_per_motor_N'] / 1e3:.2f} kN; "
          f"car weight on the track {s['car_weight_on_track_N'] / 1e3:.2f} kN")
    a = s["axle_load_N"]
    print(f"  static axle load [kN]: without LIM {np.mean(a['without_lim']) / 1e3:.2f}, "
          f"with LIM {np.mean(a['with_lim']) / 1e3:.2f}; paper {a['paper'] / 1e3:.2f} "
          f"(without LIM at g = 10 m/s^2: {np.mean(a['without_lim_at_g_10']) / 1e3:.2f})")
    w = s["wheel_load_N"]
    print(f"  static wheel load [kN]: without LIM {np.mean(w['without_lim']) / 1e3:.2f}, "
          f"with LIM {np.mean(w['with_lim']) / 1e3:.2f}")
    print("  rigid-track modes      f [Hz]   f with LIM [Hz]  label (with LIM)")
    f0, f1 = s["frequencies_hz"]["without_lim"], s["frequencies_hz"]["with_lim"]
    for k, (fa, fb) in enumerate(zip(f0, f1, strict=True)):
        print(f"  {k + 1:2d} {s['mode_labels']['without_lim'][k]:<28s} {fa:7.3f}  {fb:7.3f}"
              f"  {s['mode_labels']['with_lim'][k]}")
    return 0
