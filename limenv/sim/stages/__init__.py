"""The stages of one coupled train-bridge step, in the order ``limenv.sim.kernel`` runs them.

=====================  ===============================  ======================================
stage                  module                           paper
=====================  ===============================  ======================================
``newmark_history``    ``newmark``                      Newmark scheme of Eq. 13; Eq. 11
``actuator_lag``       ``car``                          (active suspension, beyond the paper)
``track_input``        ``track``                        Eqs. 10, 12
``car_rhs``            ``car``                          Eqs. 4-5, 8
``curve_input``        ``curve`` (on curves only)       (beyond the paper)
contact input          the contact's role               (beyond the paper)
``assemble_modal``     ``modal``                        Eq. 13 condensed (Eqs. 15-17)
fixed point:           (the driver's loop)              Eqs. 1-3, 9, 18
  ``apply_lim_forces`` ``car``                          Eq. 9
  contact apply        the contact's role               (beyond the paper)
  ``modal_load``       ``modal``                        Eqs. 15-18
  ``modal_solve``      ``modal``
  ``car_response``     ``car``                          Eq. 12
  ``lim_forces``       ``lim``                          Eqs. 1-3, 9
  ``plate_clearance``  ``lim``                          the gap over the plate's shape
  contact update       the contact's role               (beyond the paper)
``newmark_update``     ``newmark``                      Newmark scheme of Eq. 13
``window_park``        ``modal``                        (viaducts, limenv.bridge.viaduct)
``deck_outputs``       ``outputs``                      Eq. 10
``window_outputs``     ``modal``                        (viaducts)
``car_outputs``        ``outputs``
``curve_outputs``      ``curve`` (on curves only)
``interface_forces``   ``outputs``                      Eq. 8
contact outputs        the contact's role               Eqs. 8, 17; Sec. 3.3.3
``track_plane_...``    ``outputs``                      wheel forces in the rail plane
=====================  ===============================  ======================================

Each stage is a compiled function (``inline="always"``: the driver compiles to one
function), callable on its own and checked against a plain numpy twin in
``tests/naive.py``. The driver hands them borrowed views of its arrays
(``limenv.numba_compat.borrow``), so that the inlined calls count no references. The wheel-rail
contact's four roles (``limenv.sim.contacts.roles``) are implemented by each contact model
of ``limenv.sim.contacts`` from the stages here: ``wheel_outputs`` (rigid: wheel loads from
the primary suspension), ``contact_input``, ``apply_contact_forces``, ``contact_forces`` and
``contact_wheel_outputs`` (the Hertz contact), ``apply_creep_forces``, ``creep_forces`` and
``creep_wheel_outputs`` (the creep contact's guidance).

numba's cache keys a compiled function on its own source file only; ``limenv.kernel_cache``
adds a stamp of every compiled source of the package, so editing a stage recompiles the step.
"""

from limenv.sim.stages.car import actuator_lag, apply_lim_forces, car_response, car_rhs
from limenv.sim.stages.contact import apply_contact_forces, contact_forces, contact_input
from limenv.sim.stages.creep import apply_creep_forces, creep_forces, creep_wheel_outputs
from limenv.sim.stages.curve import curve_input, curve_outputs
from limenv.sim.stages.lim import lim_forces, plate_clearance
from limenv.sim.stages.modal import (
    assemble_modal,
    modal_load,
    modal_solve,
    modal_solve_from,
    window_fits,
    window_outputs,
    window_park,
    window_range,
)
from limenv.sim.stages.newmark import newmark_history, newmark_update
from limenv.sim.stages.outputs import (
    car_outputs,
    contact_wheel_outputs,
    deck_outputs,
    interface_forces,
    track_plane_wheel_outputs,
    wheel_outputs,
)
from limenv.sim.stages.track import track_input

__all__ = ["actuator_lag", "apply_contact_forces", "apply_creep_forces", "apply_lim_forces",
           "assemble_modal", "creep_forces", "creep_wheel_outputs",
           "car_outputs", "car_response", "car_rhs", "contact_forces", "curve_input", "curve_outputs", "contact_input",
           "contact_wheel_outputs", "deck_outputs", "interface_forces", "lim_forces", "modal_load",
           "modal_solve", "newmark_history", "newmark_update", "plate_clearance", "track_input",
           "track_plane_wheel_outputs", "wheel_outputs", "modal_solve_from", "window_fits",
           "window_outputs", "window_park", "window_range"]
