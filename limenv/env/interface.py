"""What the controller senses and commands, between the agent and a ``PassageBatch``.

The actuator rate limit (``limenv.env.actuation``) shapes the actions before the step;
sensor noise and delay (``limenv.env.sensing``) and the track preview
(``limenv.env.preview``) shape the observations after it: the base observation's
readings, delayed, then the preview entries. With every feature off (the defaults) it
passes actions and observations through untouched, and the environments skip it.
"""

from __future__ import annotations

import numpy as np

from limenv.env.actuation import RateLimiter
from limenv.env.preview import TrackPreview
from limenv.env.sensing import SensorChain


class ControlInterface:
    """Rate limit, sensors and preview of the passages of ``engine`` (a ``PassageBatch``,
    whose ``episode`` holds their state: the last observation, the commands, the delay
    line)."""

    def __init__(self, cfg, engine):
        om = engine.obs_map
        self._engine = engine
        self.rate_limit = RateLimiter(cfg, engine)
        self.sensors = SensorChain(cfg, om.labels, om.scale)
        self.preview = TrackPreview(cfg, engine)
        self.labels = om.labels + self.preview.labels
        self.observes = self.sensors.active or self.preview.size > 0
        self._all = np.arange(engine.size)

    @property
    def size(self) -> int:
        """Entries of an observation."""
        return len(self.labels)

    # -- actions --------------------------------------------------------------------

    def command(self, actions: np.ndarray) -> np.ndarray:
        """The actions (B, n) to step with."""
        if not self.rate_limit.active:
            return actions
        return self.rate_limit.command(actions, self._engine.episode)

    def stepped(self) -> None:
        """The step with the last ``command`` ran."""
        if self.rate_limit.active:
            self.rate_limit.commit(self._engine.episode)

    # -- observations ---------------------------------------------------------------

    def reset(self, b: int, obs_row: np.ndarray | None,
              rng: np.random.Generator) -> np.ndarray | None:
        """Observation of passage ``b`` just reset (``obs_row`` its true base observation;
        the sensor noise of the reading from ``rng``), a new array; ``obs_row`` itself when
        the interface does not shape observations (None may be given then)."""
        ep = self._engine.episode
        self.rate_limit.reset(b, ep)
        if not self.observes:
            return obs_row
        n_base = obs_row.shape[0]
        last = ep.observation
        last[b, :n_base] = self.sensors.reset(b, obs_row, rng, ep.readings)
        if self.preview.size:
            last[b, n_base:] = self.preview.observe(ep.last_row, np.array([b]))[0]
        return last[b].copy()

    def step(self, obs: np.ndarray, stepped: np.ndarray, rngs) -> np.ndarray:
        """Observations (B, size) after a step from the true base observations ``obs``;
        the rows ``stepped`` took it (their noise from ``rngs[b]``), the others are reset
        next (``reset``) and keep their last observation until then."""
        if not self.observes:
            return obs
        ep = self._engine.episode
        last = ep.observation
        base = self.sensors.step(obs, stepped, rngs, ep.readings, ep.reading_head)
        n_base = base.shape[1]
        if stepped.all():
            last[:, :n_base] = base
            if self.preview.size:
                last[:, n_base:] = self.preview.observe(ep.last_row, self._all)
        else:
            rows = np.flatnonzero(stepped)
            last[rows, :n_base] = base[rows]
            if self.preview.size:
                last[rows, n_base:] = self.preview.observe(ep.last_row, rows)
        return last.copy()

    def current(self) -> np.ndarray:
        """The last observation of every passage, a new array."""
        return self._engine.episode.observation.copy()
