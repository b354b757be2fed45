"""Array input checks for the index functions (scalars go through limenv.validation)."""

from __future__ import annotations

import numpy as np


def finite_array(name: str, value) -> np.ndarray:
    """``value`` as a non-empty float64 array with only finite entries."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of real numbers, got {value!r}") from None
    if arr.size == 0:
        raise ValueError(f"{name} must not be empty")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain only finite values")
    return arr


def time_history(name: str, value) -> np.ndarray:
    """A signal sampled along its last axis (shape (..., n_samples), n_samples >= 2)."""
    arr = finite_array(name, value)
    if arr.ndim == 0 or arr.shape[-1] < 2:
        raise ValueError(f"{name} must have at least 2 samples along its last axis, "
                         f"got shape {arr.shape}")
    return arr


def positive_array(name: str, value) -> np.ndarray:
    """Finite array with every entry > 0."""
    arr = finite_array(name, value)
    if np.any(arr <= 0.0):
        raise ValueError(f"{name} must be > 0 everywhere, got min {arr.min()!r}")
    return arr


def broadcast(**arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """Broadcast named arrays together; a shape mismatch names the parameters."""
    try:
        return tuple(np.broadcast_arrays(*arrays.values()))
    except ValueError:
        shapes = ", ".join(f"{k} {v.shape}" for k, v in arrays.items())
        raise ValueError(f"shapes do not broadcast: {shapes}") from None
