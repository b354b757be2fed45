"""Episode recordings of a Gymnasium environment: one .rrd file per recorded episode.

``RerunRecorder(env, path_or_dir)`` wraps an environment; ``EpisodeRecorder`` is the same
machinery without the wrapper, for an environment that records itself (its reset/step
call ``on_reset``/``on_step``). File names: ``<dir>/episode-<NNNNN>.rrd`` for a directory,
``<stem>-<NNNNN>.rrd`` beside ``path`` for a ``.rrd`` path; ``NNNNN`` counts the episodes
of the recorder from 0 and the file stem is the recording id.

Which episodes are recorded follows gymnasium's ``RecordVideo``: ``episode_trigger(e)``
(``e`` counts the resets from 0) starts a recording at the reset of episode ``e``;
``step_trigger(s)`` (``s`` counts the steps over all episodes from 0) starts one at step
``s``, from the state that step reached (file ``...-<NNNNN>-step-<SSSSSSSSSS>.rrd``),
ending a recording that runs; with neither, the default is RecordVideo's
:func:`capped_cubic_schedule` (the episodes 0, 1, 8, 27, ..., 729, then every 1000th), so a
long training run writes a few recordings, not one per episode; ``episode_trigger=
lambda e: True`` records every episode. A recording ends with its episode, or after
``recording_length`` control steps when that is not 0 (RecordVideo's ``video_length``;
a recording never spans two episodes: each holds one passage's scene). A step trigger on
the step that ends an episode starts nothing (none of its steps is left).

Per control step (timelines ``sim_time`` [s] and ``env_step``): ``/env/observation``,
``/env/action``, ``/env/reward``, ``/env/reward_terms`` (the ``info["reward_<k>"]``), and
every numeric ``info`` entry as a series of ``/env/info`` named by its key (nested dicts
as ``<key>/<sub>``; the keys of the episode's first steps; NaN where a step lacks one,
e.g. at reset).
For ``LimBridge-v0`` (an unwrapped env that is a ``PhysicsSource``) also the physics-step signals under ``/metrics`` (``signals`` as in ``record_results``) and
the 3-D scene under ``/world``, as ``record_results`` writes them. The signals are recorded
at ``physics_rate`` (default ``DEFAULT_PHYSICS_RATE`` = 250 Hz: every 4th step of the 1 kHz
solver, the physics steps 1, 5, 9, ...; it keeps the 0.5-80 Hz comfort band and costs a
quarter of the full rate); ``physics_rate=None`` records every physics step.

The data are buffered and sent as columns every ``flush_steps`` control steps and at the
episode's end, ``close()``, an exception raised by ``step``/``reset`` and interpreter exit,
so an interrupted episode leaves a readable file with what was sent. A writer process
(``limenv.logging.writer``) builds the columns and writes the files on another core.
For ``LimBridge-v0`` (an environment whose ``unwrapped`` is a ``PhysicsSource``), behind
whatever wrappers, the environment's compiled step records each step itself
(``start_trace``, ``limenv.env.trace``), so recording costs the stepping thread no
per-step Python work; ``/env/action`` is then the action as applied (clipped to [-1, 1]),
and steps taken on the unwrapped environment are recorded too while the trace has room
(those that find it full are lost, with a RuntimeWarning). The recorder keeps the trace
when the first step it records reaches it as the environment returned it (observation,
reward and every ``info`` value the trace holds equal): the wrappers between them pass
steps through. Behind a wrapper that changes what that step returns (an observation or
reward transform), while another recorder holds the trace (``render_mode="rerun"``), and
for other environments, the recorder copies what each step returns (``/env/action``: the
action passed). Both give the same recording of the same steps. ``EpisodeRecorder.wait()`` returns when all is
on disk; ``close()`` and the exception and exit paths wait for it; the writer also
finishes its files when the recording process dies. Logging reads the environment's
outputs only (copies), so the simulation is the same with or without it.

``LIMENV_RERUN=0`` (or ``off``, ``false``, ``no``) in the environment turns recording off:
no file is written and the wrapper only passes calls through.
"""

from __future__ import annotations

import atexit
import copy
import operator
import os
import warnings
import weakref
from pathlib import Path
from typing import Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

from limenv import validation as v
from limenv.logging import recording as R
from limenv.logging.writer import RecordingWriter, pack_control
from limenv.sim.results import SIGNAL_DOC

ENV_VAR = "LIMENV_RERUN"
OFF_VALUES = ("0", "off", "false", "no")
DEFAULT_DIR = "logs/rerun"
DEFAULT_FLUSH_STEPS = 1000  # control steps between two partial writes (10 s at 100 Hz)
DEFAULT_PHYSICS_RATE = 250.0  # rate of the recorded physics-step signals [Hz]


@runtime_checkable
class PhysicsSource(Protocol):
    """What the recorder needs of an environment whose steps come from the solver
    (``LimBridge-v0``, unwrapped) to record its physics-step signals and scene, and to let
    its compiled step record the steps (``limenv.env.trace``)."""

    def recording_physics(self) -> tuple:
        """(scenario, ``limenv.sim.OutputSchema``, ``limenv.sim.PassageConstants``) of the
        current passage: all the writer process needs to name the rows and draw the
        scene."""

    @property
    def last_outputs(self) -> np.ndarray:
        """Solver output rows of the last step (a fresh array)."""

    def start_trace(self, capacity: int, stride: int = 1):
        """Start recording the steps in the compiled step; returns the trace."""

    def stop_trace(self, trace=None) -> None:
        """End the trace."""

    @property
    def tracing(self) -> bool:
        """A trace is running."""


def capped_cubic_schedule(episode: int) -> bool:
    """The default episode trigger of gymnasium's ``RecordVideo``
    (``gymnasium.utils.save_video.capped_cubic_video_schedule``): the episodes k^3 below
    1000 (0, 1, 8, 27, ..., 729), then every 1000th (1000, 2000, ...)."""
    if episode < 1000:
        return int(round(episode ** (1.0 / 3))) ** 3 == episode
    return episode % 1000 == 0


def _trigger(name: str, trigger):
    if trigger is not None and not callable(trigger):
        raise TypeError(f"{name} must be None or a function of an int that returns a bool, "
                        f"got {type(trigger).__name__}")
    return trigger


def recording_enabled() -> bool:
    """False when ``LIMENV_RERUN`` is set to 0/off/false/no."""
    return os.environ.get(ENV_VAR, "1").strip().lower() not in OFF_VALUES


_NUMERIC = (bool, int, float, np.bool_, np.integer, np.floating)


class _InfoColumns:
    """Numeric ``info`` entries as rows in a fixed column order (the keys of the first two
    dicts seen, the reset's and the first step's: top-level entries, then those of nested
    dicts as ``<key>/<sub>``), read with one ``itemgetter`` call per dict; a dict that lacks
    a key gives NaN there."""

    def __init__(self, *infos: dict):
        keys: set[str] = set()
        for info in infos:
            keys.update(_flat_info(info))
        top = sorted(k for k in keys if "/" not in k)
        nested: dict[str, list[str]] = {}
        for k in sorted(k for k in keys if "/" in k):
            head, _, sub = k.partition("/")
            if "/" in sub:  # deeper nesting: the general path below
                top, nested = [], {}
                break
            nested.setdefault(head, []).append(sub)
        self.keys = sorted(keys) if not top and not nested else (
            top + [f"{h}/{s}" for h, subs in nested.items() for s in subs])
        self._top = operator.itemgetter(*top) if top else None
        self._n_top = len(top)
        self._nested = [(h, operator.itemgetter(*subs), len(subs)) for h, subs in nested.items()]

    def row(self, info: dict) -> tuple:
        if self._top is None and not self._nested:
            flat = _flat_info(info)
            return tuple(flat.get(k, np.nan) for k in self.keys)
        try:
            out = self._top(info) if self._top is not None else ()
            if self._n_top == 1:
                out = (out,)
            for head, get, n in self._nested:
                vals = get(info[head])
                out += (vals,) if n == 1 else vals
            return out
        except (KeyError, TypeError):
            flat = _flat_info(info)
            return tuple(flat.get(k, np.nan) for k in self.keys)


def _flat_info(info: dict, prefix: str = "") -> dict[str, float]:
    """Numeric scalar entries of ``info`` (nested dicts joined with '/')."""
    out = {}
    for key, val in info.items():
        kind = type(val)
        if kind is float or kind is int or kind is bool:
            out[prefix + key] = val
        elif kind is dict:
            out.update(_flat_info(val, f"{prefix}{key}/"))
        elif isinstance(val, _NUMERIC):
            out[prefix + key] = float(val)
    return out


class _Episode:
    """The buffers of the episode being recorded (filled by the stepping thread)."""

    def __init__(self, number: int, key: int, base, reset_info: dict, env_step: int = 0):
        self.number = number  # the episode
        self.key = key  # the recording, for the writer
        self.base = base  # the unwrapped environment
        self.first_step = env_step  # the episode's steps before the recording's first row
        self.env_step = env_step
        self.phys = 0  # physics steps taken in the episode
        self.stride = 1  # physics steps between two recorded rows
        self.reset_info = reset_info
        self.info: _InfoColumns | None = None  # the info columns, fixed at the first step
        self.ctrl: list[tuple] = []
        self.rows: list[np.ndarray] = []
        self.trace = None  # the env's StepTrace, when the compiled step records the steps
        self.trace_checked = False  # the first recorded step was compared with the trace
        self.trace_cols: list[int] = []  # trace info column of each info column (-1: none)
        self.dropped = 0  # steps the full trace could not take, reported

    def start_trace(self, flush_steps: int) -> None:
        """Let the environment's compiled step record the steps (``start_trace``); the
        info columns are then those of the trace."""
        self.trace = self.base.start_trace(flush_steps, self.stride)
        names = self.trace.info_names
        keys = self.info_columns(dict.fromkeys(names, 0.0)).keys
        self.trace_cols = [names.index(k) if k in names else -1 for k in keys]

    def trace_shows(self, obs, reward, info: dict) -> bool:
        """The trace's last step is the step handed to the recorder: the same observation,
        reward and info values (NaN equal to NaN)."""
        last = self.trace.last()
        if last is None:
            return False
        flat = _flat_info(info)
        try:
            return (reward == last["reward"] and np.array_equal(obs, last["obs"])
                    and np.array_equal([flat.get(k, np.nan) for k in last["info"]],
                                       list(last["info"].values()), equal_nan=True))
        except (TypeError, ValueError):  # an observation that is no array
            return False

    def drop_trace(self) -> None:
        """Stop the trace (its steps are not recorded): the recorder copies the steps."""
        self.base.stop_trace(self.trace)
        self.trace = None
        self.trace_cols = []
        self.info = None  # fixed again by the reset's and the first step's info

    def take_trace(self) -> tuple[dict, list]:
        """The control arrays (as ``writer.pack_control`` gives them) and the physics rows
        of the traced steps (and of the reset, on the first call)."""
        dropped = self.trace.dropped - self.dropped
        if dropped:
            self.dropped += dropped
            warnings.warn(f"episode {self.number}: {dropped} control steps were not recorded "
                          "(steps taken on the unwrapped environment filled the trace before "
                          "the recorder could hand it over)", RuntimeWarning, stacklevel=7)
        d = self.trace.take()
        n = d["t"].size
        info = d["info"][:, self.trace_cols]
        info[:, [j for j, c in enumerate(self.trace_cols) if c < 0]] = np.nan
        arrays = {"t": d["t"], "env_step": d["env_step"] + self.first_step, "obs": d["obs"],
                  "acted": np.arange(n, dtype=np.int64), "action": d["action"],
                  "reward": d["reward"], "info": info}
        if self.ctrl:  # the reset, not handed over yet
            head, self.ctrl = pack_control(self.ctrl), []
            arrays["acted"] += head["t"].size
            for k in ("t", "env_step", "obs", "info"):
                arrays[k] = np.concatenate([head[k], arrays[k]])
        return arrays, [d["rows"]]

    def info_columns(self, *step_infos: dict) -> _InfoColumns:
        """The info columns, fixed by the reset's and the first step's info (when the
        episode has one) at the first call; the reset row gets its info row then."""
        if self.info is None:
            self.info = _InfoColumns(self.reset_info, *step_infos)
            self.ctrl[0] = self.ctrl[0][:5] + (self.info.row(self.reset_info),)
        return self.info


class EpisodeRecorder:
    """Buffers episodes of an environment and writes each to its own recording.

    The stepping thread copies each step's data into the episode's buffers (or the
    environment's compiled step does, see the module docstring); a writer
    process (``limenv.logging.writer``) builds the rerun columns and writes the files on
    another core. ``wait()`` returns when everything handed over is on disk; ``close()``,
    an exception raised by ``step``/``reset`` and interpreter exit wait for it."""

    def __init__(self, path_or_dir: str | Path = DEFAULT_DIR, *,
                 magnify: float = R.DEFAULT_MAGNIFY, scene_rate: float = R.DEFAULT_SCENE_RATE,
                 flush_steps: int = DEFAULT_FLUSH_STEPS, signals=None,
                 physics_rate: float | None = DEFAULT_PHYSICS_RATE, episode_trigger=None,
                 step_trigger=None, recording_length: int = 0,
                 open_at_first_step: bool = False):
        if episode_trigger is None and step_trigger is None:
            episode_trigger = capped_cubic_schedule
        self.episode_trigger = _trigger("episode_trigger", episode_trigger)
        self.step_trigger = _trigger("step_trigger", step_trigger)
        self.recording_length = v.integer("recording_length", recording_length, 0)
        self.signals = signals
        self.physics_rate = None if physics_rate is None else v.positive("physics_rate",
                                                                         physics_rate)
        self.magnify = v.positive("magnify", magnify)
        self.scene_rate = v.positive("scene_rate", scene_rate)
        self.flush_steps = v.integer("flush_steps", flush_steps, 1)
        R.choose_signals(signals, SIGNAL_DOC)  # here: the writer process would tell later
        target = Path(path_or_dir)
        if target.suffix == ".rrd":
            self.directory, self.stem = target.parent, target.stem + "-"
        else:
            self.directory, self.stem = target, "episode-"
        self.episode = -1  # the current episode (resets seen, from 0)
        self.step_id = -1  # the last step, counted over all episodes from 0
        self._episode_steps = 0  # steps since the last reset
        self.paths: list[Path] = []  # the recordings, in the order started
        self._ep: _Episode | None = None
        # open_at_first_step: an episode the trigger picks is opened by before_step() at its
        # first step (from the reset's state, so the recording is the same), not at reset:
        # an environment reset and never stepped (gymnasium's check_env) writes no file
        self.open_at_first_step = bool(open_at_first_step)
        self._pending: tuple | None = None  # (obs, info) of a reset whose opening waits
        self._writer = RecordingWriter()
        atexit.register(_finish_at_exit, weakref.ref(self))

    def path_of(self, episode: int, step: int | None = None) -> Path:
        """The recording of ``episode`` (started by the step trigger at ``step``)."""
        tail = "" if step is None else f"-step-{step:010d}"
        return self.directory / f"{self.stem}{episode:05d}{tail}.rrd"

    @property
    def recording(self) -> bool:
        """An episode's recording is open."""
        return self._ep is not None

    def on_reset(self, env, obs, info: dict) -> None:
        """Close the previous episode's recording; open the next one's if the episode
        trigger says so."""
        self.finish(wait=False)
        self._pending = None
        self.episode += 1
        self._episode_steps = 0
        if self.episode_trigger is not None and self.episode_trigger(self.episode):
            if self.open_at_first_step:
                self._pending = (np.array(obs, dtype=float), copy.deepcopy(info))
            else:
                self._open(env, obs, info, self.path_of(self.episode))

    def before_step(self, env) -> None:
        """Open the recording of the episode that waits for its first step
        (``open_at_first_step``); call it before the environment steps (the compiled step
        then records the step)."""
        if self._pending is not None:
            obs, info = self._pending
            self._pending = None
            self._open(env, obs, info, self.path_of(self.episode))

    def _open(self, env, obs, info: dict, path: Path) -> None:
        """Open a recording whose first row is the state ``obs``, ``info`` reached after
        ``_episode_steps`` steps of the episode."""
        base = env.unwrapped
        physics = base.recording_physics() if isinstance(base, PhysicsSource) else None
        labels = tuple(getattr(base, "observation_labels", ()))
        n = self._episode_steps
        ep = _Episode(self.episode, len(self.paths), base if physics is not None else None,
                      info, n)
        t = float(info.get("t", 0.0 if n == 0 else n))
        rows_before = 0
        if physics is not None:
            dt = float(physics[0].dt)
            ep.stride = physics_stride(self.physics_rate, dt)
            ep.phys = round(t / dt)  # the physics steps are counted from the reset
            rows_before = -(-ep.phys // ep.stride)
        ep.ctrl.append((t, n, np.array(obs, dtype=float).ravel(), None, None, None))
        if physics is not None and not base.tracing:
            ep.start_trace(self.flush_steps)
        self.paths.append(path)
        self._ep = ep
        self._writer.submit("open", ep.key, {
            "path": str(path), "recording_id": path.stem, "magnify": self.magnify,
            "scene_rate": self.scene_rate, "signals": self.signals, "physics": physics,
            "stride": ep.stride, "rows_before": rows_before,
            "obs_labels": list(labels) if len(labels) == np.size(obs) else None})

    def on_step(self, env, action, obs, reward, terminated: bool, truncated: bool,
                info: dict) -> None:
        """Buffer one control step; hand the buffers to the writer at the recording's end
        and every ``flush_steps``; start a recording if the step trigger says so."""
        self.step_id += 1
        self._episode_steps += 1
        if self.step_trigger is not None and self.step_trigger(self.step_id) and not (
                terminated or truncated):
            if self._ep is not None:
                self._record(self._ep, action, obs, reward, True, info)
            self._open(env, obs, info, self.path_of(self.episode, self.step_id))
        elif self._ep is not None:
            self._record(self._ep, action, obs, reward, terminated or truncated, info)

    def _record(self, ep: _Episode, action, obs, reward, last: bool, info: dict) -> None:
        """Buffer one step of the open recording (its last with ``last``, or when it has
        ``recording_length`` steps)."""
        n = ep.env_step = ep.env_step + 1
        over = last or n - ep.first_step == self.recording_length
        if ep.trace is not None and not ep.trace_checked:
            ep.trace_checked = True
            if not ep.trace_shows(obs, reward, info):  # a wrapper changed the step
                ep.drop_trace()
        if ep.trace is not None:  # the compiled step recorded the step
            if over:
                self.finish(wait=False)
            elif ep.trace.full:
                self.flush()
            return
        if ep.base is not None:
            rows = ep.base.last_outputs  # a fresh array every step
            stride = ep.stride
            if stride > 1:  # the rows of the physics steps 1, 1 + stride, ...
                phys = ep.phys
                ep.phys = phys + rows.shape[0]
                rows = rows[-phys % stride::stride]
            ep.rows.append(rows)
        row_of = ep.info_columns(info)
        t = info.get("t", n)
        ep.ctrl.append((t, n, obs.copy() if type(obs) is np.ndarray else np.array(obs),
                        np.array(action), reward, row_of.row(info)))
        if over:
            self.finish(wait=False)
        elif n % self.flush_steps == 0:
            self.flush()

    def flush(self) -> None:
        """Hand the buffered steps to the writer (sent to the recording, flushed to disk)."""
        if self._ep is not None:
            self._hand_over(self._ep)

    def _hand_over(self, ep: _Episode) -> None:
        keys = ep.info_columns().keys  # (closed right after its reset: the reset's keys)
        if ep.trace is not None:
            ctrl, rows = ep.take_trace()
        else:
            ctrl, ep.ctrl = ep.ctrl, []
            rows, ep.rows = ep.rows, []
        self._writer.submit("send", ep.key, ctrl, rows, keys)

    def finish(self, wait: bool = True) -> None:
        """Hand over what is buffered and close the episode's recording; with ``wait``,
        return when it is on disk."""
        ep = getattr(self, "_ep", None)
        if ep is not None:
            self._ep = None
            try:
                self._hand_over(ep)
            finally:
                if ep.trace is not None:
                    ep.base.stop_trace(ep.trace)
                self._writer.submit("close", ep.key)
        if wait and hasattr(self, "_writer"):
            self._writer.wait()

    def wait(self) -> None:
        """Return when everything handed to the writer is on disk."""
        self._writer.wait()

    def close(self) -> None:
        """Write the open episode and end the writer process (a later reset starts it)."""
        try:
            self.finish(wait=True)
        finally:
            self._writer.shutdown()

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001 - nothing to raise to at garbage collection
            pass


def physics_stride(rate: float | None, dt: float) -> int:
    """Physics steps between two recorded rows for ``rate`` [Hz] (None: 1)."""
    if rate is None:
        return 1
    stride = round(1.0 / (rate * dt))
    if stride < 1 or abs(stride * rate * dt - 1.0) > 1e-9:
        raise ValueError(f"physics_rate must be the physics rate {1.0 / dt:g} Hz divided by a "
                         f"whole number (e.g. {1.0 / dt:g}, {0.5 / dt:g}, {0.25 / dt:g}) or "
                         f"None, got {rate!r}")
    return stride


def _finish_at_exit(ref: weakref.ref) -> None:
    """Interpreter exit (also after an uncaught exception): write an open episode."""
    recorder = ref()
    if recorder is not None:
        recorder.close()


class RerunRecorder(gym.Wrapper):
    """Record episodes of ``env``, each to its own rerun file (see the module docstring):
    those ``episode_trigger`` or ``step_trigger`` choose, as gymnasium's ``RecordVideo``
    does (default: :func:`capped_cubic_schedule`).

    >>> env = RerunRecorder(gym.make("LimBridge-v0"), "logs/rerun",     # doctest: +SKIP
    ...                     episode_trigger=lambda e: e % 100 == 0)
    >>> env.recorder.paths                                             # doctest: +SKIP
    [PosixPath('logs/rerun/episode-00000.rrd')]
    """

    def __init__(self, env: gym.Env, path_or_dir: str | Path = DEFAULT_DIR, *,
                 episode_trigger=None, step_trigger=None, recording_length: int = 0,
                 magnify: float = R.DEFAULT_MAGNIFY, scene_rate: float = R.DEFAULT_SCENE_RATE,
                 flush_steps: int = DEFAULT_FLUSH_STEPS, signals=None,
                 physics_rate: float | None = DEFAULT_PHYSICS_RATE):
        super().__init__(env)
        self.recorder = (EpisodeRecorder(path_or_dir, magnify=magnify, scene_rate=scene_rate,
                                         flush_steps=flush_steps, signals=signals,
                                         physics_rate=physics_rate,
                                         episode_trigger=episode_trigger,
                                         step_trigger=step_trigger,
                                         recording_length=recording_length)
                         if recording_enabled() else None)

    def reset(self, **kwargs):
        try:
            obs, info = self.env.reset(**kwargs)
        except BaseException:
            self._finish()
            raise
        if self.recorder is not None:
            self.recorder.on_reset(self.env, obs, info)
        return obs, info

    def step(self, action):
        try:
            obs, reward, terminated, truncated, info = self.env.step(action)
        except BaseException:
            self._finish()
            raise
        if self.recorder is not None:
            self.recorder.on_step(self.env, action, obs, reward, terminated, truncated, info)
        return obs, reward, terminated, truncated, info

    def close(self):
        try:
            if self.recorder is not None:
                self.recorder.close()  # writes the open episode, ends the writer process
        finally:
            super().close()

    def _finish(self) -> None:
        if self.recorder is not None:
            self.recorder.finish()
