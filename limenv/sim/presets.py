"""Named scenarios: the defaults each entry point starts from, by name.

Every entry point runs one of these, and says which (``--json``, the history metadata, the
environment's ``preset`` and card); the given fields then replace the preset's:

- ``paper_literal`` (``PAPER_LITERAL``, ``Scenario()``): the paper's model as written, the
  rigid wheel-rail contact of its Eq. 12 and no actuator lag. The default of
  ``limenv simulate``, the sweeps and ``Simulator``.
- ``paper_case`` (``PAPER_CASE``): the reproduction of the paper's Tables 2 and 3 (README
  "The paper's case"): the default spectrum over 0.1-80 m with Sato's short waves on the
  elastic (Hertz) contact, chosen over ten seeds as the closest to the paper's tables; run
  through the environment, so its actuators are lagged as the environment's. ``limenv
  paper``.
- ``training_task`` (``TRAINING_TASK``): the environment's passage: the paper's train and
  bridge on the creep contact (its reward and costs use Q/P and dP/P, which the creep
  contact takes from the wheels' own forces and bounds), actuators lagged by
  ``ACTUATOR_TAU``. The default of ``gym.make("LimBridge-v0")``.
- ``paper_case_curved`` (``PAPER_CASE_CURVED``): the paper case's track and train on the
  paper's three spans laid on a left-hand curve of ``CURVED_RADIUS`` = 300 m with 40 m
  clothoid transitions either side, canted for the design speed ``CURVED_DESIGN_SPEED_KMH``
  = 55 km/h (equilibrium cant ``2 b0 V^2 / (g R)`` = 118.4 mm, within the metros' 120 mm;
  at the paper's 70 km/h that leaves 73 mm cant deficiency), on the creep contact, whose
  wheelsets take their offset, angle of attack and flange contact on the curve
  (docs/CURVES.md).
"""

from __future__ import annotations

from limenv.sim.config import Scenario

ACTUATOR_TAU = 0.01  # first-order lag of the environment's actuators [s]

PAPER_LITERAL = Scenario()
PAPER_CASE = Scenario(actuator_tau=ACTUATOR_TAU, contact="hertz", band=(0.1, 80.0),
                      short_wave="sato")
TRAINING_TASK = Scenario(actuator_tau=ACTUATOR_TAU, contact="creep")
CURVED_RADIUS = 300.0  # [m]
CURVED_DESIGN_SPEED_KMH = 55.0  # the speed the curve's cant balances [km/h]
_B0 = PAPER_CASE.creep.half_spacing
CURVED_CANT_MM = round(1e3 * 2 * _B0 * (CURVED_DESIGN_SPEED_KMH / 3.6) ** 2
                       / (PAPER_CASE.vehicle.gravity * CURVED_RADIUS), 1)
PAPER_CASE_CURVED = Scenario(actuator_tau=ACTUATOR_TAU, contact="creep", band=(0.1, 80.0),
                             short_wave="sato", curve_radius=CURVED_RADIUS,
                             cant=CURVED_CANT_MM, transition=40.0)

PRESETS: dict[str, Scenario] = {"paper_literal": PAPER_LITERAL, "paper_case": PAPER_CASE,
                                "training_task": TRAINING_TASK,
                                "paper_case_curved": PAPER_CASE_CURVED}
PRESET_NAMES = tuple(PRESETS)
DEFAULT_PRESET = "paper_literal"  # Scenario()'s own defaults


def check_preset(name: str, value) -> str:
    """A preset name of ``PRESETS``; ValueError (TypeError for a non-string) naming the
    parameter ``name`` and the accepted names."""
    from limenv import validation as v

    if not isinstance(value, str):
        raise v.ArgumentTypeError(f"{name} must be a preset name, one of "
                                  f"{', '.join(PRESET_NAMES)}; got {value!r}")
    return str(v.one_of(name, value, PRESET_NAMES))


def preset_scenario(preset: str = DEFAULT_PRESET, **fields) -> Scenario:
    """The scenario of preset ``preset`` with the given fields replaced (checked by the
    scenario; ``n_modes`` goes to the bridge)."""
    from limenv.sim.passage import scenario_from

    return scenario_from(PRESETS[check_preset("preset", preset)], **fields)


def preset_of(scenario: Scenario) -> str | None:
    """The name of the preset ``scenario`` equals in every field, None if none."""
    return next((name for name, s in PRESETS.items() if s == scenario), None)
