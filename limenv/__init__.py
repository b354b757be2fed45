"""limenv: coupled LIM metro train / elevated bridge simulator."""

from gymnasium.envs.registration import register, registry

ENV_ID = "LimBridge-v0"
# Control steps of the default passage (4 cars at 70 km/h, 60 m run-in, 20 m run-out,
# 10 ms control step); tests/test_env.py checks it against the solver.
PAPER_EPISODE_STEPS = 1224

if ENV_ID not in registry:
    register(id=ENV_ID, entry_point="limenv.env:LimBridgeEnv",
             vector_entry_point="limenv.env:LimBridgeVectorEnv",
             max_episode_steps=PAPER_EPISODE_STEPS)
