"""Curving results: Q/P, dP/P, car-body lateral acceleration and deck lateral displacement
of passages over the curved viaduct against speed, radius and cant deficiency
(``limenv curve``; docs/CURVES.md).

Each case is a passage of ``PAPER_CASE_CURVED`` (the paper's three spans on one curve with
clothoid transitions, the creep contact, the paper case's track irregularity) with the
radius ``R``, the speed ``V`` and the cant that leaves the cant deficiency ``I`` at that
speed: ``h = h_eq - I`` with the equilibrium cant ``h_eq = 2 b0 V^2 / (g R)``. A case whose
cant falls outside ``[0, max_cant]`` is not run (it is listed, with the cant it would
need). Per passage, the maxima over the passage:

- ``qp_wheel``: the per-wheel derailment factor Y/Q (EN 14363's Y/Q, ``qp_wheel`` series);
- ``qp_2m``: EN 14363's (Y/Q)_2m, the per-wheel Y/Q averaged over a sliding 2 m of track
  (``sliding_mean``), the quantity compared with Nadal's limit;
- ``dpp``: the offload factor dP/P;
- ``carbody_lateral_acc``: the car-body lateral acceleration in the track plane (centre
  point and the ends), whose quasi-static part is the uncompensated acceleration
  ``a_nc = V^2 / R - g h / (2 b0)``;
- ``deck_lateral_disp``: the girders' lateral midspan displacement (total, quasi-static
  offset under the eccentric and centrifugal loads included).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from limenv import validation as v
from limenv.sim.config import Scenario
from limenv.sim.presets import PAPER_CASE_CURVED
from limenv.sim.results import CENTRE_L, LATERAL
from limenv.track.alignment import MAX_CANT, MIN_RADIUS

RADII = (150.0, 300.0, 600.0)  # [m]
DEFICIENCIES_MM = (0.0, 65.0, 110.0)  # balanced, and the metros' usual deficiencies [mm]
SPEEDS_KMH = tuple(float(s) for s in range(30, 101, 10))
MAX_CANT_MM = 120.0  # metros' design cant limit on 1435 mm gauge (docs/CURVES.md) [mm]
WINDOW_M = 2.0  # EN 14363's sliding mean of Y/Q [m]


@dataclass(frozen=True)
class CurveCase:
    """One passage of the grid: radius [m], cant deficiency [mm], speed [km/h] and the cant
    [mm] that leaves that deficiency (``runs`` false where it lies outside the range)."""

    radius: float
    deficiency_mm: float
    speed_kmh: float
    cant_mm: float
    runs: bool


def equilibrium_cant_mm(speed_kmh: float, radius: float, b0: float, g: float) -> float:
    """The cant [mm] that balances the centrifugal acceleration: 2 b0 V^2 / (g R)."""
    return 1e3 * 2.0 * b0 * (speed_kmh / 3.6) ** 2 / (g * radius)


def curve_cases(radii=RADII, deficiencies_mm=DEFICIENCIES_MM, speeds_kmh=SPEEDS_KMH,
                max_cant_mm: float = MAX_CANT_MM,
                base: Scenario = PAPER_CASE_CURVED) -> list[CurveCase]:
    """Every (radius, deficiency, speed) of the grid with its cant (checked inputs)."""
    max_cant_mm = v.in_range("max_cant", max_cant_mm, 0.0, 1e3 * MAX_CANT, lo_open=True)
    b0, g = base.creep.half_spacing, base.vehicle.gravity
    out = []
    for R in radii:
        R = v.in_range("radius", R, MIN_RADIUS, math.inf)
        for d in deficiencies_mm:
            d = v.in_range("deficiency", d, 0.0, 300.0)
            for s in speeds_kmh:
                s = v.in_range("speed", s, 1.0, 150.0)
                h = equilibrium_cant_mm(s, R, b0, g) - d
                out.append(CurveCase(R, d, s, h, 0.0 <= h <= max_cant_mm))
    return out


def sliding_mean(x: np.ndarray, n: int) -> np.ndarray:
    """Means of ``n`` consecutive rows of ``x`` (axis 0), one per window position
    (``len(x) - n + 1`` rows; the whole mean when ``n >= len(x)``)."""
    x = np.asarray(x, dtype=float)
    n = max(1, min(int(n), x.shape[0]))
    c = np.cumsum(np.concatenate([np.zeros((1,) + x.shape[1:]), x]), axis=0)
    return (c[n:] - c[:-n]) / n


def case_scenario(case: CurveCase, base: Scenario = PAPER_CASE_CURVED, **fields) -> Scenario:
    """The passage of ``case``: ``base`` on the case's radius, cant and speed."""
    from limenv.sim.passage import scenario_from

    return scenario_from(base, curve_radius=case.radius, cant=case.cant_mm,
                         speed_kmh=case.speed_kmh, **fields)


def passage_indices(res, scenario: Scenario) -> dict[str, float]:
    """The maxima of one passage (module docstring)."""
    s = res.signals
    Y = np.abs(s["wheel_lateral_force"])
    Q = np.maximum(s["wheel_load"], 1.0)  # a lifted wheel (P = 0) reads its Y over 1 N
    n = round(WINDOW_M / (scenario.speed_kmh / 3.6 * scenario.dt))
    cb = s["carbody_acc"][..., CENTRE_L:]
    return {
        "qp_wheel": float(np.max(s["qp_wheel"])),
        "qp_2m": float(np.max(sliding_mean((Y / Q).reshape(Y.shape[0], -1), n))),
        "dpp": float(np.max(s["dpp"])),
        "carbody_lateral_acc": float(np.max(np.abs(cb))),
        "deck_lateral_disp": float(np.max(np.abs(s["deck_disp"][..., LATERAL]))),
        "status": int(res.status),
    }


def run_cases(cases: list[CurveCase], seed: int = 1, progress=None, **fields) -> list[dict]:
    """One row per case: the case and, where it runs, its passage's indices (the same
    irregularity seed for every case)."""
    from limenv.sim import Simulator

    rows = []
    for k, case in enumerate(cases):
        row = {"radius_m": case.radius, "deficiency_mm": case.deficiency_mm,
               "speed_kmh": case.speed_kmh, "cant_mm": case.cant_mm, "run": case.runs}
        if case.runs:
            sc = case_scenario(case, **fields)
            row.update(passage_indices(Simulator(sc).run(seed=seed), sc))
        rows.append(row)
        if progress is not None:
            progress(k + 1, len(cases), row)
    return rows


def write_figure(rows: list[dict], path) -> None:
    """Q/P (2 m), dP/P and the car-body lateral acceleration against speed, one line per
    radius and deficiency. Needs matplotlib (the ``figures`` extra)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = (("qp_2m", "(Y/Q)$_{2m}$ per wheel [-]"), ("dpp", "dP/P [-]"),
            ("carbody_lateral_acc", "car-body lateral acc. [m/s$^2$]"))
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), constrained_layout=True)
    styles = dict(zip(sorted({r["deficiency_mm"] for r in rows}), ("-", "--", ":", "-."),
                      strict=False))
    colours = dict(zip(sorted({r["radius_m"] for r in rows}), ("C0", "C1", "C2", "C3", "C4"),
                       strict=False))
    for R in colours:
        for d in styles:
            sel = [r for r in rows if r["radius_m"] == R and r["deficiency_mm"] == d
                   and r["run"]]
            if not sel:
                continue
            for ax, (key, _) in zip(axes, keys, strict=True):
                ax.plot([r["speed_kmh"] for r in sel], [r[key] for r in sel], styles[d],
                        color=colours[R], marker="o", ms=3, label=f"R {R:g} m, I {d:g} mm")
    for ax, (_, label) in zip(axes, keys, strict=True):
        ax.set_xlabel("speed [km/h]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.savefig(path, dpi=120)
    plt.close(fig)
