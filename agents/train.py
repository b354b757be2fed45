"""Train a stable-baselines3 agent on LimBridge-v0.

    python -m agents.train --algo ppo --control suspension
    python -m agents.train --algo sac --control suspension --total-timesteps 200000
    python -m agents.train --algo ppo --control suspension --residual skyhook
    python -m agents.train --algo ppo --control suspension --task service
    python -m agents.train --resume logs/ppo_suspension_s0_20250101-120000

Hyperparameters come from ``agents/hyperparams/<algo>.yml`` under ``LimBridge-v0`` and the
control mode; ``--env-kwargs`` (JSON) updates the scenario there. Training runs on the
native vector environment (``limenv.env.sb3.LimBridgeSB3VecEnv``); every ``--eval-freq``
environment steps the deterministic policy runs one passage on each held-out irregularity
seed ``eval_seed + i`` (training draws its irregularities from the streams of the seeds
``seed + i``), next to passive and skyhook on the same passages.

Run folder ``logs/<algo>_<control>_s<seed>_<time>/``: ``config.json`` (resolved
hyperparameters, scenario, observation layout), ``args.json``, ``command.txt`` (one line
per start or resume), ``model.zip`` + ``vecnormalize.pkl`` (latest, for resuming),
``best_model.zip`` + ``best_vecnormalize.pkl`` (best held-out return),
``replay_buffer.pkl`` (off-policy algorithms), ``learning_curve.csv`` and ``.png``.

Threads: the environment steps in the main process between the learner's updates, so the
two never compete; torch gets ``--num-threads`` (1: on two cores a second torch thread
gains nothing for these small networks and the other core stays free).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import shlex
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
import yaml
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecFrameStack, VecMonitor, VecNormalize

from agents.controllers import Passive, Skyhook, _env_parts, task_gains
from agents.policy import ALGOS, ResidualAction, VelocityObservation, read_config
from limenv.env import CONTROL_MODES
from limenv.env.sb3 import LimBridgeSB3VecEnv

ENV_ID = "LimBridge-v0"
HYPERPARAMS = Path(__file__).parent / "hyperparams"
CURVE_FIELDS = ("timesteps", "wall_s", "eval_return_mean", "eval_return_std",
                "eval_carbody_acc_mean", "train_return_mean", "passive_return_mean",
                "skyhook_return_mean")
# keys of a YAML entry that are not keyword arguments of the algorithm
META_KEYS = ("n_timesteps", "policy", "n_envs", "normalize", "velocity_estimate", "residual",
             "env_kwargs", "noise_type", "noise_std", "frame_stack")
ACTIVATIONS = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU, "elu": torch.nn.ELU}


def _opt(default, text: str, choices: tuple | None = None):
    """A field of ``Args``: its default and the command line's help (and choices)."""
    meta = {"help": text, "choices": choices}
    if isinstance(default, dict):
        return field(default_factory=dict, metadata=meta)
    return field(default=default, metadata=meta)


@dataclass
class Args:
    algo: str = _opt("ppo", "algorithm", tuple(ALGOS))
    control: str = _opt("suspension", "what the policy commands", tuple(CONTROL_MODES))
    total_timesteps: int | None = _opt(None, "environment steps in all (default: n_timesteps "
                                       "of the YAML entry); with --resume the new total")
    seed: int = _opt(0, "training seed (networks and the irregularity streams)")
    n_envs: int | None = _opt(None, "environments stepped together (default: n_envs of the "
                              "YAML entry)")
    task: str | None = _opt(None, "a task of limenv.env.tasks ('nominal', 'service'): its "
                            "scenario replaces the YAML entry's env_kwargs (--env-kwargs "
                            "still override it), its gains the residual's skyhook's")
    env_kwargs: dict = _opt({}, 'scenario keyword arguments of LimBridge-v0 as a JSON object, '
                            'updating the YAML entry\'s env_kwargs, e.g. \'{"n_cars": 2}\'')
    residual: str | None = _opt(None, "the policy's action is added to this controller's "
                                "(default: none, or the YAML entry's)", ("skyhook",))
    frame_stack: int | None = _opt(None, "observations stacked (VecFrameStack; default: the "
                                   "YAML entry's, else 1)")
    hyperparams: str | None = _opt(None, "YAML file of hyperparameters (default: "
                                   "agents/hyperparams/<algo>.yml)")
    eval_freq: int = _opt(50_000, "environment steps between held-out evaluations")
    n_eval_episodes: int = _opt(8, "held-out passages per evaluation (one per seed)")
    eval_seed: int = _opt(10_000, "first held-out irregularity seed")
    log_dir: str = _opt("logs", "parent folder of the run folder")
    run_name: str | None = _opt(None, "run folder name (default: "
                                "<algo>_<control>_s<seed>_<time>)")
    resume: str | None = _opt(None, "run folder to continue (its config; the other options "
                              "but --total-timesteps, --num-threads, --progress-bar and "
                              "--verbose are ignored)")
    num_threads: int = _opt(1, "torch threads")
    progress_bar: bool = _opt(True, "show a progress bar")
    verbose: int = _opt(0, "SB3 verbosity (0, 1 or 2)", (0, 1, 2))


# the integer options that must be at least 1 (None where the YAML entry decides)
POSITIVE = ("total_timesteps", "n_envs", "frame_stack", "eval_freq", "n_eval_episodes",
            "num_threads")


class UsageError(ValueError):
    """A bad input of the command line (or of ``Args``), found before anything is created."""


class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """The module docstring as it is, and every option's default (where its help does not
    already say what None means)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if action.default is None or "default" in text or action.default is argparse.SUPPRESS:
            return text
        return f"{text} (default: %(default)s)"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):
        """One line on stderr, status 2 (argparse adds the whole usage)."""
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def _json_object(text: str) -> dict:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not JSON ({exc}): {text!r}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"must be a JSON object, e.g. '{{\"n_cars\": 2}}', "
                                         f"got {text!r}")
    return value


def parse_args(argv=None) -> Args:
    p = _Parser(prog="python -m agents.train", description=__doc__,
                formatter_class=_HelpFormatter)
    for f in dataclasses.fields(Args):
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
        meta = {"help": f.metadata["help"], "default": default}
        if f.metadata["choices"] is not None:
            meta["choices"] = f.metadata["choices"]
        if f.type == "bool":
            p.add_argument(_flag(f.name), action=argparse.BooleanOptionalAction, **meta)
        elif f.name == "env_kwargs":
            p.add_argument(_flag(f.name), type=_json_object, metavar="JSON", **meta)
        else:
            kind = {"int": int, "int | None": int, "str": str, "str | None": str}[f.type]
            p.add_argument(_flag(f.name), type=kind, **meta)
    args = Args(**vars(p.parse_args(argv)))
    try:
        check_args(args)
    except UsageError as exc:
        p.error(str(exc))
    return args


def check_args(args: Args) -> None:
    """Refuse (UsageError naming the option) what ``parse_args`` lets through or a caller of
    ``train`` built: choices, counts below 1, a run folder to resume that is not one."""
    for name in ("algo", "control", "residual", "verbose"):
        value, choices = getattr(args, name), Args.__dataclass_fields__[name].metadata["choices"]
        if value is not None and value not in choices:
            raise UsageError(f"{_flag(name)} must be one of "
                             f"{', '.join(map(str, choices))}, got {value!r}")
    for name in POSITIVE:
        value = getattr(args, name)
        if value is not None and (not isinstance(value, int) or value < 1):
            raise UsageError(f"{_flag(name)} must be an integer >= 1, got {value!r}")
    if not isinstance(args.env_kwargs, dict):
        raise UsageError(f"--env-kwargs must be a JSON object, got {args.env_kwargs!r}")
    if args.task is not None:
        from limenv.env.tasks import get_task

        try:
            get_task(args.task)
        except ValueError as exc:
            raise UsageError(f"--task: {exc}") from None
    if args.hyperparams is not None and not Path(args.hyperparams).is_file():
        raise UsageError(f"--hyperparams: no file {args.hyperparams!r}")
    if args.resume is not None:
        run = Path(args.resume)
        if not run.is_dir():
            raise UsageError(f"--resume: no run folder {args.resume!r}")
        missing = [n for n in ("config.json", "model.zip") if not (run / n).is_file()]
        if missing:
            raise UsageError(f"--resume: {args.resume!r} holds no {' and no '.join(missing)}"
                             " (not a run folder of agents.train, or one that has saved no "
                             "checkpoint yet)")


def load_hyperparams(args: Args) -> dict:
    """The YAML entry of (env id, control mode), with the command line's overrides."""
    path = Path(args.hyperparams) if args.hyperparams else HYPERPARAMS / f"{args.algo}.yml"
    with open(path) as fh:
        table = yaml.safe_load(fh)
    try:
        hp = dict(table[ENV_ID][args.control])
    except (KeyError, TypeError):
        raise UsageError(f"--hyperparams: {path} has no entry {ENV_ID} / {args.control}"
                         ) from None
    own = hp.get("env_kwargs", {}) if args.task is None else {"task": args.task}
    hp["env_kwargs"] = {**own, **args.env_kwargs, "control": args.control}
    if args.n_envs is not None:
        hp["n_envs"] = args.n_envs
    if args.residual is not None:
        hp["residual"] = args.residual
    if args.total_timesteps is not None:
        hp["n_timesteps"] = args.total_timesteps
    if args.frame_stack is not None:
        hp["frame_stack"] = args.frame_stack
    return hp


def env_kwargs_of(hp: dict) -> dict:
    """Scenario keyword arguments (YAML lists -> tuples, which EnvConfig takes)."""
    return {k: tuple(v) if isinstance(v, list) else v for k, v in hp["env_kwargs"].items()}


def skyhook_of(hp: dict, venv) -> Skyhook:
    """The skyhook of the run's task (``agents.controllers.TASK_GAINS``; the default gains
    without a task)."""
    return Skyhook.for_env(venv, **task_gains(hp["env_kwargs"].get("task"), "skyhook"))


def make_venv(hp: dict, n_envs: int):
    """The vector env of the scenario with the run's action and observation wrappers."""
    venv = LimBridgeSB3VecEnv(num_envs=n_envs, parallel=False, **env_kwargs_of(hp))
    if hp.get("residual") == "skyhook":
        venv = ResidualAction(venv, skyhook_of(hp, venv))
    if hp.get("velocity_estimate"):
        venv = VelocityObservation(venv)
    n_stack = int(hp.get("frame_stack") or 1)
    return VecFrameStack(venv, n_stack) if n_stack > 1 else venv


def linear_schedule(start: float):
    def schedule(progress_remaining: float) -> float:
        return progress_remaining * start
    return schedule


def algo_kwargs(hp: dict, n_action: int) -> dict:
    kw = {k: v for k, v in hp.items() if k not in META_KEYS}
    lr = kw.get("learning_rate")
    if isinstance(lr, str) and lr.startswith("lin_"):
        kw["learning_rate"] = linear_schedule(float(lr[4:]))
    pk = dict(kw.get("policy_kwargs", {}))
    if "activation_fn" in pk:
        pk["activation_fn"] = ACTIVATIONS[pk["activation_fn"]]
    kw["policy_kwargs"] = pk
    if hp.get("noise_type") == "normal":
        kw["action_noise"] = NormalActionNoise(np.zeros(n_action),
                                               hp["noise_std"] * np.ones(n_action))
    return kw


def run_heldout(venv, policy, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Return and car-body term sum of the first episode of each sub-environment after
    ``seed(seed)``; ``policy.predict`` with state and episode starts (SB3 or classical)."""
    n = venv.num_envs
    venv.seed(seed)
    obs = venv.reset()
    ret, comfort = np.zeros(n), np.zeros(n)
    live = np.ones(n, dtype=bool)
    state, starts = None, np.ones(n, dtype=bool)
    while live.any():
        action, state = policy.predict(obs, state=state, episode_start=starts,
                                       deterministic=True)
        obs, reward, done, infos = venv.step(action)
        ret[live] += reward[live]
        comfort[live] += np.array([infos[i]["reward_carbody_acc"] for i in range(n)])[live]
        live &= ~done
        starts = done
    return ret, comfort


class HeldOutEval(BaseCallback):
    """Evaluates on the held-out seeds, keeps the best model, checkpoints the latest,
    appends the learning curve."""

    def __init__(self, run: Path, hp: dict, args: Args, references: dict[str, float],
                 t0: float):
        super().__init__()
        self.run = run
        self.args = args
        self.references = references
        self.eval_env = make_venv(hp, args.n_eval_episodes)
        if _norm_flags(hp)["norm_obs"]:
            self.eval_env = VecNormalize(self.eval_env, training=False, norm_obs=True,
                                         norm_reward=False)
        self.best = -np.inf
        self.last = float("nan")
        self.last_timesteps = -1  # the steps of the last row of the learning curve
        self.eval_s = 0.0  # wall time spent in evaluations by this call [s]
        self.eval_cpu_s = 0.0  # and the CPU time of this process in them [s]
        self.next_eval = 0
        self.t0 = t0
        rows = _read_curve(run)
        if rows:  # resumed: keep the best and the last so far and count wall time on
            self.best = max(float(r["eval_return_mean"]) for r in rows)
            self.last = float(rows[-1]["eval_return_mean"])
            self.last_timesteps = int(rows[-1]["timesteps"])
            self.t0 = t0 - float(rows[-1]["wall_s"])

    def _on_training_start(self) -> None:
        self.next_eval = self.num_timesteps + self.args.eval_freq

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.next_eval:
            self.next_eval += self.args.eval_freq
            self.evaluate()
        return True

    def evaluate(self) -> None:
        start, cpu = time.time(), time.process_time()
        self._evaluate()
        self.eval_s += time.time() - start
        self.eval_cpu_s += time.process_time() - cpu

    def _evaluate(self) -> None:
        train_env = self.model.get_env()
        if isinstance(self.eval_env, VecNormalize):
            self.eval_env.obs_rms = train_env.obs_rms
        ret, comfort = run_heldout(self.eval_env, self.model, self.args.eval_seed)
        buf = [e["r"] for e in self.model.ep_info_buffer]
        row = {"timesteps": self.model.num_timesteps, "wall_s": round(time.time() - self.t0, 1),
               "eval_return_mean": float(ret.mean()), "eval_return_std": float(ret.std()),
               "eval_carbody_acc_mean": float(comfort.mean()),
               "train_return_mean": float(np.mean(buf)) if buf else float("nan"),
               "passive_return_mean": self.references["passive"],
               "skyhook_return_mean": self.references.get("skyhook", float("nan"))}
        _append_curve(self.run, row)
        self.last = row["eval_return_mean"]
        self.last_timesteps = row["timesteps"]
        save_checkpoint(self.model, self.run, "")
        if row["eval_return_mean"] > self.best:
            self.best = row["eval_return_mean"]
            save_checkpoint(self.model, self.run, "best_")
        if self.args.verbose or not self.args.progress_bar:
            print(f"[{self.model.num_timesteps}] held-out return {row['eval_return_mean']:.4f} "
                  f"(passive {row['passive_return_mean']:.4f}, "
                  f"skyhook {row['skyhook_return_mean']:.4f})", flush=True)


def _norm_flags(hp: dict) -> dict:
    """VecNormalize flags of the YAML ``normalize`` entry (true: observations and rewards)."""
    norm = hp.get("normalize") or {}
    if norm is True:
        norm = {"norm_obs": True, "norm_reward": True}
    return {"norm_obs": bool(norm.get("norm_obs", False)),
            "norm_reward": bool(norm.get("norm_reward", False))}


def _read_curve(run: Path) -> list[dict]:
    path = run / "learning_curve.csv"
    if not path.exists():
        return []
    with open(path) as fh:
        return list(csv.DictReader(fh))


def _append_curve(run: Path, row: dict) -> None:
    path = run / "learning_curve.csv"
    new = not path.exists()
    with open(path, "a", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=CURVE_FIELDS)
        if new:
            writer.writeheader()
        writer.writerow(row)


def plot_curve(run: Path) -> Path | None:
    rows = _read_curve(run)
    if not rows:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = [float(r["timesteps"]) for r in rows]
    fig, ax = plt.subplots(figsize=(6, 3.8))
    mean = np.array([float(r["eval_return_mean"]) for r in rows])
    std = np.array([float(r["eval_return_std"]) for r in rows])
    ax.plot(t, mean, "o-", label="trained (held-out seeds)")
    ax.fill_between(t, mean - std, mean + std, alpha=0.2)
    ax.plot(t, [float(r["train_return_mean"]) for r in rows], ".-", alpha=0.6,
            label="training episodes")
    ax.axhline(float(rows[-1]["passive_return_mean"]), color="k", ls="--", label="passive")
    sky = float(rows[-1]["skyhook_return_mean"])
    if np.isfinite(sky):
        ax.axhline(sky, color="g", ls=":", label="skyhook")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("episode return")
    ax.set_title(run.name, fontsize=8)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = run / "learning_curve.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def save_checkpoint(model, run: Path, prefix: str) -> None:
    model.save(run / f"{prefix}model.zip")
    venv = model.get_env()
    if isinstance(venv, VecNormalize):
        venv.save(str(run / f"{prefix}vecnormalize.pkl"))


def references(hp: dict, args: Args) -> dict[str, float]:
    """Mean held-out return of passive and skyhook (the curve's reference lines)."""
    venv = LimBridgeSB3VecEnv(num_envs=args.n_eval_episodes, parallel=False,
                              **env_kwargs_of(hp))
    out = {"passive": float(run_heldout(venv, Passive.for_env(venv), args.eval_seed)[0].mean())}
    cfg, _ = _env_parts(venv)
    if cfg.controls_suspension:
        out["skyhook"] = float(run_heldout(venv, skyhook_of(hp, venv),
                                           args.eval_seed)[0].mean())
    venv.close()
    return out


def plan_run(args: Args) -> tuple[Path, dict]:
    """The run folder and its config, new or the resumed one's; checks the scenario on a
    probe environment and creates nothing (UsageError for a bad input)."""
    check_args(args)
    if args.resume:
        run = Path(args.resume)
        config = read_config(run)
        if args.total_timesteps is not None:
            config["hyperparams"]["n_timesteps"] = args.total_timesteps
        return run, config
    hp = load_hyperparams(args)
    kind = args.control + ("_residual" if hp.get("residual") else "") + \
        (f"_{args.task}" if args.task else "")
    name = args.run_name or f"{args.algo}_{kind}_s{args.seed}_" \
                            f"{time.strftime('%Y%m%d-%H%M%S')}"
    run = Path(args.log_dir) / name
    if run.exists():
        raise UsageError(f"--run-name: the run folder {str(run)!r} exists already (continue it "
                         f"with --resume {run})")
    try:
        probe = LimBridgeSB3VecEnv(num_envs=1, parallel=False, **env_kwargs_of(hp))
    except (ValueError, TypeError) as exc:
        raise UsageError(f"--env-kwargs (over the YAML entry's env_kwargs): {exc}") from None
    cfg, labels = _env_parts(probe)
    residual = skyhook_of(hp, probe).params if hp.get("residual") == "skyhook" else None
    probe.close()
    config = {"env_id": ENV_ID, "algo": args.algo, "control": args.control,
              "seed": args.seed, "hyperparams": hp, "env_kwargs": hp["env_kwargs"],
              "velocity_estimate": bool(hp.get("velocity_estimate", False)),
              "residual": residual,
              "eval_seed": args.eval_seed, "n_eval_episodes": args.n_eval_episodes,
              "eval_freq": args.eval_freq,
              "observation": {"labels": list(labels), "n_cars": cfg.scenario.n_cars,
                              "ctrl_dt": cfg.ctrl_dt}}
    return run, config


def create_run(run: Path, config: dict, args: Args, command: str) -> None:
    """Write the run folder's config, arguments (a new run) and command line."""
    if not args.resume:
        try:
            run.mkdir(parents=True, exist_ok=False)
        except OSError as exc:
            raise UsageError(f"--log-dir: cannot create the run folder {str(run)!r} "
                             f"({exc.strerror})") from None
        with open(run / "args.json", "w") as fh:
            json.dump(dataclasses.asdict(args), fh, indent=2)
    with open(run / "config.json", "w") as fh:
        json.dump(config, fh, indent=2)
    with open(run / "command.txt", "a") as fh:
        fh.write(command + "\n")


def train(args: Args, command: str = "") -> Path:
    """Train (or resume) and return the run folder; ``command`` goes to command.txt.

    Every input is checked, the environments and the model built, before the run folder
    is created or touched: a bad input (``UsageError``) leaves nothing behind."""
    torch.set_num_threads(args.num_threads)
    t0 = time.time()
    run, config = plan_run(args)
    hp = config["hyperparams"]
    if args.resume:  # the run's own evaluation settings
        for k in ("eval_seed", "n_eval_episodes", "eval_freq"):
            setattr(args, k, config[k])
    algo = ALGOS[config["algo"]]
    seed = config["seed"]
    venv = VecMonitor(make_venv(hp, hp["n_envs"]))
    if args.resume:
        if (run / "vecnormalize.pkl").exists():
            venv = VecNormalize.load(str(run / "vecnormalize.pkl"), venv)
        model = algo.load(run / "model.zip", env=venv, device="cpu")
        # fresh irregularity streams for the continued training
        seed = seed + model.num_timesteps
        model.set_random_seed(seed)
        buffer = run / "replay_buffer.pkl"
        if buffer.exists() and hasattr(model, "load_replay_buffer"):
            model.load_replay_buffer(buffer)
    else:
        set_random_seed(seed)
        flags = _norm_flags(hp)
        if flags["norm_obs"] or flags["norm_reward"]:
            venv = VecNormalize(venv, gamma=hp.get("gamma", 0.99), **flags)
        model = algo(hp.get("policy", "MlpPolicy"), venv, seed=seed, device="cpu",
                     verbose=args.verbose, **algo_kwargs(hp, venv.action_space.shape[0]))
    create_run(run, config, args, command or repr(args))
    refs = references(hp, args)
    callback = HeldOutEval(run, hp, args, refs, t0)
    start_steps = model.num_timesteps
    remaining = int(hp["n_timesteps"]) - start_steps
    t_learn, cpu_learn = time.time(), time.process_time()
    if remaining > 0:
        model.learn(remaining, callback=callback, progress_bar=args.progress_bar,
                    reset_num_timesteps=False)
    else:  # nothing left: just the final evaluation and figure
        callback.init_callback(model)
    learn_s = time.time() - t_learn - callback.eval_s
    learn_cpu_s = time.process_time() - cpu_learn - callback.eval_cpu_s
    if callback.last_timesteps != model.num_timesteps:  # the last periodic one may be it
        callback.evaluate()
    if hasattr(model, "save_replay_buffer"):
        model.save_replay_buffer(run / "replay_buffer.pkl")
    plot_curve(run)
    venv.close()
    write_summary(run, config, model.num_timesteps, model.num_timesteps - start_steps, learn_s,
                  learn_cpu_s, callback, refs)
    print(f"run folder: {run}  ({time.time() - t0:.0f} s)")
    return run


def write_summary(run: Path, config: dict, timesteps: int, trained: int, learn_s: float,
                  learn_cpu_s: float, callback: HeldOutEval, refs: dict[str, float]) -> dict:
    """``summary.json``: the run's small record (committable; the checkpoints are not):
    steps, the training throughput of the last call (environment steps per second of
    ``learn`` without the held-out evaluations, per wall second and per CPU second of
    this process: the second is what one free core gives, however loaded the machine
    was), the best and last held-out returns."""
    summary = {"algo": config["algo"], "control": config["control"], "seed": config["seed"],
               "frame_stack": int(config["hyperparams"].get("frame_stack") or 1),
               "timesteps": int(timesteps), "trained_this_call": int(trained),
               "learn_s_this_call": round(learn_s, 2),
               "steps_per_s": round(trained / learn_s, 1) if trained and learn_s > 0 else None,
               "learn_cpu_s_this_call": round(learn_cpu_s, 2),
               "steps_per_cpu_s": (round(trained / learn_cpu_s, 1)
                                   if trained and learn_cpu_s > 0 else None),
               "best_eval_return": float(callback.best),
               "last_eval_return": float(callback.last),
               "passive_eval_return": refs["passive"],
               "skyhook_eval_return": refs.get("skyhook")}
    with open(run / "summary.json", "w") as fh:
        json.dump(summary, fh, indent=2)
    return summary


def main(argv=None) -> int:
    """The command line; a bad input prints one line on stderr and returns 2."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parse_args(argv)
    try:
        train(args, shlex.join(["python", "-m", "agents.train", *argv]))
    except UsageError as exc:
        print(f"python -m agents.train: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
