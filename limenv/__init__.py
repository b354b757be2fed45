"""limenv: coupled LIM metro train / elevated bridge simulator."""

from gymnasium.envs.registration import register, registry

from limenv.numba_compat import check_numba_version

check_numba_version()  # the solver relies on numba internals: fail at once on an untested numba

from limenv import kernel_cache  # noqa: E402, F401  (before any kernel: cache stamps, see module)

ENV_ID = "LimBridge-v0"

# No registered step limit: the environment ends every episode itself when the passage is
# over, and the passage's length depends on the speed (see the env card, "Episode end").
if ENV_ID not in registry:
    register(id=ENV_ID, entry_point="limenv.env:LimBridgeEnv",
             vector_entry_point="limenv.env:LimBridgeVectorEnv")
