"""The benchmark's statistics on a task's held-out passages (``agents.evaluate --task``).

Every controller runs the same passages (seed, speed, load), which pairs them:

- normalised score per passage: ``(R - R_passive) / s``, 0 is passive's return on that
  passage, ``s`` the reference's mean improvement over passive on the task's passages,
  the reference being the best classical controller of the task (highest mean return
  among the classical and model-based controllers, passive aside; its scores average 1
  over the task). One scale for the task: on the service task no classical controller
  beats passive on average at 85-90 km/h, where a per-passage or per-speed scale would
  be undefined; the speed bands show where the reference stands below 1. The IQM over
  the runs x passages with a 95 % paired passage-bootstrap interval;
- against each baseline (every classical controller, passive included, but itself): the
  mean paired difference of the normalised scores, the difference of their IQMs and
  rliable's probability of improvement, each with its interval (``agents.stats``,
  ``PAIRED_REPS`` resamples of the passages, the same for every controller);
- the actuator effort (RMS force, mean squared action) and the passages that failed or
  scored below passive (the admissibility rule of ``agents.tune``, applied alike to
  every controller);
- all of it pooled and per speed band (``agents.stats.SPEED_BANDS``);
- per reward term (``term_<k>`` of the passage rows: each term summed over the episode,
  unweighted, ``limenv.env.reward.TERMS``): its mean and the mean paired change against
  passive with its 95 % interval (``reward_terms``), i.e. which terms a controller moves
  on the task and by how much (a term whose interval holds 0 it does not move).

A run is one training seed's run folder of a learned controller (its group,
``controller_group``) or the one run of a classical controller.
"""

from __future__ import annotations

import numpy as np

from agents.stats import (
    PAIRED_REPS,
    batch_iqm,
    batch_mean,
    normalized_scores,
    paired_comparison,
    paired_intervals,
    speed_band,
)

EFFORT = ("actuator_force_rms_kN", "action_ms")
TERM_PREFIX = "term_"  # the passage rows' reward-term columns (agents.rollout.passage)


def _key(row: dict) -> tuple:
    return int(row["seed"]), float(row["speed_kmh"]), str(row["load"])


def passage_table(rows: list[dict], column: str, group_of) -> tuple[list, dict]:
    """The passages (sorted) and per group a (runs, passages) matrix of ``column``; a
    group whose runs miss a passage is a ``ValueError``."""
    passages = sorted({_key(r) for r in rows})
    where = {k: i for i, k in enumerate(passages)}
    runs: dict[str, dict[str, np.ndarray]] = {}
    for r in rows:
        mat = runs.setdefault(group_of(r["controller"]), {}).setdefault(
            r["controller"], np.full(len(passages), np.nan))
        mat[where[_key(r)]] = r[column]
    out = {}
    for group, members in runs.items():
        m = np.array(list(members.values()))
        if np.isnan(m).any():
            raise ValueError(f"the runs of {group!r} do not cover every passage")
        out[group] = m
    return passages, out


def reference_controller(returns: dict[str, np.ndarray], classical) -> str:
    """The best classical controller: the highest mean return, passive aside."""
    cands = [g for g in returns if g in classical and g != "passive"]
    if not cands:
        raise ValueError("the normalised score needs a classical controller besides passive "
                         f"(known: {', '.join(sorted(classical))})")
    return max(cands, key=lambda g: float(returns[g].mean()))


def _block(cols: np.ndarray, returns, scores, effort, baselines, reps) -> dict:
    out = {}
    for group, s in scores.items():
        s = s[:, cols]
        est = paired_intervals({"iqm": batch_iqm, "mean": batch_mean}, (s,), reps)
        below = returns[group][:, cols] < returns["passive"][:, cols]
        entry = {"normalized_score": {"iqm": est["iqm"]["value"],
                                      "ci95": [est["iqm"]["ci_low"], est["iqm"]["ci_high"]],
                                      "mean": est["mean"]["value"],
                                      "mean_ci95": [est["mean"]["ci_low"],
                                                    est["mean"]["ci_high"]],
                                      "worst": float(s.min())},
                 "passages": int(cols.size), "runs": int(s.shape[0]),
                 "passages_below_passive": int(below.any(axis=0).sum()),
                 **{k: float(effort[k][group][:, cols].mean()) for k in EFFORT}}
        poi, diff = {}, {}
        for base in baselines:
            if base == group:
                continue
            cmp = paired_comparison(s, scores[base][:, cols], reps)
            p = cmp.pop("probability_of_improvement")
            poi[base] = {"value": p["value"], "ci95": [p["ci_low"], p["ci_high"]]}
            diff[base] = {k: {"value": v["value"], "ci95": [v["ci_low"], v["ci_high"]]}
                          for k, v in cmp.items()}
        entry["probability_of_improvement"] = poi
        entry["paired_difference"] = diff
        out[group] = entry
    return out


def reward_term_changes(rows: list[dict], group_of, reps: int = PAIRED_REPS) -> dict:
    """Per group and reward term (the rows' ``term_<k>`` columns): ``mean`` over its runs x
    passages and ``change``, the mean paired difference from passive on the same passages
    with its 95 % passage-bootstrap interval (``ci95``)."""
    terms = [k[len(TERM_PREFIX):] for k in rows[0] if k.startswith(TERM_PREFIX)]
    tables = {t: passage_table(rows, TERM_PREFIX + t, group_of)[1] for t in terms}
    out: dict[str, dict] = {}
    for t, mats in tables.items():
        if "passive" not in mats:
            raise ValueError("the reward-term changes need the passive passages")
        base = mats["passive"].mean(axis=0)
        for group, m in mats.items():
            est = paired_intervals({"mean": batch_mean}, (m - base,), reps)["mean"]
            out.setdefault(group, {})[t] = {"mean": float(m.mean()), "change": est["value"],
                                            "ci95": [est["ci_low"], est["ci_high"]]}
    return out


def format_term_table(summary: dict) -> str:
    """Markdown table: per controller and reward term the mean change from passive [95 %
    interval] (the term summed over a passage, unweighted)."""
    terms = summary["reward_terms"]
    names = list(next(iter(terms.values())))
    lines = ["| controller | " + " | ".join(names) + " |",
             "|---|" + "---:|" * len(names)]
    for group, entry in terms.items():
        if group == "passive":
            continue
        cells = [f"{e['change']:+.3g} [{e['ci95'][0]:+.3g}, {e['ci95'][1]:+.3g}]"
                 for e in (entry[n] for n in names)]
        lines.append(f"| {group} | " + " | ".join(cells) + " |")
    passive = terms["passive"]
    lines.append("| passive (mean) | " + " | ".join(f"{passive[n]['mean']:.3g}" for n in names)
                 + " |")
    return "\n".join(lines)


def task_summary(rows: list[dict], classical, group_of, reps: int = PAIRED_REPS) -> dict:
    """The task statistics of the passage rows of ``agents.evaluate.run_passages``
    (module docstring): ``reference``, ``controllers`` (pooled) and ``by_speed_band``.
    ``classical``: the names of the classical controllers; ``group_of``: a controller
    name's group."""
    passages, returns = passage_table(rows, "return", group_of)
    if "passive" not in returns:
        raise ValueError("the normalised score needs the passive passages")
    failed = passage_table(rows, "terminated", group_of)[1]
    effort = {k: passage_table(rows, k, group_of)[1] for k in EFFORT}
    ref = reference_controller(returns, classical)
    cases = ["task"] * len(passages)  # one scale over the task's passages
    scores = {g: normalized_scores(m, returns["passive"][0], returns[ref][0], cases)
              for g, m in returns.items()}
    baselines = [g for g in returns if g in classical]
    out = {"reference": ref, "baselines": baselines, "bootstrap_resamples": reps,
           "passages": len(passages),
           "controllers": _block(np.arange(len(passages)), returns, scores, effort,
                                 baselines, reps),
           "by_speed_band": {}}
    if any(k.startswith(TERM_PREFIX) for k in rows[0]):
        out["reward_terms"] = reward_term_changes(rows, group_of, reps)
    for g, entry in out["controllers"].items():
        entry["failed_passages"] = int(np.asarray(failed[g], bool).any(axis=0).sum())
    bands = np.array([speed_band(p[1]) or "" for p in passages])
    for band in dict.fromkeys(b for b in bands if b):
        cols = np.flatnonzero(bands == band)
        out["by_speed_band"][band] = _block(cols, returns, scores, effort, baselines, reps)
    return out


def format_task_table(summary: dict, band: str | None = None) -> str:
    """Markdown table: per controller the normalised IQM [CI], the probability of
    improvement over the reference, the passages below passive and the effort."""
    block = summary["controllers"] if band is None else summary["by_speed_band"][band]
    ref = summary["reference"]
    lines = [f"| controller | normalised IQM [95 % CI] | P(improvement) over {ref} | "
             "below passive | force RMS [kN] | mean sq. action |",
             "|---|---:|---:|---:|---:|---:|"]
    for name, e in block.items():
        ns = e["normalized_score"]
        poi = e["probability_of_improvement"].get(ref)
        cell = "" if poi is None else f"{poi['value']:.3f} [{poi['ci95'][0]:.3f}, " \
                                      f"{poi['ci95'][1]:.3f}]"
        lines.append(f"| {name} | {ns['iqm']:.3f} [{ns['ci95'][0]:.3f}, {ns['ci95'][1]:.3f}] "
                     f"| {cell} | {e['passages_below_passive']}/{e['passages']} | "
                     f"{e['actuator_force_rms_kN']:.3g} | {e['action_ms']:.3g} |")
    return "\n".join(lines)
