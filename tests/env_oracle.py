"""The control step of ``PassageBatch`` as separate calls: the oracle that the compiled
one-call step (``limenv.env._kernels.step_passages``) is checked against.

The physics runs through ``BatchSimulator.step`` with one step count for the whole batch:
where passages end within a control step, the batch is stepped level by level (the step
counts that occur) and the passages already at their end are held by saving and restoring
their state. The evaluation and the episode flags come from the separate compiled reductions
(``evaluate_steps`` through ``StepEvaluator``, ``close_steps``).
"""

from __future__ import annotations

import numpy as np

from limenv.env._kernels import close_steps
from limenv.sim.kernel import STATUS_OK

STATE_FIELDS = ("q", "qd", "qdd", "u", "ud", "udd", "t", "f_act", "lim_u", "lim_w", "status")


def _arrays(e) -> list[np.ndarray]:
    """The solver state's arrays and the contact's state arrays (its model's ``State``)."""
    st = e.sim.state
    return [getattr(st, f) for f in STATE_FIELDS] + list(e.sim.contact_state)


def save(e, mask) -> list[np.ndarray]:
    return [a[mask].copy() for a in _arrays(e)]


def restore(e, mask, saved) -> None:
    for a, val in zip(_arrays(e), saved, strict=True):
        a[mask] = val


def advance(e) -> None:
    """One control step of every passage of the engine ``e`` with its controls:
    ``substeps`` physics steps, fewer for a passage whose end comes first (the others go
    on; the finished one is held)."""
    R = e.substeps
    ep = e.episode
    remaining = ep.n_phys - ep.taken
    if remaining.min() >= R:
        _, ep.done[:] = e.sim.step(R, ep.currents, ep.forces, out=ep.step_rows)
    else:
        target = np.minimum(R, remaining)
        target[target < 1] = R  # passages past their end (awaiting a reset) just run
        done = np.zeros(e.size, dtype=np.int64)
        finished = np.zeros(e.size, dtype=bool)
        start = 0
        for level in np.unique(target):
            held = finished.any()
            saved = save(e, finished) if held else None
            out, d = e.sim.step(int(level - start), ep.currents, ep.forces)
            ep.step_rows[:, start:level] = np.where(finished[:, None, None],
                                                    ep.step_rows[:, start:level], out)
            done[~finished] += d[~finished]
            if held:
                restore(e, finished, saved)
            finished |= (target <= level) | (e.sim.state.status != STATUS_OK)
            start = int(level)
            if finished.all():
                break
        ep.done[:] = done
    ep.last_row[:] = ep.step_rows[np.arange(e.size), ep.done - 1]
    ep.taken[:] += ep.done
    ep.steps[:] += 1


def evaluate_arrays(e, actions: np.ndarray, clipped: np.ndarray):
    """Reward (B,), evaluation output (B, len(FIELDS)), status (B,), terminated (B,) and
    truncated (B,) of the step just taken with ``actions`` (``clipped`` entries a row)."""
    ep = e.episode
    out = e.evaluator(ep.step_rows, ep.done)
    B = e.size
    reward = np.empty(B)
    terminated = np.empty(B, dtype=bool)
    truncated = np.empty(B, dtype=bool)
    status = e.sim.state.status.copy()
    p = e.params
    close_steps(out, actions, clipped.astype(np.int64), status, ep.last_row, p.t_col, p.x_col,
                ep.taken, ep.n_phys, ep.steps, e.substeps, p.max_steps, p.weights, reward,
                terminated, truncated)
    return reward, out, status, terminated, truncated


def apply_controls(e, a: np.ndarray) -> None:
    """The controls of the clipped actions ``a`` as the action space defines them."""
    ep = e.episode
    ep.forces[:, :e.n_susp] = a[:, :e.n_susp] * e.act_limits[:e.n_susp]
    ep.currents[:, :e.n_motor] = 1.0 + e.cfg.current_delta * a[:, e.n_susp:e.n_susp + e.n_motor]
