"""Coupled train-bridge solver: compiled Newmark step, simulators and results."""

from limenv.sim.config import DEFAULT_SPECTRUM, Scenario
from limenv.sim.handle import SolverHandle
from limenv.sim.outputs import OutputSchema
from limenv.sim.results import SIGNAL_DOC, PassageConstants, Results, StepView
from limenv.sim.simulator import STATUS_TEXT, BatchSimulator, SimulationError, Simulator

__all__ = ["DEFAULT_SPECTRUM", "SIGNAL_DOC", "STATUS_TEXT", "BatchSimulator", "OutputSchema",
           "PassageConstants", "Results", "Scenario", "SimulationError", "Simulator",
           "SolverHandle", "StepView"]
