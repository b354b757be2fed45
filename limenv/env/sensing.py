"""Sensor noise and sensor delay of the observation.

Noise is white and Gaussian, per channel of ``observation="sensors"``, with the RMS of a
sensor of noise density ``d`` read through an anti-aliasing filter of noise bandwidth
``B`` (``sensor_bandwidth``, default the Nyquist frequency ``1 / (2 ctrl_dt)``, 50 Hz at
the default 10 ms step): ``sigma = d sqrt(B)`` in the channel's unit, times the channel's
observation scale. The noisy reading is clipped to the observation bound like any entry.
Channels and the density that applies:

- accelerations (car body above each bogie, bogie vertical and lateral):
  ``acc_noise_density`` [m/s^2/sqrt(Hz)];
- car-body roll and pitch rates: ``rate_noise_density`` [rad/s/sqrt(Hz)];
- secondary strokes and magnetic gaps: ``displacement_noise_density`` [m/sqrt(Hz)];
- actuator forces, current factors, speed and position: none (the controller's own
  commands and the train's odometry).

``DATASHEET_NOISE`` holds densities of sensors that fit these places (typical figures of
the manufacturers' data sheets; no network is needed):

- Analog Devices ADXL354/ADXL355 data sheet (Rev. D): ADXL355 noise density 22.5
  ug/sqrt(Hz) in the +-2 g range and 25 ug/sqrt(Hz) in the +-8 g range (a DC-coupled MEMS
  accelerometer, as ride-comfort measurements need down to 0.5 Hz). One figure serves
  every acceleration channel, the +-8 g range's, which the bogie accelerometers need:
  25e-6 x 9.80665 = 2.45e-4 m/s^2/sqrt(Hz), 1.73e-3 m/s^2 RMS in 50 Hz (the car body
  alone, at +-2 g, would be 10 % quieter);
- Analog Devices ADXRS290 data sheet (a pitch and roll rate gyroscope): rate noise
  density 0.004 deg/s/sqrt(Hz) = 6.98e-5 rad/s/sqrt(Hz), 4.9e-4 rad/s RMS in 50 Hz;
- Micro-Epsilon optoNCDT 1420 data sheet, ILD1420-25 (laser triangulation, 25 mm range,
  for the 10 mm gap and the stroke): the data sheet gives a repeatability (1 um for this
  model), not a noise density, and that figure has not been confirmed against the
  current revision. The density is derived from it: the repeatability read as white
  noise over the 1 kHz Nyquist band of a 2 kHz measuring rate, 1e-6 / sqrt(1000) =
  3.16e-8 m/sqrt(Hz), 0.22 um RMS in 50 Hz. An estimate of the order of magnitude; a
  gap sensor of a real vehicle (inductive or capacitive, behind the motor) is likely
  noisier, so ``displacement_noise_density`` is the figure to vary in a study.

``gym.make("LimBridge-v0", **DATASHEET_NOISE)`` gives that sensor set. The delay
(``sensor_delay = k`` control steps) returns at step ``t`` the reading taken at step
``t - k``; the first ``k`` steps of an episode return the reading taken at its reset. Every
channel of the base observation is delayed (one acquisition chain); the track preview
(``limenv.env.preview``) is not: it is read from the recorded track geometry.
"""

from __future__ import annotations

import math
import re

import numpy as np

from limenv.env.observation import OBS_BOUND

G = 9.80665  # standard gravity [m/s^2] (data sheets give accelerations in g)
DATASHEET_NOISE = {
    "acc_noise_density": 25e-6 * G,  # ADXL355 [m/s^2/sqrt(Hz)]
    "rate_noise_density": math.radians(0.004),  # ADXRS290 [rad/s/sqrt(Hz)]
    "displacement_noise_density": 1e-6 / math.sqrt(1000.0),  # ILD1420-25 [m/sqrt(Hz)]
}
# which density applies to an observation entry, by its label
CHANNEL_KINDS = (
    ("acc_noise_density", re.compile(r" acc( front| rear)?$")),
    ("rate_noise_density", re.compile(r" (roll|pitch) rate$")),
    ("displacement_noise_density", re.compile(r" (stroke \d+|motor \d+ gap)$")),
)


def channel_density(label: str) -> str | None:
    """The noise density field that applies to the entry ``label`` (None: no sensor)."""
    for name, pattern in CHANNEL_KINDS:
        if pattern.search(label):
            return name
    return None


def noise_rms(cfg, label: str) -> float:
    """RMS of the noise of entry ``label`` per control step, in the channel's SI unit."""
    name = channel_density(label)
    if name is None:
        return 0.0
    bandwidth = 0.5 / cfg.ctrl_dt if cfg.sensor_bandwidth is None else cfg.sensor_bandwidth
    return getattr(cfg, name) * math.sqrt(bandwidth)


class SensorChain:
    """Noise and delay of the base observation (``labels`` and ``scale`` of
    ``limenv.env.observation.ObservationMap``). The delay line is the caller's:
    ``buffer`` (B, delay + 1, len(labels)) float32 and ``head`` (1,) int64, the fields
    ``readings`` and ``reading_head`` of the batch's ``EpisodeState``."""

    def __init__(self, cfg, labels: tuple[str, ...], scale: np.ndarray):
        sigma = np.array([noise_rms(cfg, label) for label in labels]) * np.abs(scale)
        self.noisy = np.flatnonzero(sigma > 0.0)
        self.sigma = sigma[self.noisy]  # in observation units
        self.delay = int(cfg.sensor_delay)

    @property
    def active(self) -> bool:
        return self.noisy.size > 0 or self.delay > 0

    def measure(self, row: np.ndarray, rng: np.random.Generator) -> None:
        """Add the sensor noise to ``row`` (float32) in place, drawn from ``rng``."""
        if self.noisy.size:
            x = row[self.noisy] + self.sigma * rng.standard_normal(self.noisy.size)
            np.minimum(x, OBS_BOUND, out=x)
            row[self.noisy] = np.maximum(x, -OBS_BOUND, out=x)

    def reset(self, b: int, row: np.ndarray, rng: np.random.Generator,
              buffer: np.ndarray) -> np.ndarray:
        """The reading of passage ``b`` at its reset (``row`` the true observation, kept):
        it fills the delay line ``buffer``."""
        reading = row.copy()
        self.measure(reading, rng)
        buffer[b] = reading
        return reading

    def step(self, obs: np.ndarray, stepped: np.ndarray, rngs, buffer: np.ndarray,
             head: np.ndarray) -> np.ndarray:
        """Readings after a step: ``obs`` (B, n) the true observations, of which the rows
        ``stepped`` took the step (the others are reset next); noise of row ``b`` from
        ``rngs[b]``; the delay line ``buffer`` moves on (``head``). Returns the delayed
        readings, a new array."""
        readings = obs.copy()
        if self.noisy.size:
            for b in (range(len(rngs)) if stepped.all() else np.flatnonzero(stepped)):
                self.measure(readings[b], rngs[b])
        if self.delay == 0:
            return readings
        h = (int(head[0]) + 1) % (self.delay + 1)
        head[0] = h
        buffer[:, h] = readings
        return buffer[:, (h + 1) % (self.delay + 1)].copy()
