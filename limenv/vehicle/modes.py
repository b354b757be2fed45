"""Rigid-track natural frequencies of one car (all interface coordinates held fixed)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from limenv.vehicle.car import CarModel

_MOTION_WORDS = {"y": "lateral", "roll": "roll", "yaw": "yaw", "z": "bounce", "pitch": "pitch"}


@dataclass(frozen=True)
class RigidTrackModes:
    frequencies_hz: np.ndarray  # (n_free,) ascending
    shapes: np.ndarray  # (n_free, n_free) columns, mass-normalized
    labels: tuple[str, ...]


def _label(shape: np.ndarray, M: np.ndarray, dof_names: tuple[str, ...]) -> str:
    """Name a mode by the DOF that hold most of its kinetic energy."""
    energy = shape**2 * np.diag(M)
    share = energy / energy.sum()
    order = np.argsort(share)[::-1]
    words = []
    for i in order[:2]:
        body, _, motion = dof_names[i].rpartition(" ")
        words.append((body, _MOTION_WORDS.get(motion, motion), i))
    b0, m0, i0 = words[0]
    if len(words) == 1 or share[words[1][2]] < 0.25:
        return f"{b0} {m0}"
    b1, m1, i1 = words[1]
    if m0 == m1 and b0.endswith("bogie") and b1.endswith("bogie"):
        phase = "in phase" if shape[i0] * shape[i1] > 0.0 else "anti-phase"
        return f"bogies {m0} ({phase})"
    if b0 == b1:
        return f"{b0} {m0} + {m1}"
    return f"{b0} {m0} + {b1} {m1}"


def rigid_track_modes(model: CarModel) -> RigidTrackModes:
    """Generalized eigenproblem K phi = omega^2 M phi of the free DOF (wheelsets, plates fixed)."""
    lam, shapes = scipy.linalg.eigh(model.K, model.M)
    if lam[0] <= 0.0:
        raise ValueError(f"K must be positive definite for a modal analysis; lowest eigenvalue {lam[0]!r}")
    freqs = np.sqrt(lam) / (2.0 * np.pi)
    labels = tuple(_label(shapes[:, k], model.M, model.dof_names) for k in range(len(lam)))
    return RigidTrackModes(frequencies_hz=freqs, shapes=shapes, labels=labels)
