"""Compiled per-step reductions of the environment (one call per control step).

They see only arrays and floats; ``limenv.env.reward``, ``limenv.env.observation`` and
``limenv.env.trace`` are their Python callers and define the meaning of every column.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from limenv.sim.handle import advance, observation_sources, passage_status
from limenv.sim.outputs import N_DIRECTIONS as N_DIR
from limenv.sim.outputs import label_index

LATERAL = label_index("direction", "lateral")
VERTICAL = label_index("direction", "vertical")

# columns of the evaluation output
FIELDS = ("carbody_acc", "gap", "qp", "qp_max", "dpp_max", "gap_min", "gap_max",
          "deck_vertical_displacement", "deck_vertical_acceleration",
          "deck_lateral_displacement", "deck_lateral_acceleration", "carbody_acc_max",
          "cost_qp", "cost_dpp", "cost_gap", "cost", "wheel_lift", "effort", "failure",
          "t", "x_front", "status", "action_clipped")
TERMS = ("carbody_acc", "gap", "qp", "effort", "failure")  # the reward terms, in sum order
# The columns of FIELDS by name (numba reads these globals as compile-time constants).
_C = {name: i for i, name in enumerate(FIELDS)}
TERM_COLUMNS = tuple(_C[k] for k in TERMS)
(T_ACC, T_GAP, T_QP, QP_MAX, DPP_MAX, GAP_MIN, GAP_MAX, DECK_VD, DECK_VA, DECK_LD, DECK_LA,
 ACC_MAX, COST_QP, COST_DPP, COST_GAP, COST, WHEEL_LIFT, EFFORT, FAILURE, T_END, X_END,
 STATUS, CLIPPED) = (_C[k] for k in FIELDS)


@njit(cache=True)
def _capped_square(x, cap):
    a = abs(x)
    if not a < cap:  # NaN and inf count as the cap
        a = cap
    return a * a


@njit(cache=True)
def _max_keeping_nan(a, b):
    """max(a, b), NaN if either is NaN (numpy's ``maximum``; numba's ``max`` drops a NaN)."""
    return a if a >= b or a != a else b


class EvalColumns(NamedTuple):
    """Where ``evaluate_steps`` reads the solver's output row (``limenv.sim.OutputSchema``
    offsets, made by ``reward.StepEvaluator``): the (start, stop) columns of the car-body
    accelerations, centre gaps, footprint gaps, per-wheel Q/P and dP/P, then the first
    column of the deck displacement and acceleration blocks (span-major,
    lateral/vertical) and the number of spans."""

    acc_start: int
    acc_stop: int
    gap_start: int
    gap_stop: int
    gap_min_start: int
    gap_min_stop: int
    qp_start: int
    qp_stop: int
    dpp_start: int
    dpp_stop: int
    deck_disp: int
    deck_acc: int
    n_spans: int


class EvalRefs(NamedTuple):
    """The references and limits of ``evaluate_steps``."""

    inv_acc: float  # 1 / car-body acceleration reference [s^2/m]
    z0: float  # design gap [m]
    inv_gap: float  # 1 / gap reference [1/m]
    inv_qp: float  # 1 / Q/P limit
    qp_limit: float
    dpp_limit: float
    gap_lo: float  # the LIM force law's gap range [m]
    gap_hi: float


@njit(cache=True)
def evaluate_steps(rows, done, cols, ref, cap, dpp_failure, out):
    """Reward terms, signals and costs of each passage's control step.

    rows (B, R, width) with ``done[b]`` valid leading rows; cols: ``EvalColumns``; ref:
    ``EvalRefs``; out (B, len(FIELDS)). A non-finite Q/P or dP/P is a violation (cost 1);
    a NaN stays NaN in ``qp_max``, ``dpp_max`` (and so a NaN dP/P lifts a wheel).
    """
    inv_acc, z0, inv_gap, inv_qp, qp_limit, dpp_limit, gap_lo, gap_hi = ref
    a0, a1, g0, g1, m0, m1, q0, q1, d0, d1, deck_d, deck_a, n_spans = cols
    for b in range(rows.shape[0]):
        n = done[b]
        t_acc = 0.0
        t_gap = 0.0
        t_qp = 0.0
        qp_max = -np.inf
        dpp_max = -np.inf
        gap_min = np.inf
        gap_max = -np.inf
        dv = -np.inf
        av = -np.inf
        dl = -np.inf
        al = -np.inf
        acc_max = -np.inf
        qp_finite = True
        dpp_finite = True
        for k in range(n):
            r = rows[b, k]
            s = 0.0
            for j in range(a0, a1):
                s += _capped_square(r[j] * inv_acc, cap)
                acc_max = max(acc_max, abs(r[j]))
            t_acc += s / (a1 - a0)
            s = 0.0
            for j in range(g0, g1):
                s += _capped_square((r[j] - z0) * inv_gap, cap)
                gap_max = max(gap_max, r[j])
            t_gap += s / (g1 - g0)
            for j in range(m0, m1):
                gap_min = min(gap_min, r[j])
            worst = -np.inf
            for j in range(q0, q1):
                worst = max(worst, r[j])
                if not np.isfinite(r[j]):
                    qp_finite = False
                    if np.isnan(r[j]):
                        worst = np.nan
                        break
            t_qp += _capped_square(worst * inv_qp, cap)
            qp_max = _max_keeping_nan(qp_max, worst)
            for j in range(d0, d1):
                dpp_max = _max_keeping_nan(dpp_max, r[j])
                dpp_finite = dpp_finite and np.isfinite(r[j])
            for sp in range(n_spans):
                dl = max(dl, abs(r[deck_d + N_DIR * sp + LATERAL]))
                dv = max(dv, abs(r[deck_d + N_DIR * sp + VERTICAL]))
                al = max(al, abs(r[deck_a + N_DIR * sp + LATERAL]))
                av = max(av, abs(r[deck_a + N_DIR * sp + VERTICAL]))
        o = out[b]
        o[T_ACC] = t_acc / n
        o[T_GAP] = t_gap / n
        o[T_QP] = t_qp / n
        o[QP_MAX] = qp_max
        o[DPP_MAX] = dpp_max
        o[GAP_MIN] = gap_min
        o[GAP_MAX] = gap_max
        o[DECK_VD] = dv
        o[DECK_VA] = av
        o[DECK_LD] = dl
        o[DECK_LA] = al
        o[ACC_MAX] = acc_max
        # a non-finite Q/P or dP/P (NaN, +-inf) counts as a violation
        o[COST_QP] = 0.0 if qp_finite and qp_max <= qp_limit else 1.0
        o[COST_DPP] = 0.0 if dpp_finite and dpp_max <= dpp_limit else 1.0
        o[COST_GAP] = 0.0 if (gap_min >= gap_lo and gap_max <= gap_hi) else 1.0
        o[COST] = o[COST_QP] + o[COST_DPP] + o[COST_GAP]
        o[WHEEL_LIFT] = 0.0 if dpp_max < dpp_failure else 1.0


@njit(cache=True, inline="always")
def _bounded(x, bound):
    """x clipped to [-bound, bound]; NaN -> 0."""
    if np.isnan(x):
        return 0.0
    if x > bound:
        return bound
    if x < -bound:
        return -bound
    return x


@njit(cache=True)
def close_steps(out, actions, clipped, status, last_row, t_col, x_col, taken, n_phys, steps,
                substeps, max_steps, weights, reward, terminated, truncated):
    """Effort, failure term, reward and episode flags of each passage's control step, and
    the step's columns t, x_front, status, action_clipped (time and front-axle position from
    ``last_row`` columns ``t_col``, ``x_col``; status; clipped actions).

    out: the ``evaluate_steps`` output; actions (B, n) clipped, ``clipped`` entries per
    row; taken, n_phys, steps: physics steps taken, of the passage, control steps so far;
    max_steps < 0 for none; weights of the terms in ``TERM_COLUMNS`` order.
    reward = -(sum of weight * term), summed in that order.
    """
    n_act = actions.shape[1]
    for b in range(out.shape[0]):
        e = 0.0
        for j in range(n_act):
            e += actions[b, j] * actions[b, j]
        out[b, EFFORT] = e / n_act if n_act > 0 else 0.0
        term = status[b] != 0 or out[b, WHEEL_LIFT] > 0.0
        left = (n_phys[b] - taken[b] + substeps - 1) // substeps  # control steps left
        out[b, FAILURE] = 1.0 + left if term else 0.0
        r = 0.0
        for i in range(len(TERM_COLUMNS)):
            r += weights[i] * out[b, TERM_COLUMNS[i]]
        reward[b] = -r
        terminated[b] = term
        truncated[b] = (not term) and (taken[b] >= n_phys[b]
                                       or (max_steps >= 0 and steps[b] >= max_steps))
        out[b, T_END] = last_row[b, t_col]
        out[b, X_END] = last_row[b, x_col]
        out[b, STATUS] = status[b]
        out[b, CLIPPED] = clipped[b]


@njit(cache=True)
def clip_actions(a, clipped):
    """Actions ``a`` (B, n) clipped to [-1, 1] in place, with the number of clipped entries
    of each row in ``clipped`` (B,). Returns 1 when a NaN or infinite entry leaves ``a``
    and ``clipped`` untouched, else 0."""
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            if not np.isfinite(a[i, j]):
                return 1
    for i in range(a.shape[0]):
        n = 0
        for j in range(a.shape[1]):
            x = a[i, j]
            if x > 1.0:
                a[i, j] = 1.0
                n += 1
            elif x < -1.0:
                a[i, j] = -1.0
                n += 1
        clipped[i] = n
    return 0


# the observation's source blocks (``observation.SourceLayout.BLOCKS``), by position
(OBS_ROW, OBS_U, OBS_UD, OBS_UDD, OBS_F_ACT, OBS_CURRENT, OBS_Q, OBS_QD,
 OBS_SPEED) = range(9)


@njit(cache=True, inline="always")
def _observe(last_row, u, ud, udd, f_act, currents, q, qd, speed, block, pos, offset, scale,
             bound, out):
    # the per-car blocks as (B, -1) views of the C-contiguous state arrays
    B = out.shape[0]
    u2 = u.reshape((B, -1))
    ud2 = ud.reshape((B, -1))
    udd2 = udd.reshape((B, -1))
    fa2 = f_act.reshape((B, -1))
    for b in range(B):
        for i in range(block.shape[0]):
            k = block[i]
            p = pos[i]
            if k == OBS_ROW:
                x = last_row[b, p]
            elif k == OBS_U:
                x = u2[b, p]
            elif k == OBS_UD:
                x = ud2[b, p]
            elif k == OBS_UDD:
                x = udd2[b, p]
            elif k == OBS_F_ACT:
                x = fa2[b, p]
            elif k == OBS_CURRENT:
                x = currents[b, p]
            elif k == OBS_Q:
                x = q[b, p]
            elif k == OBS_QD:
                x = qd[b, p]
            else:
                x = speed[b]
            out[b, i] = _bounded((x - offset[i]) * scale[i], bound)


@njit(cache=True, inline="always")
def _observe_state(solver, params, episode, out):
    u, ud, udd, f_act, q, qd, speed = observation_sources(solver)
    _observe(episode.last_row, u, ud, udd, f_act, episode.currents, q, qd, speed,
             params.obs_block, params.obs_pos, params.obs_offset, params.obs_scale,
             params.obs_bound, out)


@njit(cache=True)
def observe_passages(solver, params, episode, out):
    """out[b, i] = clip((source[b, i] - offset[i]) * scale[i], -bound, bound), NaN -> 0, where
    source[b, i] is element ``pos[i]`` of block ``block[i]`` of passage ``b``'s source
    vector (``observation.SourceLayout.BLOCKS``: the last output row, u, u', u'', actuator
    forces, current factors, q, q', speed), read in place from those arrays; ``block``,
    ``pos``, ``offset``, ``scale``, ``bound`` are the ``obs_*`` fields of ``params``
    (``EnvParams``), the arrays those of the solver (``solver``: a
    ``limenv.sim.SolverHandle``'s ``tuples``, read through
    ``limenv.sim.handle.observation_sources``) and of ``episode`` (``EpisodeState``)."""
    _observe_state(solver, params, episode, out)


@njit(cache=True)
def apply_actions(actions, clipped, act_limits, current_delta, n_susp, n_motor, forces,
                  currents):
    """The actions clipped (``clip_actions``; 1: a non-finite one, nothing changed), then
    the actuator force commands (the first ``n_susp`` actions times ``act_limits``) and the
    current factors (1 + ``current_delta`` times the next ``n_motor``) from them."""
    if clip_actions(actions, clipped):
        return 1
    for b in range(actions.shape[0]):
        for j in range(n_susp):
            forces[b, j] = actions[b, j] * act_limits[j]
        for j in range(n_motor):
            currents[b, j] = 1.0 + current_delta * actions[b, n_susp + j]
    return 0


# the counters of a trace (``limenv.env.trace.Trace.count``), by position
TRACE_STEPS, TRACE_ROWS, TRACE_STRIDE, TRACE_DROPPED = range(4)


@njit(cache=True)
def _trace_step(rows, done, taken, actions, reward, ev_out, obs_out, t_obs, t_action, t_reward,
                t_out, t_rows, t_count):
    """Passage 0's step into the trace buffers (``limenv.env.trace``): its observation,
    clipped action, reward and evaluation row, and its output rows of the physics steps
    k = 0, s, 2 s, ... of the episode (``s = t_count[TRACE_STRIDE]``; ``taken`` counts this step's).
    A full trace (or one of capacity 0) takes nothing; a full one counts the step in
    ``t_count[TRACE_DROPPED]``."""
    k = t_count[TRACE_STEPS]
    if k >= t_reward.shape[0]:
        if t_reward.shape[0] > 0:
            t_count[TRACE_DROPPED] += 1
        return
    for j in range(obs_out.shape[1]):
        t_obs[k, j] = obs_out[0, j]
    for j in range(actions.shape[1]):
        t_action[k, j] = actions[0, j]
    t_reward[k] = reward[0]
    for j in range(ev_out.shape[1]):
        t_out[k, j] = ev_out[0, j]
    stride = t_count[TRACE_STRIDE]
    first = taken[0] - done[0]  # physics steps before this control step
    i = (stride - first % stride) % stride
    r = t_count[TRACE_ROWS]
    while i < done[0] and r < t_rows.shape[0]:
        for j in range(t_rows.shape[1]):
            t_rows[r, j] = rows[0, i, j]
        r += 1
        i += stride
    t_count[TRACE_STEPS] = k + 1
    t_count[TRACE_ROWS] = r


class EnvParams(NamedTuple):
    """What the compiled environment step reads and never writes, built once per
    environment (``limenv.env.engine.PassageBatch``)."""

    act_limits: np.ndarray  # (n_susp,) actuator force of action 1 [N]
    current_delta: float  # current factor change of action 1
    n_susp: int  # actions that command actuators (the first ones)
    n_motor: int  # actions that set motor currents (the next ones)
    substeps: int  # physics steps of a control step
    max_steps: int  # control steps of an episode at most (-1: no limit)
    weights: np.ndarray  # (len(TERMS),) reward weights in TERMS order
    eval_cols: EvalColumns  # columns of evaluate_steps (``reward.StepEvaluator``)
    eval_ref: EvalRefs  # references and limits of evaluate_steps
    term_cap: float  # cap of a squared reward term
    dpp_failure: float  # dP/P that ends an episode
    obs_block: np.ndarray  # int64 (n_obs,) source block of each observation entry
    obs_pos: np.ndarray  # int64 (n_obs,) position in the block
    obs_offset: np.ndarray  # (n_obs,)
    obs_scale: np.ndarray  # (n_obs,)
    obs_bound: float  # observations are clipped to [-bound, bound]
    t_col: int  # solver output column of the time
    x_col: int  # ... of the front-axle position


class EpisodeState(NamedTuple):
    """The mutable state of a batch's episodes, per passage (leading ``B``), in one place
    (``limenv.env.engine.PassageBatch.episode``; the solver's own state is behind its
    ``limenv.sim.SolverHandle``). The compiled step reads and writes the first nine fields
    and the trace; the rest belong to the Python side of the environments."""

    currents: np.ndarray  # (B, n_motors) current factors I/I0 applied
    forces: np.ndarray  # (B, n_actuators) actuator force commands [N]
    n_steps: np.ndarray  # (B,) int64 physics steps of this control step
    step_rows: np.ndarray  # (B, substeps, width) solver output rows of the step
    done: np.ndarray  # (B,) int64 physics steps the step took
    taken: np.ndarray  # (B,) int64 physics steps of the episode so far
    steps: np.ndarray  # (B,) int64 control steps of the episode so far
    n_phys: np.ndarray  # (B,) int64 physics steps of the passage
    last_row: np.ndarray  # (B, width) the last output row
    trace: tuple  # the running trace (``limenv.env.trace.Trace``; capacity 0: none)
    speed_kmh: np.ndarray  # (B,) train speed of the episode [km/h]
    needs_reset: np.ndarray  # (B,) bool: the episode is over, or none started yet
    never_reset: np.ndarray  # (B,) bool: no episode started yet
    observation: np.ndarray  # (B, n_obs) float32 the last observation (interface on)
    command: np.ndarray  # (B, n_action) the last command applied (rate limit)
    pending: np.ndarray  # (B, n_action) the command of the step about to run (rate limit)
    rate_limited: np.ndarray  # (B,) bool: the rate limit held the last command back
    readings: np.ndarray  # (B, delay + 1, n_base) float32 the sensors' delay line
    reading_head: np.ndarray  # (1,) int64 the newest entry of the delay line


class StepOutput(NamedTuple):
    """What the compiled environment step writes for the caller, per passage."""

    ev: np.ndarray  # (B, len(FIELDS)) evaluation: terms, signals, costs, t, status, ...
    status_code: np.ndarray  # (B,) int64 solver status
    reward: np.ndarray  # (B,)
    terminated: np.ndarray  # (B,) bool
    truncated: np.ndarray  # (B,) bool
    obs: np.ndarray  # (B, n_obs) float32
    clipped: np.ndarray  # (B,) int64 action entries clipped to [-1, 1]


@njit(cache=True, inline="always")
def _apply_actions(params, episode, actions, res):
    return apply_actions(actions, res.clipped, params.act_limits, params.current_delta,
                         params.n_susp, params.n_motor, episode.forces, episode.currents)


@njit(cache=True, inline="always")
def _close_passages(solver, params, episode, actions, res):
    """After the physics steps: the last rows, step counts and status, the evaluation
    (``evaluate_steps``, ``close_steps``), the observation (``observe_passages``) and the
    trace of passage 0 (``_trace_step``)."""
    rows, done = episode.step_rows, episode.done
    for b in range(rows.shape[0]):
        for j in range(rows.shape[2]):
            episode.last_row[b, j] = rows[b, done[b] - 1, j]
        episode.taken[b] += done[b]
        episode.steps[b] += 1
        res.status_code[b] = passage_status(solver, b)
    evaluate_steps(rows, done, params.eval_cols, params.eval_ref, params.term_cap,
                   params.dpp_failure, res.ev)
    close_steps(res.ev, actions, res.clipped, res.status_code, episode.last_row, params.t_col,
                params.x_col, episode.taken, episode.n_phys, episode.steps, params.substeps,
                params.max_steps, params.weights, res.reward, res.terminated, res.truncated)
    _observe_state(solver, params, episode, res.obs)
    tr = episode.trace
    _trace_step(rows, done, episode.taken, actions, res.reward, res.ev, res.obs, tr.obs,
                tr.action, tr.reward, tr.out, tr.solver_rows, tr.count)


# Two entry points: the serial step in one call, and the halves around the solver's
# multi-core step (numba's parallel flag is per function, and a cached function that calls
# a parallel one crashes when it is loaded from the cache). The solver comes in as one
# argument, a ``limenv.sim.SolverHandle``'s ``tuples``, which only ``limenv.sim.handle``'s
# compiled accessors read.


@njit(cache=True, nogil=True)
def step_passages(solver, params, episode, actions, res):
    """One control step of every passage of a batch in one call: the actions (B, n_action)
    clipped and applied (``apply_actions``; a non-finite one returns 1 before anything
    changes), ``episode.n_steps[b]`` physics steps of passage ``b``
    (``limenv.sim.handle.advance``; ``substeps``, fewer in a passage's last control step),
    then the evaluation (``evaluate_steps``, ``close_steps``) and the observation
    (``observe_passages``) into ``res``; passage 0's step goes into ``episode.trace`` (a
    ``limenv.env.trace.Trace``; capacity 0: no trace). ``solver``: the
    ``SolverHandle.tuples``; ``params``: ``EnvParams``; ``episode``: ``EpisodeState``;
    ``res``: ``StepOutput``. Returns 0."""
    if _apply_actions(params, episode, actions, res):
        return 1
    advance(solver, episode.currents, episode.forces, episode.n_steps, episode.step_rows,
            episode.done)
    _close_passages(solver, params, episode, actions, res)
    return 0


@njit(cache=True, nogil=True)
def begin_step(params, episode, actions, res):
    """The first part of ``step_passages`` for a batch whose physics steps run over the CPU
    cores (``SolverHandle.advance_parallel`` between this and ``end_step``): the actions
    clipped and applied. Returns 1 for a non-finite action (nothing changed)."""
    return _apply_actions(params, episode, actions, res)


@njit(cache=True, nogil=True)
def end_step(solver, params, episode, actions, res):
    """The last part of ``step_passages`` after the physics steps: evaluation, observation
    and trace (``_close_passages``). Returns 0."""
    _close_passages(solver, params, episode, actions, res)
    return 0
