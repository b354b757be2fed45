"""agents.evaluate --task: the task's passages, its gains and the preview in the specs,
the task statistics beside each controller's."""

import argparse

from agents.controllers import TASK_GAINS
from agents.evaluate import (
    add_task_statistics,
    build_controller,
    controller_specs,
    passages_of,
    scenario,
)
from agents.rollout import make_env
from limenv.env.tasks import TASKS


def test_task_passages_specs_and_gains():
    args = argparse.Namespace(task="service", seeds=None, speeds=[70.0], loads=None)
    passages_of(args)
    t = TASKS["service"]
    assert args.seeds == list(t.eval_seeds) and args.loads == ["AW2"] and args.speeds == [70.0]
    plain = argparse.Namespace(task=None, seeds=None, speeds=None, loads=None)
    passages_of(plain)
    assert plain.seeds == [20000, 20001, 20002] and plain.loads == ["AW2", "AW0"]
    kwargs = scenario([], {"n_modes": 4}, "service")
    assert kwargs == {"task": "service", "control": "suspension", "n_modes": 4}
    specs = controller_specs(kwargs, [], "best", None, "service")
    assert specs == {name: ("classical", name, "service")
                     for name in ("passive", "skyhook", "lqg", "preview")}
    assert "preview" not in controller_specs(kwargs, [], "best", None)
    env = make_env(kwargs, 70.0, "AW2")
    sky = build_controller(specs["skyhook"], env)
    assert sky.c_vertical == TASK_GAINS["service"]["skyhook"]["c_vertical"]
    assert build_controller(("classical", "skyhook"), env).c_vertical == 240e3


def test_the_json_gains_normalised_scores_and_probabilities_per_controller():
    from test_agents_task_stats import synthetic_rows

    rows = synthetic_rows()
    summary = {"controllers": {name: {} for name in ("passive", "skyhook", "lqg",
                                                     "ppo_service")}}
    add_task_statistics(summary, rows, "service")
    assert summary["task"]["name"] == "service" and summary["task"]["reference"] == "skyhook"
    ppo = summary["controllers"]["ppo_service"]
    assert set(ppo["probability_of_improvement"]) == {"passive", "skyhook", "lqg"}
    assert ppo["normalized_score"]["iqm"] == summary["task"]["controllers"]["ppo_service"][
        "normalized_score"]["iqm"]
    bad = [r for r in rows if r["controller"] in ("passive", "lqg")]
    for r in bad:
        if r["controller"] == "lqg":
            r["return"] -= 10.0  # the only classical controller loses to passive
    summary = {"controllers": {"passive": {}, "lqg": {}}}
    add_task_statistics(summary, bad, "service")
    assert "mean improvement" in summary["task"]["error"]
    assert "normalized_score" not in summary["controllers"]["lqg"]
