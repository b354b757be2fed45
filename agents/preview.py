"""LQ control with wheelbase preview (an env with ``wheelbase_preview=True``).

The env's wheelbase preview gives the rail irregularity under each wheelset behind the
front one, as the front wheelset met it (``limenv.env.preview``): the irregularity part
``r`` of the track coordinates ``w = G(x) q + r(x)`` that the LQG's model carries for
every wheelset (lateral ``y``, roll and vertical ``z``: the same components and signs,
scaled by ``IRR_SCALE``). ``Preview`` is the LQG of ``agents.lqr`` (the same model and
LQ gain on the car state and ``w``) that takes the previewed ``r`` of wheelsets 1-3 of
each car as a known input, as the LQR takes the bridge's motion (``agents.lqr.LQR``):
the gain acts on it with the track's gain and on its rate (differences of successive
previews) with the feedforward of the model whose track velocity is a state
(``agents.lqr.track_rate_gain``: a gain that took a moving irregularity for a still offset
would fight its motion), and the filter predicts the car with its input, so that the
filter's ``w`` keeps the rest (the bridge under every wheelset, the front wheelset's
irregularity).
"""

from __future__ import annotations

import numpy as np

from agents.controllers import _env_parts, _n_action
from agents.lqr import LQG, TRACK_RATE_CORNER_HZ, NoiseModel, track_rate_gain
from limenv.env.preview import COMPONENTS, IRR_SCALE

PREVIEWED = (1, 2, 3)  # the wheelsets of every car the wheelbase preview holds
MOTION = {"vertical": "z", "lateral": "y", "roll": "roll"}  # preview component -> w's


class Preview(LQG):
    """The LQG with the previewed irregularity as a known input (module docstring). Needs
    an env with ``wheelbase_preview=True``; ``ENV_KWARGS`` names that for an evaluation.
    State: the LQG's, then the last previewed values of each car."""

    ENV_KWARGS = {"wheelbase_preview": True}

    def __init__(self, cfg, labels, n_action: int, load: str | None = None,
                 noise: NoiseModel | None = None,
                 track_rate_corner_hz: float = TRACK_RATE_CORNER_HZ):
        if not cfg.wheelbase_preview:
            raise ValueError("Preview needs the wheelbase preview in the observation "
                             "(wheelbase_preview=True)")
        super().__init__(cfg, labels, n_action, load, noise)
        names = self.model.car.iface_names
        order = [(comp, w) for comp, _ in COMPONENTS for w in PREVIEWED]
        self.cols = np.array([names.index(f"wheelset {w} {MOTION[comp]}") for comp, w in order])
        self.preview_index = [np.array([self.labels.index(f"car {c} wheelset {w} track {comp}")
                                        for comp, w in order]) for c in range(self.n_cars)]
        nw = self.nz - self.nx
        self.E_known = np.zeros((self.nz, nw))
        self.E_known[:self.nx] = self.disc.E
        self.E_known_rate = np.zeros((self.nz, nw))
        self.E_known_rate[:self.nx] = self.model.discrete_rate_input()
        self.K_rate = track_rate_gain(self.model, self.Az[self.nx, self.nx],
                                      track_rate_corner_hz)[:, self.nz:]
        self.dt = float(cfg.ctrl_dt)
        self.base_width = self.state_width
        self.state_width = self.base_width + self.n_cars * self.cols.size
        self._preview = None

    @classmethod
    def for_env(cls, env, load: str | None = None, noise: NoiseModel | None = None,
                track_rate_corner_hz: float = TRACK_RATE_CORNER_HZ):
        cfg, labels = _env_parts(env)
        return cls(cfg, labels, _n_action(env), load, noise, track_rate_corner_hz)

    def step(self, obs, state):
        n, k = obs.shape[0], self.cols.size
        last = state[:, self.base_width:].reshape(n, self.n_cars, k)
        now = np.stack([obs[:, idx] * IRR_SCALE for idx in self.preview_index], axis=1)
        fresh = np.all(state == 0.0, axis=1)  # a new episode: no rate yet
        rate = np.where(fresh[:, None, None], 0.0, (now - last) / self.dt)
        self._preview = (now, rate)
        action, base = super().step(obs, state[:, :self.base_width])
        return action, np.concatenate([base, now.reshape(n, -1)], axis=1)

    def _known(self, obs, c):
        now, rate = self._preview
        n, nw = obs.shape[0], self.nz - self.nx
        w = np.zeros((n, nw))
        wd = np.zeros((n, nw))
        w[:, self.cols] = now[:, c]
        wd[:, self.cols] = rate[:, c]
        track = np.zeros((n, self.nz))
        track[:, self.nx:] = w
        return w @ self.E_known.T + wd @ self.E_known_rate.T, track, wd @ self.K_rate.T
