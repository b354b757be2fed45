"""LIM normal force between the motor on each bogie and the reaction plate on the deck."""

from limenv.lim.config import LAWS, LimConfig
from limenv.lim.force import (
    LimForce,
    current_factor,
    gap_variables,
    lim_force,
    lim_force_checked,
    lim_generalized_forces,
    linear_stiffness,
)

__all__ = ["LAWS", "LimConfig", "LimForce", "current_factor", "gap_variables", "lim_force",
           "lim_force_checked", "lim_generalized_forces", "linear_stiffness"]
