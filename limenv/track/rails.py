"""Rail deviations and the wheelset table the coupled solver consumes."""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np

from limenv.validation import integer, positive


class RailDeviations(NamedTuple):
    """Deviations of the two rails from their design position [m] (or d/dx, d2/dx2).

    z up, y to the left of the running direction; 'left'/'right' as seen facing
    the running direction (+x).
    """

    z_left: np.ndarray
    z_right: np.ndarray
    y_left: np.ndarray
    y_right: np.ndarray


class Irregularity(Protocol):
    """Common interface of a spectral sample and a measured profile."""

    def rails(self, x, deriv: int = 0) -> RailDeviations:
        """Rail deviations (or their ``deriv``-th x-derivative) at ``x`` [m]."""
        ...

    def wheelset_table(self, x0: float, dx: float, n: int, half_spacing: float) -> np.ndarray:
        """(n, 3, 3) table at x0 + i dx; see ``wheelset_table_from_centre``."""
        ...

    def check_coverage(self, x_start: float, x_end: float) -> None:
        """Raise ValueError unless [x_start, x_end] is described without repetition."""
        ...


def check_deriv(deriv: int) -> int:
    return integer("deriv", deriv, 0, 2)


def check_grid(x0: float, dx: float, n: int, half_spacing: float) -> np.ndarray:
    """Validated grid x0 + i dx, i = 0..n-1 [m]."""
    positive("dx", dx)
    integer("n", n, 1)
    positive("half_spacing", half_spacing)
    if not np.isfinite(x0):
        raise ValueError(f"x0 must be finite, got {x0!r}")
    return float(x0) + float(dx) * np.arange(int(n))


def wheelset_table_from_centre(alignment: np.ndarray, cross_level: np.ndarray,
                               vertical: np.ndarray, half_spacing: float) -> np.ndarray:
    """Assemble the (n, 3, 3) wheelset table from centre-line quantities.

    Each argument has shape (3, n): value, d/dx, d2/dx2 of the alignment
    y_a = (y_left + y_right)/2, the cross-level Delta = z_left - z_right and the vertical
    profile z_v = (z_left + z_right)/2 [m]. Table axis 1 is the component
    (0 lateral y_a [m], 1 roll Delta/(2 half_spacing) [rad], 2 vertical z_v [m]),
    axis 2 the derivative order; roll follows from "a point at lateral offset y moves
    vertically by +y*roll" with the contact points at y = +-half_spacing.
    """
    table = np.empty((alignment.shape[1], 3, 3))
    table[:, 0, :] = alignment.T
    table[:, 1, :] = cross_level.T / (2.0 * half_spacing)
    table[:, 2, :] = vertical.T
    return table
