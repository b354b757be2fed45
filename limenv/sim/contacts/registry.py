"""The wheel-rail contact models by name: the one list that the scenario's check, the CLI
choices, the environment's keywords, the sweeps, the solver and the test twins read."""

from __future__ import annotations

from limenv import validation as v
from limenv.sim.contacts import creep, hertz, linear, rigid
from limenv.sim.contacts.base import ContactModel

CONTACTS: dict[str, ContactModel] = {m.name: m for m in (
    rigid.MODEL,
    hertz.MODEL,
    creep.MODEL,
    linear.MODEL,
)}
CONTACT_MODES = tuple(CONTACTS)


def check_contact(name: str, value) -> str:
    """A registered contact's name, or an error naming the parameter and the choices."""
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a str, one of {CONTACT_MODES}, got "
                        f"{type(value).__name__}")
    return str(v.one_of(name, value, CONTACT_MODES))


def contact_model(name: str) -> ContactModel:
    """The registered model called ``name`` (ValueError naming the choices otherwise)."""
    try:
        return CONTACTS[name]
    except (KeyError, TypeError):
        raise ValueError(f"contact must be one of {CONTACT_MODES}, got {name!r}") from None
