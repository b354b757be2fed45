"""The reward terms, signals and costs of a control step against a plain numpy twin.

The twin reads the solver rows by signal name (``OutputSchema``) and computes every column
of ``FIELDS`` from the definitions of ``limenv.env.reward`` (capped squares, means over the
physics steps and the channels, maxima, limits), not from the compiled code's layout
arrays. A NaN entry costs the capped term. A non-finite Q/P or dP/P (NaN, +-inf) is a
violation, cost 1, and a NaN stays NaN in ``qp_max`` and ``dpp_max`` (numpy's ``max``); the
other maxima and minima skip a NaN (a step that produces one also ends the episode through
the solver status).
"""

from __future__ import annotations

import numpy as np
import pytest

from limenv.bridge import BridgeConfig
from limenv.env import LimBridgeEnv
from limenv.env._kernels import FIELDS
from limenv.env.reward import ACC_REF, DPP_FAILURE, GAP_REF, TERM_CAP

SHORT = dict(n_cars=2, bridge=BridgeConfig(n_spans=2, n_modes=6, calibrate=False),
             run_in=2.0, run_out=0.0, taper=2.0, speed_kmh=120.0)


def capped_square(x: np.ndarray) -> np.ndarray:
    """min(|x|, cap)^2 with NaN and inf as the cap."""
    a = np.abs(x)
    return np.where(a < TERM_CAP, a, TERM_CAP) ** 2


def twin(rows: np.ndarray, done: np.ndarray, schema, z0: float, cfg) -> np.ndarray:
    """FIELDS columns up to ``wheel_lift`` of each passage (the rest stay 0)."""
    out = np.zeros((rows.shape[0], len(FIELDS)))
    col = {k: i for i, k in enumerate(FIELDS)}
    lim = cfg.scenario.vehicle.lim
    for b in range(rows.shape[0]):
        r = rows[b, :done[b]]
        n = r.shape[0]
        acc = schema.view(r, "carbody_acc").reshape(n, -1)
        gap = schema.view(r, "gap").reshape(n, -1)
        gap_min = schema.view(r, "gap_min").reshape(n, -1)
        qp = schema.view(r, "qp_wheel").reshape(n, -1)
        dpp = schema.view(r, "dpp").reshape(n, -1)
        deck_d = schema.view(r, "deck_disp")  # (n, span, lateral/vertical)
        deck_a = schema.view(r, "deck_acc")
        worst_qp = np.where(np.isnan(qp).any(axis=1), np.nan, np.max(qp, axis=1))
        o = {
            "carbody_acc": capped_square(acc / ACC_REF).mean(axis=1).mean(),
            "gap": capped_square((gap - z0) / GAP_REF).mean(axis=1).mean(),
            "qp": capped_square(worst_qp / cfg.qp_limit).mean(),
            "qp_max": np.max(worst_qp),
            "dpp_max": np.max(dpp),
            "gap_min": np.nanmin(gap_min), "gap_max": np.nanmax(gap),
            "deck_vertical_displacement": np.nanmax(np.abs(deck_d[..., 1])),
            "deck_vertical_acceleration": np.nanmax(np.abs(deck_a[..., 1])),
            "deck_lateral_displacement": np.nanmax(np.abs(deck_d[..., 0])),
            "deck_lateral_acceleration": np.nanmax(np.abs(deck_a[..., 0])),
            "carbody_acc_max": np.nanmax(np.abs(acc)),
        }
        o["cost_qp"] = float(not (np.isfinite(qp).all() and o["qp_max"] <= cfg.qp_limit))
        o["cost_dpp"] = float(not (np.isfinite(dpp).all() and o["dpp_max"] <= cfg.dpp_limit))
        o["cost_gap"] = float(not (o["gap_min"] >= lim.valid_gap_min
                                   and o["gap_max"] <= lim.valid_gap_max))
        o["cost"] = o["cost_qp"] + o["cost_dpp"] + o["cost_gap"]
        o["wheel_lift"] = float(not o["dpp_max"] < DPP_FAILURE)
        for k, val in o.items():
            out[b, col[k]] = val
    return out


@pytest.fixture(scope="module")
def env():
    e = LimBridgeEnv(**SHORT, control="both")
    e.reset(seed=1)
    return e


def test_evaluation_of_solver_rows_equals_the_twin(env):
    """Rows of real control steps (a passage that moves, suspension and motors acting)."""
    u = env.unwrapped
    rng = np.random.default_rng(0)
    rows, done = [], []
    for _ in range(6):
        env.step(rng.uniform(-1.0, 1.0, env.action_space.shape))
        rows.append(u._engine.episode.step_rows[0].copy())
        done.append(int(u._engine.episode.done[0]))
    rows, done = np.stack(rows), np.array(done, dtype=np.int64)
    engine = u._engine
    got = engine.evaluator(rows, done)
    want = twin(rows, done, u.batch.schema, float(u.batch.shared.lim_z0), engine.cfg)
    upto = FIELDS.index("wheel_lift") + 1
    np.testing.assert_allclose(got[:, :upto], want[:, :upto], rtol=1e-12, atol=0.0)
    assert np.all(got[:, FIELDS.index("carbody_acc")] > 0.0)


def test_evaluation_of_extreme_rows_equals_the_twin(env):
    """Random rows with NaN, inf and out-of-range entries, each passage with its own
    number of valid steps (the rows after them must not count)."""
    u = env.unwrapped
    schema = u.batch.schema
    z0 = float(u.batch.shared.lim_z0)
    rng = np.random.default_rng(7)
    B, R = 5, 4
    rows = rng.normal(0.0, 1.0, (B, R, schema.width))
    for name, centre, spread in (("gap", z0, 0.006), ("gap_min", z0, 0.006),
                                 ("qp_wheel", 0.5, 0.4), ("dpp", 0.3, 0.5)):
        v = schema.view(rows.reshape(B * R, -1), name)
        v[:] = centre + spread * rng.normal(size=v.shape)
    rows[1, 0, schema.column("qp_wheel", 0, 2)] = np.nan
    rows[2, 1, schema.column("carbody_acc", 1, 3)] = np.inf
    rows[3, 0, schema.column("gap", 0, 0)] = 0.02  # beyond the LIM's fit range
    rows[4, 2, schema.column("dpp", 1, 0, 1)] = 1.5  # a lifted wheel
    rows[0, 3] = np.nan  # past passage 0's valid steps
    done = np.array([3, 4, 2, 1, 4], dtype=np.int64)
    got = u._engine.evaluator(rows, done)
    want = twin(rows, done, schema, z0, u._engine.cfg)
    upto = FIELDS.index("wheel_lift") + 1
    np.testing.assert_allclose(got[:, :upto], want[:, :upto], rtol=1e-12, atol=0.0)
    assert got[3, FIELDS.index("cost_gap")] == 1.0
    assert got[4, FIELDS.index("wheel_lift")] == 1.0


def test_a_non_finite_qp_or_dpp_is_a_violation(env):
    """NaN, +inf and -inf in Q/P or dP/P each cost 1; a NaN stays NaN in the maximum (and
    a NaN dP/P lifts a wheel), +inf is the maximum; finite rows of the same step cost 0."""
    u = env.unwrapped
    schema = u.batch.schema
    z0 = float(u.batch.shared.lim_z0)
    cases = (("qp_wheel", np.nan), ("qp_wheel", np.inf), ("qp_wheel", -np.inf),
             ("dpp", np.nan), ("dpp", np.inf), ("dpp", -np.inf), (None, 0.0))
    B, R = len(cases), 3
    rows = np.zeros((B, R, schema.width))
    for name, value in (("gap", z0), ("gap_min", z0), ("qp_wheel", 0.1), ("dpp", 0.1)):
        schema.view(rows.reshape(B * R, -1), name)[:] = value
    where = {"qp_wheel": (1, 0), "dpp": (1, 0, 1)}  # car 1, its first wheelset
    for b, (name, value) in enumerate(cases):
        if name is not None:
            rows[b, 1, schema.column(name, *where[name])] = value
    done = np.full(B, R, dtype=np.int64)
    got = u._engine.evaluator(rows, done)
    want = twin(rows, done, schema, z0, u._engine.cfg)
    upto = FIELDS.index("wheel_lift") + 1
    np.testing.assert_allclose(got[:, :upto], want[:, :upto], rtol=1e-12, atol=0.0)
    col = {k: FIELDS.index(k) for k in ("qp_max", "dpp_max", "cost_qp", "cost_dpp",
                                         "wheel_lift")}
    np.testing.assert_array_equal(got[:, col["cost_qp"]], [1, 1, 1, 0, 0, 0, 0])
    np.testing.assert_array_equal(got[:, col["cost_dpp"]], [0, 0, 0, 1, 1, 1, 0])
    np.testing.assert_array_equal(got[:, col["qp_max"]], [np.nan, np.inf, 0.1, 0.1, 0.1, 0.1,
                                                          0.1])
    np.testing.assert_array_equal(got[:, col["dpp_max"]], [0.1, 0.1, 0.1, np.nan, np.inf, 0.1,
                                                           0.1])
    np.testing.assert_array_equal(got[:, col["wheel_lift"]], [0, 0, 0, 1, 1, 0, 0])


def test_observation_block_codes_follow_the_source_layout():
    """The compiled observation reader's block codes name the blocks of SourceLayout in
    its order (the reader and the layout cannot drift apart)."""
    from limenv.env import _kernels as k
    from limenv.env.observation import SourceLayout

    codes = {name: getattr(k, "OBS_" + name.upper()) for name in SourceLayout.BLOCKS}
    assert list(codes.values()) == list(range(len(SourceLayout.BLOCKS)))
