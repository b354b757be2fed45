"""Aggregate statistics of multi-seed results as RL papers report them.

Following Agarwal et al. (2021), "Deep reinforcement learning at the edge of the
statistical precipice" (NeurIPS; the ``rliable`` library's definitions):

- ``iqm``: the interquartile mean, the mean of the middle 50 % of all scores (runs x
  tasks pooled), ``scipy.stats.trim_mean(scores, 0.25)``;
- ``stratified_bootstrap_ci``: the percentile confidence interval of a statistic over
  resamples that redraw the runs within each task (stratum) with replacement;
- ``performance_profile``: the fraction of runs whose score exceeds each threshold tau,
  with its stratified-bootstrap interval (rliable's score distribution).

Scores are arrays ``(n_runs, n_tasks)``: here runs are training seeds (or evaluation
seeds for a classical controller) and tasks the held-out (speed, load) cases. ``rliable``
itself pulls pandas, seaborn and arch; these few functions keep the same definitions.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.stats import trim_mean

BOOTSTRAP_REPS = 2000  # resamples of an interval (rliable's performance-profile default)
CONFIDENCE = 0.95


def _scores(scores) -> np.ndarray:
    s = np.asarray(scores, dtype=np.float64)
    if s.ndim == 1:
        s = s[:, None]
    if s.ndim != 2 or s.size == 0:
        raise ValueError(f"scores must be a non-empty array (n_runs, n_tasks), got shape {s.shape}")
    if not np.all(np.isfinite(s)):
        raise ValueError("scores must be finite")
    return s


def iqm(scores) -> float:
    """Interquartile mean of all scores (runs x tasks pooled)."""
    return float(trim_mean(_scores(scores), proportiontocut=0.25, axis=None))


def mean(scores) -> float:
    return float(np.mean(_scores(scores)))


def stratified_resamples(n_runs: int, n_tasks: int, reps: int,
                         rng: np.random.Generator) -> np.ndarray:
    """(reps, n_runs, n_tasks) run indices: each task's runs redrawn with replacement."""
    return rng.integers(0, n_runs, size=(reps, n_runs, n_tasks))


def stratified_bootstrap_ci(scores, statistic: Callable[[np.ndarray], float] = iqm,
                            reps: int = BOOTSTRAP_REPS, confidence: float = CONFIDENCE,
                            seed: int = 0) -> tuple[float, float]:
    """Percentile interval of ``statistic`` over stratified bootstrap resamples."""
    s = _scores(scores)
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    if reps < 1:
        raise ValueError(f"reps must be >= 1, got {reps!r}")
    n_runs, n_tasks = s.shape
    idx = stratified_resamples(n_runs, n_tasks, reps, np.random.default_rng(seed))
    cols = np.arange(n_tasks)
    values = np.array([statistic(s[i, cols]) for i in idx])
    alpha = 0.5 * (1.0 - confidence)
    lo, hi = np.quantile(values, [alpha, 1.0 - alpha])
    return float(lo), float(hi)


def interval_estimate(scores, statistic: Callable[[np.ndarray], float] = iqm,
                      reps: int = BOOTSTRAP_REPS, confidence: float = CONFIDENCE,
                      seed: int = 0) -> dict[str, float]:
    """``{"value", "ci_low", "ci_high"}``: the statistic and its stratified-bootstrap
    interval (the interval is the point itself where there is a single run)."""
    s = _scores(scores)
    value = float(statistic(s))
    if s.shape[0] < 2:
        return {"value": value, "ci_low": value, "ci_high": value}
    lo, hi = stratified_bootstrap_ci(s, statistic, reps, confidence, seed)
    return {"value": value, "ci_low": lo, "ci_high": hi}


def score_distribution(scores, taus) -> np.ndarray:
    """Fraction of all scores above each threshold: rliable's performance profile."""
    s = _scores(scores)
    return np.array([np.mean(s > t) for t in np.asarray(taus, dtype=np.float64)])


def performance_profile(scores, taus, reps: int = BOOTSTRAP_REPS,
                        confidence: float = CONFIDENCE, seed: int = 0):
    """(profile, low, high) at ``taus``: the score distribution and its pointwise
    stratified-bootstrap interval."""
    s = _scores(scores)
    taus = np.asarray(taus, dtype=np.float64)
    profile = score_distribution(s, taus)
    if s.shape[0] < 2:
        return profile, profile.copy(), profile.copy()
    idx = stratified_resamples(*s.shape, reps, np.random.default_rng(seed))
    cols = np.arange(s.shape[1])
    boot = np.array([score_distribution(s[i, cols], taus) for i in idx])
    alpha = 0.5 * (1.0 - confidence)
    lo, hi = np.quantile(boot, [alpha, 1.0 - alpha], axis=0)
    return profile, lo, hi


def plot_performance_profiles(profiles: dict[str, np.ndarray], taus, path,
                              xlabel: str = "score tau", title: str = ""):
    """Performance-profile figure: per controller the fraction of runs above tau with its
    interval band (``profiles``: name -> the ``performance_profile`` triple)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.8))
    for name, (p, lo, hi) in profiles.items():
        line, = ax.plot(taus, p, label=name)
        ax.fill_between(taus, lo, hi, color=line.get_color(), alpha=0.2)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("fraction of runs with score > tau")
    ax.set_ylim(-0.02, 1.02)
    if title:
        ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


# -- paired statistics over passages (the benchmark's tasks) ------------------------------

PAIRED_REPS = 50_000  # resamples of a paired interval (rliable's default for its intervals)
RESAMPLE_CHUNK = 2_000  # resamples drawn and evaluated at a time (memory)


def normalized_scores(scores, passive, reference, cases=None) -> np.ndarray:
    """Per passage ``(score - passive) / scale``: 0 is passive's return on that passage;
    ``scale`` is the reference's improvement over passive, ``reference - passive``, on
    the passage itself (``cases`` None: the reference scores 1 on every passage) or
    averaged over the passages of its case (``cases``: a label per passage, e.g. its
    speed: the reference's scores average 1 over every case, and a passage where it
    happens to tie passive does not blow the scale up). ``scores`` (n_runs, n_passages) or
    (n_passages,), ``passive`` and ``reference`` (n_passages,) (one run each). The
    normalisation is undefined where the reference does not beat passive: a
    ``ValueError`` names the first such passage or case."""
    s = _scores(scores).T if np.ndim(scores) == 1 else _scores(scores)
    p = _scores(passive)[:, 0]
    r = _scores(reference)[:, 0]
    if not (p.shape == r.shape == (s.shape[1],)):
        raise ValueError(f"passive and reference must have one return per passage "
                         f"({s.shape[1]}), got shapes {p.shape} and {r.shape}")
    gap = r - p
    if cases is None:
        bad = np.flatnonzero(gap <= 0.0)
        if bad.size:
            raise ValueError(f"reference must beat passive on every passage to normalise "
                             f"by it; passage {bad[0]}: reference {r[bad[0]]!r}, passive "
                             f"{p[bad[0]]!r} ({bad.size} such passages)")
        return (s - p) / gap
    labels = list(cases)
    if len(labels) != s.shape[1]:
        raise ValueError(f"cases must give one label per passage ({s.shape[1]}), got "
                         f"{len(labels)}")
    scale = np.empty_like(gap)
    for case in dict.fromkeys(labels):
        sel = np.array([c == case for c in labels])
        scale[sel] = gap[sel].mean()
        if not scale[sel][0] > 0.0:
            raise ValueError(f"reference must beat passive on average over every case to "
                             f"normalise by it; case {case!r}: mean improvement "
                             f"{scale[sel][0]!r} over {int(sel.sum())} passages")
    return (s - p) / scale


def improvement_fraction(x, y) -> np.ndarray:
    """Per task (column) ``P(X > Y)`` estimated over every pair of a run of X and a run
    of Y: the Mann-Whitney U statistic over ``n_x n_y``, a tie counting 1/2 (rliable's
    ``probability_of_improvement`` before its mean over the tasks). ``x`` (n_x, M),
    ``y`` (n_y, M)."""
    x, y = _scores(x), _scores(y)
    if x.shape[1] != y.shape[1]:
        raise ValueError(f"x and y must have the same passages (columns), got {x.shape[1]} "
                         f"and {y.shape[1]}")
    diff = x[:, None, :] - y[None, :, :]
    return np.mean((diff > 0) + 0.5 * (diff == 0), axis=(0, 1))


def probability_of_improvement(x, y) -> float:
    """rliable's probability of improvement of X over Y: the mean over the tasks
    (here passages, which pair the runs) of ``improvement_fraction``."""
    return float(np.mean(improvement_fraction(x, y)))


def passage_resamples(n: int, reps: int, seed: int = 0):
    """Chunks of (k, n) passage indices, ``reps`` resamples in all, each drawing the ``n``
    passages with replacement."""
    rng = np.random.default_rng(seed)
    done = 0
    while done < reps:
        k = min(RESAMPLE_CHUNK, reps - done)
        yield rng.integers(0, n, size=(k, n))
        done += k


def batch_iqm(s: np.ndarray) -> np.ndarray:
    """IQM of each resample of (k, n_runs, n): runs x passages pooled."""
    return trim_mean(s.reshape(s.shape[0], -1), proportiontocut=0.25, axis=1)


def batch_mean(s: np.ndarray) -> np.ndarray:
    return s.reshape(s.shape[0], -1).mean(axis=1)


def paired_intervals(statistics: dict[str, Callable[..., np.ndarray]], arrays,
                     reps: int = PAIRED_REPS, confidence: float = CONFIDENCE,
                     seed: int = 0) -> dict[str, dict[str, float]]:
    """Per named statistic ``{"value", "ci_low", "ci_high"}``: its value over the passages
    (columns) of ``arrays`` ((n_runs_i, n) each, the same n passages) and its percentile
    interval over ``reps`` bootstrap resamples that redraw the passages with replacement,
    the same passages for every array (paired) and every statistic. ``statistic(*batches)``
    takes (k, n_runs_i, n) arrays and returns k values."""
    mats = [_scores(a) for a in arrays]
    n = mats[0].shape[1]
    if any(m.shape[1] != n for m in mats):
        raise ValueError(f"every array must hold the same passages (columns), got "
                         f"{[m.shape[1] for m in mats]}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    if not (isinstance(reps, int) and reps >= 1):
        raise ValueError(f"reps must be an integer >= 1, got {reps!r}")
    values: dict[str, list] = {name: [] for name in statistics}
    for idx in passage_resamples(n, reps, seed):
        batch = [m[:, idx].transpose(1, 0, 2) for m in mats]
        for name, stat in statistics.items():
            values[name].append(stat(*batch))
    alpha = 0.5 * (1.0 - confidence)
    out = {}
    for name, stat in statistics.items():
        lo, hi = np.quantile(np.concatenate(values[name]), [alpha, 1.0 - alpha])
        out[name] = {"value": float(stat(*(m[None] for m in mats))[0]),
                     "ci_low": float(lo), "ci_high": float(hi)}
    return out


def paired_interval(statistic: Callable[..., np.ndarray], arrays, reps: int = PAIRED_REPS,
                    confidence: float = CONFIDENCE, seed: int = 0) -> dict[str, float]:
    """``paired_intervals`` of one statistic."""
    return paired_intervals({"s": statistic}, arrays, reps, confidence, seed)["s"]


def _poi_batch(a, b, p):
    return batch_mean(p)


def paired_comparison(x, y, reps: int = PAIRED_REPS, confidence: float = CONFIDENCE,
                      seed: int = 0) -> dict[str, dict[str, float]]:
    """X against the baseline Y on the same passages ((n_x, n), (n_y, n); normalised
    scores): ``mean_difference`` (the mean over the passages of X's mean minus Y's mean on
    each), ``iqm_difference`` (IQM of X minus IQM of Y) and
    ``probability_of_improvement``, each with its paired passage-bootstrap interval (the
    same resamples for all three)."""
    p = improvement_fraction(x, y)[None, :]
    return paired_intervals(
        {"mean_difference": lambda a, b, _: batch_mean(a) - batch_mean(b),
         "iqm_difference": lambda a, b, _: batch_iqm(a) - batch_iqm(b),
         "probability_of_improvement": _poi_batch}, (x, y, p), reps, confidence, seed)


SPEED_BANDS = {"40-55": (40.0, 55.0), "60-75": (60.0, 75.0), "80-100": (80.0, 100.0)}
# [km/h], closed intervals


def speed_band(speed_kmh: float) -> str | None:
    """The name of the band of ``SPEED_BANDS`` holding the speed (None: in none)."""
    for name, (lo, hi) in SPEED_BANDS.items():
        if lo <= speed_kmh <= hi:
            return name
    return None
