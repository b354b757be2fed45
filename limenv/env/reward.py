"""Reward terms, physical signals and safety costs of one control step.

Every term is computed from the solver output rows of the physics steps the control step
took. Scaled signals are capped at ``TERM_CAP`` (non-finite values count as the cap), so
every term but the effort (at most 1) and the failure lies in ``[0, TERM_CAP**2]`` and one
step never costs more than ``max_step_cost(weights)``; the failure term pays that bound
for the failing step and for every step the passage had left, so failing early never pays.
"""

from __future__ import annotations

import numpy as np

TERMS = ("carbody_acc", "gap", "qp", "effort", "failure")
TERM_CAP = 10.0  # cap of a scaled signal in a reward term [-]
ACC_REF = 1.0  # car-body acceleration giving a term of 1 [m/s^2]
GAP_REF = 0.004  # gap deviation giving a term of 1 [m]
DPP_FAILURE = 1.0  # offload factor at which a wheel lifts: the episode terminates
COSTS = ("qp", "dpp", "gap")
SIGNALS = ("qp_max", "dpp_max", "gap_min", "gap_max", "deck_vertical_displacement",
           "deck_vertical_acceleration", "deck_lateral_displacement",
           "deck_lateral_acceleration", "carbody_acc_max")


def max_step_cost(weights: dict[str, float]) -> float:
    """Largest weighted cost of one step without the failure term."""
    cap = TERM_CAP**2
    return cap * (weights["carbody_acc"] + weights["gap"] + weights["qp"]) + weights["effort"]


def _capped_square(x: np.ndarray) -> np.ndarray:
    # fmin maps NaN to the cap; inf is capped too
    y = np.fmin(np.abs(x), TERM_CAP)
    return y * y


class StepEvaluator:
    """Terms, signals and costs of a batch of control steps from the solver outputs."""

    def __init__(self, sim, cfg):
        lay = sim.layout
        m = sim.model
        n_cars = cfg.n_cars
        nm = m.motor_dofs.shape[0] * n_cars
        nws = m.ws_iface.shape[0] * n_cars
        n_obs = m.obs_rows.shape[0] * n_cars
        n_spans = m.midspan.shape[0]
        self.acc = slice(lay.obs_acc, lay.obs_acc + n_obs)
        self.gap = slice(lay.gap, lay.gap + nm)
        self.gap_min = slice(lay.gap_min, lay.gap_min + nm)
        self.qp = slice(lay.qp_flange, lay.qp_flange + nws)
        self.dpp = slice(lay.dpp, lay.dpp + 2 * nws)
        self.deck_lat = slice(lay.deck_disp, lay.deck_disp + 2 * n_spans, 2)
        self.deck_vert = slice(lay.deck_disp + 1, lay.deck_disp + 2 * n_spans, 2)
        self.deck_acc_lat = slice(lay.deck_acc, lay.deck_acc + 2 * n_spans, 2)
        self.deck_acc_vert = slice(lay.deck_acc + 1, lay.deck_acc + 2 * n_spans, 2)
        self.z0 = float(m.lim_z0)
        lim = cfg.vehicle.lim
        self.gap_range = (float(lim.valid_gap_min), float(lim.valid_gap_max))
        self.qp_limit = float(cfg.qp_limit)
        self.dpp_limit = float(cfg.dpp_limit)

    def __call__(self, rows: np.ndarray, done: np.ndarray, effort: np.ndarray
                 ) -> dict[str, np.ndarray]:
        """rows (B, R, width) with ``done[b]`` valid leading rows; effort (B,) mean squared
        action. Returns the terms (without failure), the signals and the costs, each (B,)."""
        R = rows.shape[1]
        valid = np.arange(R)[None, :] < done[:, None]
        inv_n = 1.0 / done

        def mean_over_steps(per_step):
            return np.where(valid, per_step, 0.0).sum(axis=1) * inv_n

        def vmax(x):
            return np.where(valid[..., None], x, -np.inf).max(axis=(1, 2))

        acc = rows[:, :, self.acc]
        gap = rows[:, :, self.gap]
        qp = rows[:, :, self.qp]
        out = {
            "carbody_acc": mean_over_steps(_capped_square(acc * (1.0 / ACC_REF)).mean(axis=2)),
            "gap": mean_over_steps(
                _capped_square((gap - self.z0) * (1.0 / GAP_REF)).mean(axis=2)),
            "qp": mean_over_steps(_capped_square(qp.max(axis=2) * (1.0 / self.qp_limit))),
            "effort": effort,
            "qp_max": vmax(qp),
            "dpp_max": vmax(rows[:, :, self.dpp]),
            "gap_min": -vmax(-rows[:, :, self.gap_min]),
            "gap_max": vmax(gap),
            "deck_vertical_displacement": vmax(np.abs(rows[:, :, self.deck_vert])),
            "deck_vertical_acceleration": vmax(np.abs(rows[:, :, self.deck_acc_vert])),
            "deck_lateral_displacement": vmax(np.abs(rows[:, :, self.deck_lat])),
            "deck_lateral_acceleration": vmax(np.abs(rows[:, :, self.deck_acc_lat])),
            "carbody_acc_max": vmax(np.abs(acc)),
        }
        # a NaN signal counts as a violation
        out["cost_qp"] = (~(out["qp_max"] <= self.qp_limit)).astype(float)
        out["cost_dpp"] = (~(out["dpp_max"] <= self.dpp_limit)).astype(float)
        lo, hi = self.gap_range
        out["cost_gap"] = (~((out["gap_min"] >= lo) & (out["gap_max"] <= hi))).astype(float)
        out["cost"] = out["cost_qp"] + out["cost_dpp"] + out["cost_gap"]
        out["wheel_lift"] = ~(out["dpp_max"] < DPP_FAILURE)
        return out
