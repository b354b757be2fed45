"""The Gymnasium environment ``LimBridge-v0`` (single and natively vectorized).

``import limenv`` registers it: ``gym.make("LimBridge-v0")``, ``gym.make_vec(...)``;
``gym.make("limenv:LimBridge-v0")`` works without the import. ``limenv.env.sb3``
adapts the vector environment to stable-baselines3.
"""

from limenv.env.config import CONTROL_MODES, OBSERVATION_MODES, EnvConfig
from limenv.env.core import LimBridgeEnv
from limenv.env.reward import COSTS, SIGNALS, TERMS
from limenv.env.vector import LimBridgeVectorEnv

__all__ = ["CONTROL_MODES", "COSTS", "OBSERVATION_MODES", "SIGNALS", "TERMS", "EnvConfig",
           "LimBridgeEnv", "LimBridgeVectorEnv"]
