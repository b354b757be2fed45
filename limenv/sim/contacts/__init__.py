"""Wheel-rail contact models of the solver, one module each, registered in ``registry``.

A contact model is a ``ContactModel`` (``base``): how its car is built, the named tuples of
its compiled parameters, state and scratch, and its implementations of the step's roles
(``roles``). Adding a contact is one new module here plus one entry in ``registry``.
"""

from limenv.sim.contacts.base import ContactModel
from limenv.sim.contacts.registry import CONTACT_MODES, CONTACTS, check_contact, contact_model

__all__ = ["CONTACTS", "CONTACT_MODES", "ContactModel", "check_contact", "contact_model"]
