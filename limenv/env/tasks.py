"""Named tasks of LimBridge-v0: ``gym.make("LimBridge-v0", task=NAME, **kwargs)``.

A task is a set of keyword arguments of the environment (the scenario and what the
controller senses and commands) and the benchmark's protocol on it: which passages tune a
controller and which ones evaluate it (held out). The task's keywords come first; every
keyword given beside ``task`` replaces the task's own (``task="service", speed_kmh=70.0``
is the service task at 70 km/h).

- ``"nominal"``: the control benchmark's training scenario of the first round (one car,
  eight bridge modes, 50-90 km/h and the loads AW0, AW2 drawn per episode), perfect
  sensors and actuators: ``gym.make(..., task="nominal")`` is
  ``gym.make(..., n_cars=1, n_modes=8, speed_kmh=(50.0, 90.0), load=("AW0", "AW2"))``
  bit for bit.
- ``"service"``: the nominal passage closer to a vehicle in service: the data-sheet sensor
  noise of ``limenv.env.sensing.DATASHEET_NOISE`` (ADXL355, ADXRS290, ILD1420), the
  observation one control step old (``sensor_delay=1``), actuator rate limits (each
  command may go from zero to its limit in ``RATE_RISE_TIME`` = 20 ms, two actuator lags:
  ``force_rate_limit`` 500 kN/s on the 10 kN vertical limit, ``current_rate_limit`` 10
  1/s on the current factor's 0.2; each only where the control mode has that actuator),
  the vehicle drawn per episode (car-body payload anywhere from tare AW0 to crush AW2,
  suspension stiffness and damping within +-15 %), speeds 40-100 km/h.
- ``"curve"``: the service task on the paper's three spans laid on the 300 m curve of
  ``limenv.sim.presets.PAPER_CASE_CURVED`` (40 m clothoids either side, 118.4 mm cant, the
  equilibrium of 55 km/h), speeds 40-75 km/h: from 56 mm cant excess at 40 km/h to 102 mm
  deficiency at 75 km/h (within the metros' 110 mm), so the wheelsets run on the flange
  and Q/P reaches half its limit: the safety terms of the reward are live.

Adding a task is one entry of ``TASKS``. ``PENDING`` names the tasks that need a part of
the model this version does not have yet; asking for one is a ``ValueError`` that says
what it needs.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from limenv.env.sensing import DATASHEET_NOISE
from limenv.sim.presets import CURVED_CANT_MM, CURVED_RADIUS, PAPER_CASE_CURVED

RATE_RISE_TIME = 0.02  # [s] zero to the limit of a rate-limited command (service task)
DEFAULT_MAX_VERTICAL_FORCE = 10.0e3  # EnvConfig's default [N]
DEFAULT_CURRENT_DELTA = 0.2  # EnvConfig's default [-]


@dataclass(frozen=True)
class Task:
    """A named task: the environment's keywords and the benchmark protocol on it.

    ``keywords`` hold every keyword but the rate limits, which apply only to the
    actuators of the control mode (``keywords_for``). The protocol: ``eval_*`` the
    held-out passages (every seed x speed x load), ``tune_*`` the passages a controller's
    settings are chosen on (disjoint seeds).
    """

    name: str
    summary: str
    keywords: dict = field(default_factory=dict)
    force_rate_limit: float | None = None  # [N/s] with suspension actuators
    current_rate_limit: float | None = None  # [1/s] with motor currents
    eval_seeds: tuple[int, ...] = (20000, 20001, 20002)
    eval_speeds: tuple[float, ...] = (50.0, 60.0, 70.0, 80.0, 90.0)
    eval_loads: tuple[str, ...] = ("AW2", "AW0")
    tune_seeds: tuple[int, ...] = (30000, 30001)
    tune_speeds: tuple[float, ...] = (60.0, 80.0)
    tune_loads: tuple[str, ...] = ("AW2", "AW0")

    def keywords_for(self, control: str = "suspension") -> dict:
        """The task's keyword arguments for the control mode ``control``."""
        out = dict(self.keywords)
        if self.force_rate_limit is not None and control in ("suspension", "both"):
            out["force_rate_limit"] = self.force_rate_limit
        if self.current_rate_limit is not None and control in ("motor", "both"):
            out["current_rate_limit"] = self.current_rate_limit
        return out

    @property
    def n_eval_passages(self) -> int:
        return len(self.eval_seeds) * len(self.eval_speeds) * len(self.eval_loads)


NOMINAL_KEYWORDS = {"n_cars": 1, "n_modes": 8, "speed_kmh": (50.0, 90.0),
                    "load": ("AW0", "AW2")}
# the spread a controller meets in service whatever its hardware: the data-sheet sensor
# noise and the vehicle drawn per episode (payload from tare to crush, suspension +-15 %);
# the benchmark's admissibility rule tests every controller on a task's passages with it
ROBUSTNESS = {**DATASHEET_NOISE, "load": "AW2", "payload_range": (0.0, 1.0),
              "stiffness_tolerance": 0.15, "damping_tolerance": 0.15}

SERVICE_KEYWORDS = {**NOMINAL_KEYWORDS, "speed_kmh": (40.0, 100.0), **ROBUSTNESS,
                    "sensor_delay": 1}
CURVE_KEYWORDS = {**SERVICE_KEYWORDS, "speed_kmh": (40.0, 75.0), "curve_radius": CURVED_RADIUS,
                  "cant": CURVED_CANT_MM, "transition": PAPER_CASE_CURVED.transition}
SERVICE_RATES = {"force_rate_limit": DEFAULT_MAX_VERTICAL_FORCE / RATE_RISE_TIME,
                 "current_rate_limit": DEFAULT_CURRENT_DELTA / RATE_RISE_TIME}

TASKS = {
    "nominal": Task(
        "nominal", "the training scenario: 1 car, 8 modes, 50-90 km/h, AW0/AW2, perfect "
        "sensors and actuators", dict(NOMINAL_KEYWORDS)),
    "service": Task(
        "service", "nominal closer to service: data-sheet sensor noise, 1 step of sensor "
        "delay, actuator rate limits, payload and +-15 % suspension drawn, 40-100 km/h",
        dict(SERVICE_KEYWORDS), **SERVICE_RATES,
        eval_seeds=(20000, 20001, 20002, 20003, 20004),
        eval_speeds=tuple(float(s) for s in range(40, 101, 5)),
        eval_loads=("AW2",),  # the payload is drawn between AW0 and AW2
        tune_speeds=(40.0, 70.0, 100.0), tune_loads=("AW2",)),
    "curve": Task(
        "curve", "service on the paper's spans on a 300 m curve (118.4 mm cant, 40 m "
        "transitions), 40-75 km/h: up to 102 mm cant deficiency, Q/P live",
        dict(CURVE_KEYWORDS), **SERVICE_RATES,
        eval_seeds=tuple(range(20000, 20008)),
        eval_speeds=tuple(float(s) for s in range(40, 76, 5)),
        eval_loads=("AW2",), tune_speeds=(40.0, 55.0, 70.0), tune_loads=("AW2",)),
}
# tasks that need a part of the model this version lacks: name -> what it needs
PENDING: dict[str, str] = {}


def get_task(name) -> Task:
    """The task ``name``; a ``ValueError`` naming the known ones otherwise."""
    if isinstance(name, str) and name in TASKS:
        return TASKS[name]
    if isinstance(name, str) and name in PENDING:
        raise ValueError(f"task={name!r} needs {PENDING[name]}; known tasks: "
                         f"{', '.join(map(repr, TASKS))}")
    raise ValueError(f"task must be one of {', '.join(map(repr, TASKS))}, got {name!r}")


def apply_task(kwargs: dict) -> dict:
    """The keyword arguments ``kwargs`` with ``task`` replaced by the task's keywords
    (for the control mode given, else 'suspension'); the given keywords win."""
    if "task" not in kwargs:
        return kwargs
    given = {k: v for k, v in kwargs.items() if k != "task"}
    task = get_task(kwargs["task"])
    return {**task.keywords_for(given.get("control", "suspension")), **given}
