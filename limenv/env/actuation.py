"""Actuator rate limit: how fast a command may change, beside the actuators' lag.

An electro-hydraulic or electromechanical actuator, and the motor's traction inverter,
slew at a finite rate. ``force_rate_limit`` [N/s] bounds the change of each suspension
force command, ``current_rate_limit`` [1/s] that of each current factor ``I/I0``, from one
control step to the next: the command applied is the action (clipped to [-1, 1]) moved
towards from the previous command by at most ``rate ctrl_dt`` in physical units, that is
``force_rate_limit ctrl_dt / force limit`` or ``current_rate_limit ctrl_dt /
current_delta`` in action units. The previous command is 0 (passive) at a reset. The
applied command then goes through the actuator lag ``actuator_tau`` as before, and the
effort term is taken of it. An entry the rate limit holds back is not counted in
``info["action_clipped"]`` (which counts the entries clipped to [-1, 1] that reach the
actuator at the bound); ``info["action_rate_limited"]`` (only with a rate limit set) is
True when the limit held at least one entry of the step's command back, that is when the
applied command differs from the action clipped to [-1, 1].
"""

from __future__ import annotations

import numpy as np


class RateLimiter:
    """Rate limit of the commands of a ``PassageBatch``'s passages (the previous and the
    pending command and the flags are the batch's ``EpisodeState`` fields ``command``,
    ``pending``, ``rate_limited``)."""

    def __init__(self, cfg, engine):
        step = np.full(engine.n_action, np.inf)
        if cfg.force_rate_limit is not None:
            step[:engine.n_susp] = (cfg.force_rate_limit * cfg.ctrl_dt
                                    / engine.act_limits[:engine.n_susp])
        if cfg.current_rate_limit is not None:
            step[engine.n_susp:] = cfg.current_rate_limit * cfg.ctrl_dt / cfg.current_delta
        self.max_change = step  # largest change of a command per control step [-]
        self.active = bool(np.isfinite(step).any())

    def command(self, actions: np.ndarray, episode) -> np.ndarray:
        """The actions (B, n) to hand to the step: where the rate limit holds an entry
        back, the limited command; elsewhere the action itself (the step clips it and
        counts it as clipped, and refuses a NaN or infinite one). ``episode``: the
        batch's ``EpisodeState``."""
        if not np.isfinite(actions).all():
            return actions  # refused by the step, before anything changes
        bounded = np.clip(actions, -1.0, 1.0)
        last = episode.command
        held = np.clip(bounded, last - self.max_change, last + self.max_change)
        episode.pending[:] = held
        changed = held != bounded
        episode.rate_limited[:] = changed.any(axis=1)
        return np.where(changed, held, actions)

    def commit(self, episode) -> None:
        """The step took the commands of the last ``command`` call."""
        episode.command[:] = episode.pending

    def reset(self, b: int, episode) -> None:
        episode.command[b] = 0.0
