"""Figure: the resonance speeds of a viaduct against Yang and Yau's closed form.

``python docs/viaduct_resonance.py [--points 41] [--out docs/viaduct_resonance.png]``

A speed scan of a train of ten paper cars (d = 18.37 m, tare, rigid contact, perfect track) over
8 simply supported spans of per-span modal groups (``modal_basis='span'``, the first
vertical and lateral modes, 3.16 and 3.05 Hz). The span is two car lengths, 36.74 m
instead of the paper's 29.9 m: Yang and Yau's cancellation factor ``|cos(pi k L / d)|`` is
then 1 at every resonance ``v_k = f1 d / k`` (at 29.9 m it is 0.39 for k = 1, whose peak
the cancellation at 227 km/h would bend). The largest vertical midspan acceleration of
span 7 per speed (the spans' groups are independent: span 28 of 30 gives the same peaks), the peaks located by ``limenv.bridge.resonance.peak_speed``, the
resonance speeds of k = 1, 2, 3 (70, 105, 209 km/h) marked. Also writes the numbers to
``logs/viaduct_resonance.json``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from limenv.bridge import BridgeConfig
from limenv.bridge.resonance import peak_speed, resonance_scan, resonance_speeds

ROOT = Path(__file__).resolve().parents[1]
CAR_LENGTH = 18.37  # m, the paper car (limenv.vehicle)


def viaduct() -> BridgeConfig:
    return BridgeConfig(n_spans=8, span_length=2 * CAR_LENGTH, modal_basis="span", n_modes=3,
                        monitor_spans=(7,))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=41, help="speeds of the scan, 55-240 km/h")
    ap.add_argument("--out", default=str(ROOT / "docs" / "viaduct_resonance.png"))
    args = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cfg = viaduct()
    speeds = np.linspace(55.0, 240.0, args.points)
    acc = resonance_scan(cfg, speeds, n_cars=10)
    v_k = 3.6 * resonance_speeds(cfg.target_vertical_hz, CAR_LENGTH)
    found = {}
    for k, v in enumerate(v_k, start=1):
        near = np.abs(speeds / v - 1.0) <= 0.12
        found[k] = peak_speed(speeds[near], acc[near])
    fig, ax = plt.subplots(figsize=(7, 3.6))
    ax.plot(speeds, acc, "o-", ms=3, label="8-span viaduct, span 7, 10 cars")
    for k, v in enumerate(v_k, start=1):
        ax.axvline(v, color="0.6", ls="--", lw=0.8)
        ax.text(v, acc.max() * 1.02, f"k={k}", ha="center", fontsize=8)
    ax.set_xlabel("train speed [km/h]")
    ax.set_ylabel("max vertical midspan acceleration [m/s$^2$]")
    ax.set_title("Resonance speeds f1 d / k (Yang and Yau) in a speed scan", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    report = {"speeds_kmh": speeds.tolist(), "max_vertical_acc_ms2": acc.tolist(),
              "yang_yau_kmh": v_k.tolist(), "peaks_kmh": list(found.values())}
    Path(ROOT / "logs").mkdir(exist_ok=True)
    (ROOT / "logs" / "viaduct_resonance.json").write_text(json.dumps(report, indent=2))
    for k, v in enumerate(v_k, start=1):
        print(f"k={k}: Yang-Yau {v:6.1f} km/h, peak {found[k]:6.1f} km/h "
              f"({100 * (found[k] / v - 1):+.2f} %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
