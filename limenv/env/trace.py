"""Step records of one passage, written by the compiled step itself (for recorders).

With a trace started (``LimBridgeEnv.start_trace``), every control step copies into the
trace's buffers, inside the same compiled call as the physics: the observation, the action
as applied (clipped to [-1, 1]), the reward, the evaluation row (the columns of ``FIELDS``,
from which the ``info`` dict is built) and the solver output rows of every ``stride``-th
physics step of the episode (the physics steps 0, stride, 2 stride, ... counted from 0 at
the reset, that is the rows of the steps 1, 1 + stride, ... counted from 1). So recording
an episode costs the stepping thread no per-step Python work.

A trace holds ``capacity`` control steps. ``take()`` returns copies of what it holds and
empties it; the steps of a full trace are not recorded (``dropped`` counts them), so take
what it holds before it is full. A trace belongs to the episode it was started in.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from limenv.env._kernels import FIELDS, TRACE_DROPPED, TRACE_ROWS, TRACE_STEPS, TRACE_STRIDE

_T = FIELDS.index("t")


class Trace(NamedTuple):
    """The buffers the compiled step writes (``_kernels._trace_step``)."""

    obs: np.ndarray  # (capacity, n_obs) float32
    action: np.ndarray  # (capacity, n_action)
    reward: np.ndarray  # (capacity,)
    out: np.ndarray  # (capacity, len(FIELDS)): evaluation rows
    solver_rows: np.ndarray  # (row capacity, width): solver output rows
    count: np.ndarray  # int64 at TRACE_STEPS, TRACE_ROWS, TRACE_STRIDE, TRACE_DROPPED: steps held,
    # rows held, stride, steps not recorded


def make_trace(capacity: int, rows: int, stride: int, n_obs: int, n_action: int,
               width: int) -> Trace:
    count = np.zeros(4, dtype=np.int64)
    count[TRACE_STRIDE] = stride
    return Trace(obs=np.zeros((capacity, n_obs), dtype=np.float32),
                 action=np.zeros((capacity, n_action)), reward=np.zeros(capacity),
                 out=np.zeros((capacity, len(FIELDS))), solver_rows=np.zeros((rows, width)),
                 count=count)


class StepTrace:
    """A started trace: its buffers (``PassageBatch.start_trace``) and the meaning of the
    ``info`` columns.

    ``info_names``: the flat ``info`` keys (nested dicts as ``<key>/<sub>``); ``info_cols``:
    the evaluation column each one reads, or -1 for a value of ``constants`` (the same for
    the whole episode, e.g. the speed)."""

    def __init__(self, buffers: Trace, info_names, info_cols, constants: dict[str, float]):
        self.buffers = buffers
        self.capacity = buffers.reward.shape[0]
        self.stride = int(buffers.count[TRACE_STRIDE])
        self.info_names = tuple(info_names)
        self._cols = np.array([max(c, 0) for c in info_cols], dtype=np.int64)
        self._const = [(j, float(constants[name]))
                       for j, (name, c) in enumerate(zip(self.info_names, info_cols, strict=True))
                       if c < 0]
        self.taken = 0  # control steps handed out by take()

    @property
    def held(self) -> int:
        """Control steps in the buffers."""
        return int(self.buffers.count[TRACE_STEPS])

    @property
    def full(self) -> bool:
        return self.buffers.count[TRACE_STEPS] >= self.capacity

    @property
    def dropped(self) -> int:
        """Control steps not recorded because the trace was full."""
        return int(self.buffers.count[TRACE_DROPPED])

    def _info(self, out: np.ndarray) -> np.ndarray:
        """The ``info`` values (steps, ``info_names``) of evaluation rows ``out``."""
        info = out[:, self._cols]  # a copy
        for j, value in self._const:
            info[:, j] = value
        return info

    def last(self) -> dict | None:
        """The last held step, left in the trace: ``obs``, ``reward`` and ``info`` (a dict
        by ``info_names``); None when it holds none."""
        n = self.held
        if n == 0:
            return None
        b = self.buffers
        info = self._info(b.out[n - 1:n])[0]
        return {"obs": b.obs[n - 1].copy(), "reward": float(b.reward[n - 1]),
                "info": dict(zip(self.info_names, info.tolist(), strict=True))}

    def take(self) -> dict[str, np.ndarray]:
        """Copies of the held steps, and the trace emptied: ``env_step`` (counted from 1
        over the trace's life), ``t`` (end of the step), ``obs``, ``action``, ``reward``,
        ``info`` (steps, ``info_names``) and ``rows`` (the solver rows)."""
        b = self.buffers
        n, r = int(b.count[TRACE_STEPS]), int(b.count[TRACE_ROWS])
        out = b.out[:n]
        info = self._info(out)
        taken = {"env_step": np.arange(self.taken + 1, self.taken + n + 1, dtype=np.int64),
                 "t": out[:, _T].copy(), "obs": b.obs[:n].copy(), "action": b.action[:n].copy(),
                 "reward": b.reward[:n].copy(), "info": info, "rows": b.solver_rows[:r].copy()}
        self.taken += n
        b.count[TRACE_STEPS] = 0
        b.count[TRACE_ROWS] = 0
        return taken
