"""Reward terms, physical signals and safety costs of one control step.

Every term is computed from the solver output rows of the physics steps the control step
took. Scaled signals are capped at ``TERM_CAP`` (non-finite values count as the cap), so
every term but the effort (at most 1) and the failure lies in ``[0, TERM_CAP**2]`` and one
step never costs more than ``max_step_cost(weights)``.

A term is 1 when its signal is at its limit scale (car-body acceleration 1 m/s^2, gap
deviation 4 mm, Q/P at ``qp_limit``, full action), so ``limit_step_cost(weights)`` is the
cost of a step with every signal at its limit. The failure term is 1 plus the control
steps the passage had left; its default weight is that limit cost, so a failure costs what
the rest of the passage would cost run at the limits: failing returns less than going on
in any way that keeps the signals within them (the passive ride costs a few thousandths
of it), and the penalty stays on the scale of a passage's return (at most the limit cost
times the passage's steps) instead of ``max_step_cost`` (100 times larger) per step.
"""

from __future__ import annotations

import numpy as np

from limenv.compiled import FastCall, require_array
from limenv.env._kernels import FIELDS, EvalColumns, EvalRefs, evaluate_steps
from limenv.env._kernels import TERMS as TERMS  # the reward terms, in sum order

_evaluate_steps = FastCall(evaluate_steps)

TERM_CAP = 10.0  # cap of a scaled signal in a reward term [-]
ACC_REF = 1.0  # car-body acceleration giving a term of 1 [m/s^2]
GAP_REF = 0.004  # gap deviation giving a term of 1 [m]
DPP_FAILURE = 1.0  # offload factor at which a wheel lifts: the episode terminates
COSTS = ("qp", "dpp", "gap")
SIGNALS = ("qp_max", "dpp_max", "gap_min", "gap_max", "deck_vertical_displacement",
           "deck_vertical_acceleration", "deck_lateral_displacement",
           "deck_lateral_acceleration", "carbody_acc_max")


def limit_step_cost(weights: dict[str, float]) -> float:
    """Weighted cost of one step with every term at 1 (every signal at its limit scale):
    the default weight of the failure term."""
    return weights["carbody_acc"] + weights["gap"] + weights["qp"] + weights["effort"]


def max_step_cost(weights: dict[str, float]) -> float:
    """Largest weighted cost of one step without the failure term."""
    cap = TERM_CAP**2
    return cap * (weights["carbody_acc"] + weights["gap"] + weights["qp"]) + weights["effort"]


class StepEvaluator:
    """Terms, signals and costs of a batch of control steps from the solver outputs
    (columns of the ``OutputSchema`` ``schema``; the design gap from the
    ``limenv.sim.SolverHandle`` ``solver``)."""

    def __init__(self, schema, solver, cfg):
        sc = schema
        # Q/P per wheel (qp_wheel): under every contact the same definition
        spans = [x for name in ("carbody_acc", "gap", "gap_min", "qp_wheel", "dpp")
                 for x in (sc[name].offset, sc[name].stop)]
        self.columns = EvalColumns(*spans, sc["deck_disp"].offset, sc["deck_acc"].offset,
                                   sc.size("span"))
        lim = cfg.scenario.vehicle.lim
        self.ref = EvalRefs(inv_acc=1.0 / ACC_REF, z0=solver.design_gap, inv_gap=1.0 / GAP_REF,
                            inv_qp=1.0 / cfg.qp_limit, qp_limit=float(cfg.qp_limit),
                            dpp_limit=float(cfg.dpp_limit), gap_lo=float(lim.valid_gap_min),
                            gap_hi=float(lim.valid_gap_max))

    def __call__(self, rows: np.ndarray, done: np.ndarray) -> np.ndarray:
        """(B, len(FIELDS)) terms, signals and costs from rows (B, R, width) with
        ``done[b]`` valid leading rows (effort and failure are filled by ``close_steps``)."""
        require_array("rows", rows, np.float64, 3)
        require_array("done", done, np.int64, 1)
        out = np.zeros((rows.shape[0], len(FIELDS)))
        _evaluate_steps(rows, done, self.columns, self.ref, TERM_CAP, DPP_FAILURE, out)
        return out
