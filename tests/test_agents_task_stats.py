"""The task statistics of agents.evaluate --task on synthetic passages with known scores."""

import numpy as np
import pytest

from agents.evaluate import controller_group
from agents.task_stats import format_task_table, task_summary

CLASSICAL = ("passive", "skyhook", "lqg")


def synthetic_rows():
    """Passive -3 - v/100 - seed/10 per passage, skyhook 1.5 + v/200 better, lqg a fifth
    of that; the learned runs: normalised 1.5 (s0) and 0.5 (s1) except at 40 km/h, where
    s1 is worse than passive (-0.5)."""
    rows = []
    for seed in (1, 2, 3, 4):
        for speed in SPEEDS:
            gain = 1.5 + speed / 200.0  # the skyhook's improvement: the same per case
            p = -3.0 - speed / 100.0 - 0.1 * seed
            sky = p + gain
            ret = {"passive": p, "skyhook": sky, "lqg": p + 0.2 * gain,
                   "ppo_service_s0": p + 1.5 * (sky - p),
                   "ppo_service_s1": p + (0.5 if speed > 40 else -0.5) * (sky - p)}
            for name, r in ret.items():
                rows.append({"controller": name, "seed": seed, "speed_kmh": speed,
                             "load": "AW2", "return": r, "terminated": False,
                             "actuator_force_rms_kN": 0.0 if name == "passive" else 1.0,
                             "action_ms": 0.0 if name == "passive" else 0.01})
    return rows


SPEEDS = (40.0, 50.0, 70.0, 90.0)
SCALE = 1.5 + np.mean(SPEEDS) / 200.0  # the skyhook's mean improvement over the task


def test_scores_are_normalised_per_passage_by_passive_and_the_best_classical():
    out = task_summary(synthetic_rows(), CLASSICAL, controller_group, reps=300)
    assert out["reference"] == "skyhook" and out["baselines"] == list(CLASSICAL)
    c = out["controllers"]
    gain = {v: (1.5 + v / 200.0) / SCALE for v in SPEEDS}  # the skyhook's score per speed
    assert c["skyhook"]["normalized_score"]["mean"] == pytest.approx(1.0)
    # 16 scores, 4 per speed: the IQM is the mean of the 50 and 70 km/h ones
    assert c["skyhook"]["normalized_score"]["iqm"] == pytest.approx(
        0.5 * (gain[50.0] + gain[70.0]))
    assert c["passive"]["normalized_score"]["iqm"] == pytest.approx(0.0)
    assert c["lqg"]["normalized_score"]["mean"] == pytest.approx(0.2)
    ppo = c["ppo_service"]
    assert ppo["runs"] == 2 and ppo["passages"] == 16
    s0 = [1.5 * gain[v] for v in SPEEDS for _ in range(4)]
    s1 = [(0.5 if v > 40 else -0.5) * gain[v] for v in SPEEDS for _ in range(4)]
    pooled = np.sort(s0 + s1)  # 32 scores, 8 cut on each side
    assert ppo["normalized_score"]["iqm"] == pytest.approx(pooled[8:24].mean())
    assert ppo["normalized_score"]["mean"] == pytest.approx(np.mean(s0 + s1))
    # per passage, P(X > skyhook) over the two runs: 1/2 (one run above, one below)
    assert ppo["probability_of_improvement"]["skyhook"]["value"] == pytest.approx(0.5)
    assert ppo["probability_of_improvement"]["passive"]["value"] == pytest.approx(
        (12 * 1.0 + 4 * 0.5) / 16)
    assert ppo["passages_below_passive"] == 4 and c["skyhook"]["passages_below_passive"] == 0
    assert "skyhook" not in c["skyhook"]["probability_of_improvement"]
    diff = ppo["paired_difference"]["skyhook"]["mean_difference"]
    assert diff["value"] == pytest.approx(ppo["normalized_score"]["mean"] - 1.0)
    assert ppo["actuator_force_rms_kN"] == 1.0 and c["passive"]["action_ms"] == 0.0


def test_speed_bands_hold_their_passages_only():
    out = task_summary(synthetic_rows(), CLASSICAL, controller_group, reps=200)
    bands = out["by_speed_band"]
    assert list(bands) == ["40-55", "60-75", "80-100"]
    assert bands["40-55"]["ppo_service"]["passages"] == 8
    g70 = (1.5 + 70.0 / 200.0) / SCALE
    assert bands["60-75"]["ppo_service"]["normalized_score"]["iqm"] == pytest.approx(g70)
    low = bands["40-55"]["ppo_service"]
    assert low["passages_below_passive"] == 4
    assert low["probability_of_improvement"]["passive"]["value"] == pytest.approx(0.75)
    text = format_task_table(out, "40-55")
    assert "| ppo_service |" in text and "4/8" in text


def test_refusals():
    rows = [r for r in synthetic_rows() if r["controller"] in ("passive", "ppo_service_s0")]
    with pytest.raises(ValueError, match="classical controller besides passive"):
        task_summary(rows, CLASSICAL, controller_group, reps=10)
    rows = [r for r in synthetic_rows() if r["controller"] != "passive"]
    with pytest.raises(ValueError, match="passive passages"):
        task_summary(rows, CLASSICAL, controller_group, reps=10)
    rows = synthetic_rows()[:-1]
    with pytest.raises(ValueError, match="do not cover every passage"):
        task_summary(rows, CLASSICAL, controller_group, reps=10)


def test_reward_term_changes_are_the_paired_differences_from_passive():
    """Terms with known per-passage values: the skyhook lowers the car-body term by exactly
    0.4 on every passage (interval [-0.4, -0.4]), leaves the Q/P term equal to passive's
    (change 0, interval [0, 0]) and adds effort; the learned group's change is the mean
    over its two runs."""
    from agents.task_stats import format_term_table

    rows = synthetic_rows()
    for r in rows:
        v = r["speed_kmh"] / 100.0 + 0.05 * r["seed"]
        acc = {"passive": 2.0 + v, "skyhook": 1.6 + v, "lqg": 1.9 + v,
               "ppo_service_s0": 1.0 + v, "ppo_service_s1": 2.2 + v}[r["controller"]]
        r.update(term_carbody_acc=acc, term_qp=0.5 + v,
                 term_effort=0.0 if r["controller"] == "passive" else 0.3)
    out = task_summary(rows, CLASSICAL, controller_group, reps=300)
    terms = out["reward_terms"]
    assert set(terms) == {"passive", "skyhook", "lqg", "ppo_service"}
    sky = terms["skyhook"]
    assert sky["carbody_acc"]["change"] == pytest.approx(-0.4)
    assert sky["carbody_acc"]["ci95"] == pytest.approx([-0.4, -0.4])
    assert sky["qp"]["change"] == 0.0 and sky["qp"]["ci95"] == [0.0, 0.0]
    assert sky["effort"]["change"] == pytest.approx(0.3)
    assert terms["ppo_service"]["carbody_acc"]["change"] == pytest.approx(-0.4)  # -1, +0.2
    mean_v = np.mean([s / 100.0 + 0.05 * k for k in (1, 2, 3, 4) for s in SPEEDS])
    assert terms["passive"]["carbody_acc"]["mean"] == pytest.approx(2.0 + mean_v)
    table = format_term_table(out)
    assert "| skyhook | -0.4 [-0.4, -0.4] | +0 [+0, +0] | +0.3 [+0.3, +0.3] |" in table
