"""Resonance of a viaduct of simple spans under a train of equal cars (Yang and Yau).

A train of cars of length ``d`` loads a simply supported span periodically; the free
vibration each car leaves adds in phase when a car passes in a whole number ``k`` of the
span's first periods, at the speeds ``v_k = f1 d / k`` (Yang, Yau and Hsu 1997, "Vibration
of simple beams due to trains moving at high speeds", Eng. Struct. 19(11)). The same
authors' cancellation factor ``|cos(pi f1 L / v)|`` (L the span) scales the residual
vibration of each car: at ``v_k`` it is ``|cos(pi k L / d)|``, 1 for every k where the
span is a whole number of car lengths, so that the peaks of a speed scan sit at ``v_k``.

``resonance_scan`` runs the passages of such a scan over a viaduct of per-span modal
groups (``limenv.bridge.viaduct``) and ``peak_speed`` locates a peak of it.
"""

from __future__ import annotations

import numpy as np

from limenv.validation import integer, positive


def resonance_speeds(f1_hz: float, car_length: float, orders=(1, 2, 3)) -> np.ndarray:
    """Yang and Yau's resonance speeds ``f1 d / k`` [m/s] of the orders ``k``."""
    positive("f1_hz", f1_hz)
    positive("car_length", car_length)
    return np.array([f1_hz * car_length / integer("order", k, 1) for k in orders])


def resonance_scan(bridge, speeds_kmh, *, n_cars: int = 4, load: str = "AW0",
                   contact: str = "rigid", dt: float = 1e-3) -> np.ndarray:
    """Largest vertical midspan acceleration [m/s^2] of the bridge's monitored spans (the
    largest over them) in a passage at each speed [km/h], on a perfect track; the tare
    load case by default (the closed form is one of moving forces: the cars' mass on the
    deck lowers the span's frequency, by about 4 % at k = 1 with the crush load AW2)."""
    from limenv.sim import Scenario, Simulator
    from limenv.sim.outputs import label_index

    vert = label_index("direction", "vertical")
    out = []
    for v in speeds_kmh:
        sim = Simulator(Scenario(bridge=bridge, speed_kmh=float(v), n_cars=n_cars, load=load,
                                 contact=contact, dt=dt, irregularity="none"))
        res = sim.run(seed=0)
        out.append(float(np.abs(res.signals["deck_acc"][..., vert]).max()))
    return np.array(out)


def peak_speed(speeds, response) -> float:
    """Speed of the largest response, refined by the parabola through it and its two
    neighbours (the scan's largest value must not be at an end)."""
    s = np.asarray(speeds, dtype=float)
    r = np.asarray(response, dtype=float)
    i = int(np.argmax(r))
    if i == 0 or i == r.size - 1:
        raise ValueError(f"peak_speed: the largest response is at the end of the scan "
                         f"({s[i]:g}); widen the speeds")
    x, y = s[i - 1:i + 2], r[i - 1:i + 2]
    a, b, _ = np.polyfit(x, y, 2)
    return float(-b / (2 * a))
