"""The curve's quasi-static lateral acceleration at a controller's sensors.

On a curve the car-body lateral accelerometers read, beside the body's own motion, the
uncompensated acceleration of their station (``limenv.sim.curve``)::

    a_nc(x) = V^2 kappa(x) - g h(x) / (2 b0)

(``kappa`` the curvature, ``h`` the cant, ``2 b0`` the contact-point distance). It is no
vibration: the car body has to follow the curve, no secondary suspension removes it, and a
controller that integrates it into an "absolute velocity" pushes its lateral actuators
against it for the whole curve, at many times their straight-track force. The line's
alignment is known to the vehicle (line data, read with the train's position and speed,
both in the observation), so a curve-aware controller subtracts ``a_nc`` at each sensor's
station before its estimator: ``QuasiStaticLateral``.

The same line data give the curvature under each bogie, which sets the guidance force the
leading wheelset's flange has to supply (the bogie's yaw equilibrium in the curve, nearly
independent of speed). A lateral force pushing the bogie towards the curve's centre takes
part of it, and relieves the outer wheel's flange and Q/P; its reaction pushes the car body
outwards, where the secondary springs hold it. ``Skyhook``'s ``curving_gain`` adds that
force in proportion to the curvature.

What stays in the reading is the body's own motion relative to the track, including its
quasi-static roll on the suspension (``g phi_b``, a few per cent of ``a_nc``), which the
estimators' leaky integration bounds.
"""

from __future__ import annotations

import numpy as np

from limenv.env.observation import POSITION_LABEL, SPEED


class QuasiStaticLateral:
    """``a_nc`` at fixed stations of the train, from the observed speed and position.

    ``x``, ``kappa``, ``cant``: the alignment's knots (piecewise linear between them, as
    ``limenv.track.alignment.Alignment``; beyond its ends the end values); ``offsets``:
    the sensors' stations relative to the front axle [m]; ``speed_index``,
    ``position_index``: the observation entries of the speed and of the front axle's
    position, the latter scaled by ``1 / position_scale`` [m]. JSON-able ``params``
    rebuild it.
    """

    def __init__(self, x, kappa, cant, gravity: float, contact_half_spacing: float,
                 offsets, speed_index: int, position_index: int, position_scale: float):
        self.x = np.asarray(x, dtype=float)
        self.kappa = np.asarray(kappa, dtype=float)
        self.cant = np.asarray(cant, dtype=float)
        if self.x.ndim != 1 or self.x.size < 2 or self.kappa.shape != self.x.shape \
                or self.cant.shape != self.x.shape:
            raise ValueError("x, kappa and cant must be 1-D knots of one length >= 2, got "
                             f"shapes {self.x.shape}, {self.kappa.shape}, {self.cant.shape}")
        if np.any(np.diff(self.x) <= 0.0):
            raise ValueError("x (the knots' stations) must be strictly increasing")
        if not contact_half_spacing > 0.0:
            raise ValueError(f"contact_half_spacing must be > 0 m, got {contact_half_spacing}")
        if not position_scale > 0.0:
            raise ValueError(f"position_scale must be > 0 m, got {position_scale}")
        self.gravity = float(gravity)
        self.b0 = float(contact_half_spacing)
        self.offsets = np.asarray(offsets, dtype=float).reshape(-1)
        self.speed_index = int(speed_index)
        self.position_index = int(position_index)
        self.position_scale = float(position_scale)
        self.params = {"x": self.x.tolist(), "kappa": self.kappa.tolist(),
                       "cant": self.cant.tolist(), "gravity": self.gravity,
                       "contact_half_spacing": self.b0, "offsets": self.offsets.tolist(),
                       "speed_index": self.speed_index,
                       "position_index": self.position_index,
                       "position_scale": self.position_scale}

    @classmethod
    def for_env(cls, cfg, labels, offsets) -> QuasiStaticLateral | None:
        """The model of an env's configuration ``cfg`` for sensors at ``offsets`` from the
        front axle [m]; None on straight track (nothing to subtract)."""
        sc = cfg.scenario
        alignment = sc.track_alignment
        if alignment is None or alignment.is_straight:
            return None
        labels = tuple(labels)
        for label in ("speed", POSITION_LABEL):
            if label not in labels:
                raise ValueError(f"a curve-aware controller needs the observation entry "
                                 f"{label!r}")
        veh = sc.vehicle
        return cls(alignment.x, alignment.kappa, alignment.cant, veh.gravity,
                   veh.contact_half_spacing, offsets, labels.index("speed"),
                   labels.index(POSITION_LABEL), sc.bridge.n_spans * sc.bridge.span_length)

    def stations(self, obs: np.ndarray) -> np.ndarray:
        """The sensors' stations (n, k) [m] for observations (n, m)."""
        front = obs[:, self.position_index] * self.position_scale
        return front[:, None] + self.offsets[None, :]

    def curvature(self, obs: np.ndarray) -> np.ndarray:
        """The track's curvature (n, k) [1/m] at the sensors for observations (n, m)."""
        return np.interp(self.stations(obs), self.x, self.kappa)

    def acceleration(self, obs: np.ndarray) -> np.ndarray:
        """``a_nc`` (n, k) [m/s^2] at the sensors for observations (n, m)."""
        x = self.stations(obs)
        speed = obs[:, self.speed_index] * SPEED
        kappa = np.interp(x, self.x, self.kappa)
        cant = np.interp(x, self.x, self.cant)
        return speed[:, None] ** 2 * kappa - self.gravity * cant / (2.0 * self.b0)


def car_offsets(vehicle, n_cars: int, along) -> np.ndarray:
    """Stations of the points ``along`` [m] from each car's centre (positive forward) from
    the train's front axle [m], (n_cars, len(along)): the car centres lie one car length
    apart behind the front axle's car centre."""
    front = float(vehicle.axle_offsets()[0])
    centre = -front - float(vehicle.length) * np.arange(n_cars)
    return centre[:, None] + np.asarray(along, dtype=float)[None, :]


def body_sensor_offsets(vehicle, n_cars: int) -> np.ndarray:
    """Stations of the car-body accelerometers above the front and rear bogie of each car
    from the train's front axle [m], (n_cars, 2)."""
    return car_offsets(vehicle, n_cars, vehicle.bogie_offsets())
