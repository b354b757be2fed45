"""Episode recordings of a Gymnasium environment: one .rrd file per episode.

``RerunRecorder(env, path_or_dir)`` wraps an environment; ``EpisodeRecorder`` is the same
machinery without the wrapper, for an environment that records itself (its reset/step
call ``on_reset``/``on_step``). File names: ``<dir>/episode-<NNNNN>.rrd`` for a directory,
``<stem>-<NNNNN>.rrd`` beside ``path`` for a ``.rrd`` path; ``NNNNN`` counts the episodes
of the recorder from 0 and the file stem is the recording id.

Per control step (timelines ``sim_time`` [s] and ``env_step``): ``/env/observation``,
``/env/action``, ``/env/reward``, ``/env/reward_terms`` (the ``info["reward_<k>"]``), and
every numeric ``info`` entry as a series of ``/env/info`` named by its key (nested dicts
as ``<key>/<sub>``; the keys of the episode's first steps; NaN where a step lacks one,
e.g. at reset).
For ``LimBridge-v0`` (an unwrapped env with ``batch``, ``scenario`` and ``last_outputs``)
also every physics step's signals under ``/metrics`` (``signals`` as in
``record_results``) and the 3-D scene under ``/world``, as ``record_results`` writes them.

The data are buffered and sent as columns every ``flush_steps`` control steps and at the
episode's end, ``close()``, an exception raised by ``step``/``reset`` and interpreter exit,
so an interrupted episode leaves a readable file with what was sent. Logging reads the
environment's outputs only (copies), so the simulation is the same with or without it.

``LIMENV_RERUN=0`` (or ``off``, ``false``, ``no``) in the environment turns recording off:
no file is written and the wrapper only passes calls through.
"""

from __future__ import annotations

import atexit
import os
import weakref
from pathlib import Path

import gymnasium as gym
import numpy as np
import rerun as rr

from limenv import validation as v
from limenv.logging import recording as R
from limenv.logging import scene
from limenv.sim.results import Results

ENV_VAR = "LIMENV_RERUN"
OFF_VALUES = ("0", "off", "false", "no")
DEFAULT_DIR = "logs/rerun"
DEFAULT_FLUSH_STEPS = 1000  # control steps between two partial writes (10 s at 100 Hz)
ENV_PANES = (("reward_terms", "/env/reward_terms"), ("action", "/env/action"))


def recording_enabled() -> bool:
    """False when ``LIMENV_RERUN`` is set to 0/off/false/no."""
    return os.environ.get(ENV_VAR, "1").strip().lower() not in OFF_VALUES


_NUMERIC = (bool, int, float, np.bool_, np.integer, np.floating)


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


class EpisodeRecorder:
    """Buffers episodes of an environment and writes each to its own recording."""

    def __init__(self, path_or_dir: str | Path = DEFAULT_DIR, *,
                 magnify: float = R.DEFAULT_MAGNIFY, scene_rate: float = R.DEFAULT_SCENE_RATE,
                 flush_steps: int = DEFAULT_FLUSH_STEPS, signals=None):
        self.signals = signals
        self.magnify = v.positive("magnify", magnify)
        self.scene_rate = v.positive("scene_rate", scene_rate)
        self.flush_steps = v.integer("flush_steps", flush_steps, 1)
        target = Path(path_or_dir)
        if target.suffix == ".rrd":
            self.directory, self.stem = target.parent, target.stem + "-"
        else:
            self.directory, self.stem = target, "episode-"
        self.episode = -1
        self.paths: list[Path] = []
        self._rec: rr.RecordingStream | None = None
        atexit.register(_finish_at_exit, weakref.ref(self))

    def path_of(self, episode: int) -> Path:
        return self.directory / f"{self.stem}{episode:05d}.rrd"

    @property
    def recording(self) -> bool:
        """An episode's recording is open."""
        return self._rec is not None

    # episode lifecycle

    def on_reset(self, env, obs, info: dict) -> None:
        """Close the previous episode and open the next one's recording."""
        self.finish()
        self.episode += 1
        path = self.path_of(self.episode)
        base = env.unwrapped
        physics = all(hasattr(base, a) for a in ("batch", "scenario", "last_outputs"))
        self._batch = base.batch if physics else None
        self._scenario = base.scenario if physics else None
        self._dt = float(base.scenario.dt) if physics else None
        labels = tuple(getattr(base, "observation_labels", ()))
        panes = R.PLOTTED if physics else ()
        self._rec = R.open_recording(path, path.stem, R.blueprint(self.magnify, panes,
                                                                  extra_panes=ENV_PANES))
        self.paths.append(path)
        self._obs_labels = labels if len(labels) == np.size(obs) else None
        self._rows: list[np.ndarray] = []
        self._ctrl: list[tuple] = []
        self._env_step = 0
        self._phys_step = 0
        self._named: set[str] = set()
        self._info_keys: list[str] = []
        rec = self._rec
        text = "Control-rate data (observation, action, reward, info) under `/env`."
        if physics:
            text = R.docs_text(self.magnify, self.scene_rate, text)
        rec.log("/docs", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
        if physics:
            self._layout = scene.layout_of(self._batch, self._scenario)
            R.send_static_scene(rec, self._layout)
            self._stride = R.scene_stride(self._dt, self.scene_rate)
        self._ctrl.append((float(info.get("t", 0.0)), 0, np.array(obs, dtype=float).ravel(),
                           None, None, _flat_info(info)))

    def on_step(self, env, action, obs, reward, terminated: bool, truncated: bool,
                info: dict) -> None:
        """Buffer one control step; write at the episode's end or every ``flush_steps``."""
        if self._rec is None:
            return
        self._env_step += 1
        if self._batch is not None:
            self._rows.append(np.array(env.unwrapped.last_outputs))
        t = float(info["t"]) if "t" in info else float(self._env_step)
        self._ctrl.append((t, self._env_step, np.array(obs, dtype=float).ravel(),
                           np.array(action, dtype=float).ravel(), float(reward),
                           _flat_info(info)))
        if terminated or truncated:
            self.finish()
        elif self._env_step % self.flush_steps == 0:
            self.flush()

    def flush(self) -> None:
        """Send the buffered steps to the open recording and flush it to disk."""
        if self._rec is None:
            return
        self._send_control()
        self._send_physics()
        self._rec.flush()

    def finish(self) -> None:
        """Write what is buffered and close the episode's recording."""
        if getattr(self, "_rec", None) is None:
            return
        try:
            self.flush()
        finally:
            R.close_recording(self._rec)
            self._rec = None

    close = finish

    def __del__(self):
        self.finish()

    # sending

    def _send_control(self) -> None:
        steps, self._ctrl = self._ctrl, []
        if not steps:
            return
        rec = self._rec
        t = np.array([s[0] for s in steps])
        idx = [rr.TimeColumn(R.TIMELINE, duration=t),
               rr.TimeColumn("env_step", sequence=np.array([s[1] for s in steps]))]
        obs = np.stack([s[2] for s in steps])
        R.send_series(rec, "/env/observation", idx, obs,
                      self._obs_labels or [str(i) for i in range(obs.shape[1])], self._named)
        acted = [i for i, s in enumerate(steps) if s[3] is not None]
        if acted:
            idx_a = [rr.TimeColumn(R.TIMELINE, duration=t[acted]),
                     rr.TimeColumn("env_step", sequence=np.array([steps[i][1] for i in acted]))]
            act = np.stack([steps[i][3] for i in acted])
            R.send_series(rec, "/env/action", idx_a, act, [str(i) for i in range(act.shape[1])],
                          self._named)
            R.send_series(rec, "/env/reward", idx_a,
                          np.array([[steps[i][4]] for i in acted]), ["reward"], self._named)
            terms = sorted(k for k in steps[acted[0]][5] if k.startswith("reward_"))
            if terms:
                R.send_series(rec, "/env/reward_terms", idx_a,
                              np.array([[steps[i][5].get(k, np.nan) for k in terms]
                                        for i in acted]),
                              [k[len("reward_"):] for k in terms], self._named)
        if not self._info_keys:  # fixed by the episode's first write, so columns stay put
            self._info_keys = sorted({k for s in steps for k in s[5]})
        keys = self._info_keys
        if keys:
            # one entity, one series per key; a key missing from a step (reset) is NaN
            vals = np.array([[s[5].get(k, np.nan) for k in keys] for s in steps], dtype=float)
            R.send_series(rec, "/env/info", idx, vals, keys, self._named)

    def _send_physics(self) -> None:
        chunks, self._rows = self._rows, []
        if self._batch is None or not chunks:
            return
        rows = np.concatenate(chunks)
        if rows.shape[0] == 0:
            return
        res = Results(rows, self._batch, self._scenario, 0)
        steps = self._phys_step + 1 + np.arange(rows.shape[0])
        self._phys_step += rows.shape[0]
        t = res.time
        idx = R.time_columns(t, steps, "step")
        actuators = getattr(self._batch.car, "actuator_names", ())
        for name in R.signal_names(res, self.signals):
            R.send_signal(self._rec, "/metrics", name, res[name], idx, actuators, self._named)
        k = np.flatnonzero((steps - 1) % self._stride == 0)
        if k.size:
            R.send_scene(self._rec, self._layout, R.time_columns(t[k], steps[k], "step"),
                         res["x_front"][k], res["gap"][k], res["stroke"][k],
                         res["deck_disp"][k], self.magnify)


def _finish_at_exit(ref: weakref.ref) -> None:
    """Interpreter exit (also after an uncaught exception): write an open episode."""
    recorder = ref()
    if recorder is not None:
        recorder.finish()


class RerunRecorder(gym.Wrapper):
    """Record every episode of ``env`` to its own rerun file (see the module docstring).

    >>> env = RerunRecorder(gym.make("LimBridge-v0"), "logs/rerun")   # doctest: +SKIP
    >>> env.recorder.paths                                             # doctest: +SKIP
    [PosixPath('logs/rerun/episode-00000.rrd')]
    """

    def __init__(self, env: gym.Env, path_or_dir: str | Path = DEFAULT_DIR, *,
                 magnify: float = R.DEFAULT_MAGNIFY, scene_rate: float = R.DEFAULT_SCENE_RATE,
                 flush_steps: int = DEFAULT_FLUSH_STEPS, signals=None):
        super().__init__(env)
        self.recorder = (EpisodeRecorder(path_or_dir, magnify=magnify, scene_rate=scene_rate,
                                         flush_steps=flush_steps, signals=signals)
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
        self._finish()
        return super().close()

    def _finish(self) -> None:
        if self.recorder is not None:
            self.recorder.finish()
