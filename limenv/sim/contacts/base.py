"""What a wheel-rail contact model tells the solver: ``ContactModel``, one per module."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class ContactModel:
    """A wheel-rail contact: how its car is built, its compiled parameters and its roles.

    name, summary: the ``Scenario.contact`` value and one line for help texts.
    car_args(scenario): the hashable arguments of ``build_car`` (the car is cached on them).
    build_car(*args): the car model (``limenv.vehicle.car.CarModel``) on this contact.
    Shared, Passage, State, Scratch: the named tuple classes of ``limenv.sim.contacts.roles``.
    shared(car): the ``Shared`` tuple of a batch (from its first car).
    condense(car, Khat_inv, Q, speed): a passage's ``Passage`` fields (dict of arrays) from
    its car and the condensation constants (``Khat_inv`` the inverse of the effective car
    stiffness, ``Q = K_wu + a1 C_wu``).
    state(B, n_cars, passage), scratch(B, n_cars, passage): zeroed arrays of a batch.
    wheel_contacts(passage): wheelsets per car with a contact force of their own (0 when
    the wheelsets follow the track), the ``contact_wheelset`` axis of the outputs.
    """

    name: str
    summary: str
    car_args: Callable[[Any], tuple]
    build_car: Callable[..., Any]
    Shared: type
    Passage: type
    State: type
    Scratch: type
    shared: Callable[[Any], tuple]
    condense: Callable[..., dict]
    state: Callable[..., tuple]
    scratch: Callable[..., tuple]
    wheel_contacts: Callable[[Any], int]

    def stack(self, per_passage: list[dict]) -> tuple:
        """The batch's ``Passage`` tuple from the passages' ``condense`` dicts."""
        return self.Passage(**{k: np.ascontiguousarray(np.stack([p[k] for p in per_passage]))
                               for k in self.Passage._fields})


def no_arrays(cls: type) -> Callable[..., tuple]:
    """A ``state``/``scratch`` builder for a tuple class without fields."""
    return lambda B, n_cars, passage: cls()


def wheelset_blocks(KB: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """(n_ws, 2, 2) compliances ``n_i Khat_inv n_j`` of each wheelset's own pair of rows."""
    n_ws = rows.shape[0] // 2
    return (KB @ rows.T).reshape(n_ws, 2, n_ws, 2)[np.arange(n_ws), :, np.arange(n_ws), :]
