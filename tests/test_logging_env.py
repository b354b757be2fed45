"""Episode recordings of LimBridge-v0: round trip, opt-out, interrupted episodes."""

import gc
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

pytest.importorskip("rerun")
gym = pytest.importorskip("gymnasium")
pytest.importorskip("limenv.env")

from rerun.chunk import RrdReader  # noqa: E402

import limenv  # noqa: E402, F401  (registers LimBridge-v0)
from limenv.logging import ENV_VAR, RerunRecorder, read_series  # noqa: E402
from limenv.logging.recording import series_names  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore:RRD file has no footer")

ENV_KW = dict(n_cars=1, n_modes=10, run_in=5.0, run_out=2.0, speed_kmh=150.0)


def _make():
    return gym.make("LimBridge-v0", **ENV_KW)


def _actions(env, n, seed=7):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.0, 1.0, (n,) + env.action_space.shape).astype(np.float32)


def _rollout(env, actions, seed=11, max_steps=None):
    """Observations, rewards, infos and solver rows of one episode."""
    obs, info = env.reset(seed=seed)
    out = {"obs": [obs], "reward": [], "info": [info], "rows": []}
    for k, a in enumerate(actions):
        obs, r, term, trunc, info = env.step(a)
        out["obs"].append(obs)
        out["reward"].append(r)
        out["info"].append(info)
        out["rows"].append(env.unwrapped.last_outputs.copy())
        if term or trunc or (max_steps is not None and k + 1 >= max_steps):
            break
    return out


@pytest.fixture(scope="module")
def reference():
    env = _make()
    acts = _actions(env, 1000)
    ref = _rollout(env, acts)
    env.close()
    return acts, ref


def test_episode_round_trip_equals_info(tmp_path, reference, monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)
    acts, ref = reference
    env = RerunRecorder(_make(), tmp_path / "rec", physics_rate=None)  # every physics step
    got = _rollout(env, acts)
    env.close()
    # recording changes nothing
    np.testing.assert_array_equal(np.array(got["obs"]), np.array(ref["obs"]))
    assert got["reward"] == ref["reward"]
    path = tmp_path / "rec" / "episode-00000.rrd"
    assert env.recorder.paths == [path]
    infos = ref["info"][1:]
    names = series_names(path, "/env/info")
    steps, vals = read_series(path, "/env/info", timeline="env_step")
    np.testing.assert_array_equal(steps, np.arange(len(infos) + 1))  # reset, then the steps
    assert np.isnan(vals[0, names.index("gap_min")])
    assert vals[0, names.index("x_front")] == ref["info"][0]["x_front"]
    for key in ("gap_min", "gap_max", "carbody_acc_max", "reward_carbody_acc", "costs/qp"):
        sub = key.split("/")
        expected = [i[sub[0]][sub[1]] if len(sub) == 2 else i[key] for i in infos]
        np.testing.assert_array_equal(vals[1:, names.index(key)], expected)
    steps, reward = read_series(path, "/env/reward", timeline="env_step")
    np.testing.assert_array_equal(steps, np.arange(1, len(infos) + 1))
    np.testing.assert_array_equal(reward[:, 0], ref["reward"])
    _, act = read_series(path, "/env/action")
    np.testing.assert_array_equal(act, acts[:len(infos)].astype(float))
    rows = np.concatenate(ref["rows"])
    res = env.unwrapped.results(rows)
    _, gap = read_series(path, "/metrics/gap")
    np.testing.assert_array_equal(gap, res["gap"][:, 0])  # one car
    t, acc = read_series(path, "/metrics/carbody_acc")
    np.testing.assert_array_equal(acc, res["carbody_acc"][:, 0])
    np.testing.assert_allclose(t, res.time, atol=1e-9, rtol=0)
    # per control step, the logged physics-rate gap reaches the gap_max of info
    ends = np.cumsum([r.shape[0] for r in ref["rows"]])
    per_step = [g.max() for g in np.split(gap, ends[:-1])]
    np.testing.assert_array_equal(per_step, [i["gap_max"] for i in infos])
    entities = {c.entity_path for c in RrdReader(str(path)).stream().to_chunks()}
    for e in ("/world/bridge/girders", "/world/train/car_bodies", "/world/train/wheelsets",
              "/world/train/motors", "/world/track/reaction_plate"):
        assert e in entities


def test_physics_series_at_the_default_rate_are_every_fourth_step(tmp_path, reference,
                                                                  monkeypatch):
    """The default 250 Hz keeps the physics steps 1, 5, 9, ... of the 1 kHz solver (their
    values and times exactly, also across the partial writes), and the episode unchanged;
    a rate that is not 1 kHz over a whole number is refused."""
    monkeypatch.delenv(ENV_VAR, raising=False)
    acts, ref = reference
    env = RerunRecorder(_make(), tmp_path / "rec", flush_steps=7)
    got = _rollout(env, acts)
    env.close()
    np.testing.assert_array_equal(np.array(got["obs"]), np.array(ref["obs"]))
    res = env.unwrapped.results(np.concatenate(ref["rows"]))
    path = tmp_path / "rec" / "episode-00000.rrd"
    steps, gap = read_series(path, "/metrics/gap", timeline="step")
    np.testing.assert_array_equal(steps, np.arange(1, res.rows.shape[0] + 1, 4))
    np.testing.assert_array_equal(gap, res["gap"][::4, 0])
    t, acc = read_series(path, "/metrics/carbody_acc")
    np.testing.assert_array_equal(acc, res["carbody_acc"][::4, 0])
    np.testing.assert_allclose(t, res.time[::4], atol=1e-9, rtol=0)
    for bad in (300.0, 2000.0, 0.0):
        with pytest.raises(ValueError, match="physics_rate"):
            rec = RerunRecorder(_make(), tmp_path / "bad", physics_rate=bad)
            rec.reset(seed=0)
    assert not (tmp_path / "bad").exists()


class _Same(gym.Wrapper):
    """A wrapper of the user's that changes nothing (and that no list could know)."""

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, info


def _recorded(path) -> dict:
    """Every /env and /metrics series of a recording: names, times, steps and values."""
    entities = sorted({c.entity_path for c in RrdReader(str(path)).stream().to_chunks()
                       if c.entity_path.startswith(("/env", "/metrics"))})
    out = {}
    for entity in entities:
        step = "env_step" if entity.startswith("/env") else "step"
        out[entity] = (series_names(path, entity), *read_series(path, entity),
                       read_series(path, entity, timeline=step)[0])
    return out


def test_traced_and_python_recordings_are_the_same(tmp_path, reference, monkeypatch):
    """Behind any wrappers that pass the steps through (gym.make's, a user's, gymnasium's
    RecordEpisodeStatistics) the compiled step records the steps (``start_trace``); when
    another recorder holds the trace (the inner of two wrappers, opened first at the
    reset; or a wrapper around render_mode="rerun", whose recorder opens at the first
    step), the recorder buffers what each step returns. All give the same recording,
    entity by entity, at every partial write (``flush_steps=7``)."""
    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.setenv("LIMENV_RERUN_DIR", str(tmp_path / "own"))
    acts, _ = reference
    paths, traced = [], []
    both = RerunRecorder(gym.make("LimBridge-v0", render_mode="rerun", **ENV_KW),
                         tmp_path / "c", flush_steps=7)
    nested = RerunRecorder(RerunRecorder(_make(), tmp_path / "e0", flush_steps=7),
                           tmp_path / "e", flush_steps=7)
    for env in (RerunRecorder(_make(), tmp_path / "a", flush_steps=7),
                RerunRecorder(_Same(_make()), tmp_path / "b", flush_steps=7),
                RerunRecorder(gym.wrappers.RecordEpisodeStatistics(_Same(_make())),
                              tmp_path / "d", flush_steps=7), both, nested):
        env.reset(seed=11)
        env.step(acts[0])
        other = env.unwrapped._recorder if env is not nested else env.env.recorder
        traced.append((env.recorder._ep.trace is not None,
                       other is not None and other._ep.trace is not None))
        for a in acts[1:]:
            if any(env.step(a)[2:4]):
                break
        env.close()
        paths.append(env.recorder.paths[0])
    assert traced == [(True, False)] * 4 + [(False, True)]
    paths += [tmp_path / "own" / "episode-00000.rrd", tmp_path / "e0" / "episode-00000.rrd"]
    want = _recorded(paths[0])
    assert "/env/info" in want and "/metrics/gap" in want
    for path in paths[1:]:
        got = _recorded(path)
        assert list(got) == list(want)
        for entity, (names, t, vals, steps) in want.items():
            assert got[entity][0] == names, entity
            for a, b in zip(got[entity][1:], (t, vals, steps), strict=True):
                np.testing.assert_array_equal(a, b, err_msg=f"{path.name} {entity}")


def test_a_wrapper_that_changes_the_steps_is_recorded_as_it_returns_them(tmp_path, reference,
                                                                         monkeypatch):
    """Behind a reward or observation transform the recorder copies what each step
    returns (the trace of the first step differs, so it is dropped); the physics are the
    environment's either way."""
    monkeypatch.delenv(ENV_VAR, raising=False)
    acts, ref = reference
    plain = RerunRecorder(_make(), tmp_path / "plain")
    _rollout(plain, acts)
    plain.close()
    changed = {"reward": gym.wrappers.TransformReward(_make(), lambda r: 2.0 * r),
               "obs": gym.wrappers.TransformObservation(_make(), lambda o: 0.5 * o, None)}
    for what, inner in changed.items():
        env = RerunRecorder(inner, tmp_path / what)
        env.reset(seed=11)
        env.step(acts[0])
        assert env.recorder._ep.trace is None, what
        got = _rollout(env, acts)  # a new episode, recorded from its reset
        env.close()
        path = env.recorder.paths[-1]
        _, reward = read_series(path, "/env/reward")
        np.testing.assert_array_equal(reward[:, 0], got["reward"])
        _, obs = read_series(path, "/env/observation")
        np.testing.assert_array_equal(obs, np.array(got["obs"], dtype=float))
        scale = 2.0 if what == "reward" else 1.0
        np.testing.assert_array_equal(reward[:, 0], scale * np.array(ref["reward"]))
        for entity in ("/metrics/gap", "/metrics/carbody_acc"):
            np.testing.assert_array_equal(read_series(path, entity)[1],
                                          read_series(plain.recorder.paths[0], entity)[1])


def test_steps_the_trace_could_not_take_are_reported(tmp_path, monkeypatch):
    """Steps taken on the unwrapped environment are traced too; those that find the trace
    full are lost, and the recorder says so."""
    monkeypatch.delenv(ENV_VAR, raising=False)
    env = RerunRecorder(_make(), tmp_path / "rec", flush_steps=3)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    env.reset(seed=0)
    env.step(zero)
    for _ in range(4):  # past the recorder: two fill the trace, two are lost
        env.unwrapped.step(zero)
    with pytest.warns(RuntimeWarning, match="3 control steps were not recorded") as caught:
        env.step(zero)  # lost too; the recorder then hands the trace over
    assert caught[0].filename == __file__
    env.step(zero)
    env.close()
    steps, _ = read_series(env.recorder.paths[0], "/env/reward", timeline="env_step")
    np.testing.assert_array_equal(steps, [1, 2, 3, 4])


def test_unknown_signals_are_refused_when_the_recorder_is_made(tmp_path, monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)
    with pytest.raises(ValueError, match="got unknown nope"):
        RerunRecorder(_make(), tmp_path / "rec", signals=["gap", "nope"])
    assert not (tmp_path / "rec").exists()


def test_disabled_by_environment_variable(tmp_path, reference, monkeypatch):
    monkeypatch.setenv(ENV_VAR, "0")
    acts, ref = reference
    env = RerunRecorder(_make(), tmp_path / "off")
    got = _rollout(env, acts)
    env.close()
    assert env.recorder is None
    assert not (tmp_path / "off").exists()
    np.testing.assert_array_equal(np.array(got["obs"]), np.array(ref["obs"]))
    assert got["reward"] == ref["reward"]


def test_a_failing_write_is_raised_in_the_stepping_process(tmp_path, monkeypatch):
    """The writer process cannot create the recording (a file stands where its folder
    should be): ``wait`` raises with the writer's error instead of losing it silently."""
    monkeypatch.delenv(ENV_VAR, raising=False)
    (tmp_path / "blocker").write_text("not a folder")
    env = RerunRecorder(_make(), tmp_path / "blocker" / "rec")
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    with pytest.raises(RuntimeError, match="writing a rerun recording failed"):
        env.recorder.wait()
    env.close()  # the error was reported once; closing ends the writer cleanly
    assert not env.recorder._writer.running


def test_episodes_get_numbered_files(tmp_path, monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)
    env = RerunRecorder(_make(), tmp_path / "run.rrd", flush_steps=3)
    for seed in (1, 2):
        _rollout(env, _actions(env, 5), seed=seed, max_steps=5)
    env.close()
    assert env.recorder.paths == [tmp_path / "run-00000.rrd", tmp_path / "run-00001.rrd"]
    for k, p in enumerate(env.recorder.paths):
        assert [r.recording_id for r in RrdReader(str(p)).recordings()] == [f"run-{k:05d}"]
        steps, _ = read_series(p, "/env/reward", timeline="env_step")
        np.testing.assert_array_equal(steps, np.arange(1, 6))


def test_exception_in_the_loop_keeps_what_was_written(tmp_path, monkeypatch):
    """Periodic writes reach the disk while the loop runs (the writer thread sends each one
    as it is handed over; ``wait`` returns when it is there); the rest when the recorder
    goes."""
    monkeypatch.delenv(ENV_VAR, raising=False)
    env = RerunRecorder(_make(), tmp_path / "rec", flush_steps=4)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    env.reset(seed=0)
    with pytest.raises(RuntimeError, match="interrupted"):
        for k in range(10):
            env.step(zero)
            if k == 9:
                raise RuntimeError("interrupted")
    path = tmp_path / "rec" / "episode-00000.rrd"
    env.recorder.wait()
    steps, _ = read_series(path, "/env/reward", timeline="env_step")
    np.testing.assert_array_equal(steps, np.arange(1, 9))  # two writes of 4 steps
    assert read_series(path, "/metrics/gap")[1].shape[0] == 20  # 80 physics steps at 250 Hz
    del env
    gc.collect()
    steps, _ = read_series(path, "/env/reward", timeline="env_step")
    np.testing.assert_array_equal(steps, np.arange(1, 11))


SCRIPT = """
import sys
import numpy as np, gymnasium as gym
import limenv
from limenv.logging import RerunRecorder
env = RerunRecorder(gym.make("LimBridge-v0", **{kw}), sys.argv[1])
env.reset(seed=0)
for k in range(10):
    env.step(np.zeros(env.action_space.shape, dtype=np.float32))
raise RuntimeError("interrupted")
"""


def test_uncaught_exception_leaves_complete_file(tmp_path):
    """The exit handler writes the open episode after an uncaught exception."""
    script = tmp_path / "run.py"
    script.write_text(textwrap.dedent(SCRIPT.format(kw=repr(ENV_KW))))
    env = {k: v for k, v in os.environ.items() if k != ENV_VAR}
    proc = subprocess.run([sys.executable, str(script), str(tmp_path / "rec")],
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 1 and "interrupted" in proc.stderr
    path = tmp_path / "rec" / "episode-00000.rrd"
    steps, _ = read_series(path, "/env/reward", timeline="env_step")
    np.testing.assert_array_equal(steps, np.arange(1, 11))
    assert read_series(path, "/metrics/gap")[1].shape[0] == 25  # 100 physics steps, 250 Hz


def test_render_mode_rerun_records_each_episode(tmp_path, reference, monkeypatch):
    """gym.make(..., render_mode="rerun") writes one recording per episode to
    $LIMENV_RERUN_DIR and leaves the episode unchanged."""
    monkeypatch.setenv("LIMENV_RERUN_DIR", str(tmp_path))
    monkeypatch.delenv(ENV_VAR, raising=False)
    acts, ref = reference
    env = gym.make("LimBridge-v0", render_mode="rerun", **ENV_KW)
    out = _rollout(env, acts)
    env.close()
    np.testing.assert_array_equal(np.array(out["obs"]), np.array(ref["obs"]))
    path = tmp_path / "episode-00000.rrd"
    assert path.exists()
    rows = np.concatenate(ref["rows"])[::4]  # the default physics_rate, 250 Hz
    times, gap = read_series(path, "/metrics/gap")
    t = env.unwrapped.batch.schema.view(rows, "t")
    np.testing.assert_allclose(times, t, atol=1e-9)
    assert gap.shape[0] == rows.shape[0]



def test_check_env_leaves_no_recording_behind(tmp_path, monkeypatch):
    """gymnasium's check_env makes the env once per render mode and resets it without a
    step: the rerun render mode writes nothing then, in the default folder either."""
    from gymnasium.utils.env_checker import check_env

    monkeypatch.delenv("LIMENV_RERUN_DIR", raising=False)
    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.chdir(tmp_path)
    env = _make()
    check_env(env.unwrapped)
    env.close()
    gc.collect()
    assert list(tmp_path.iterdir()) == []


def test_render_mode_rerun_opens_an_episode_at_its_first_step(tmp_path, reference,
                                                             monkeypatch):
    """Episodes count the resets: a reset without a step writes no file and keeps its
    number; the next episode records from its reset state as before."""
    monkeypatch.setenv("LIMENV_RERUN_DIR", str(tmp_path))
    monkeypatch.delenv(ENV_VAR, raising=False)
    acts, ref = reference
    env = gym.make("LimBridge-v0", render_mode="rerun", **ENV_KW)
    env.reset(seed=3)  # episode 0: never stepped
    out = _rollout(env, acts[:10], max_steps=10)  # episode 1, reset with seed 11
    env.close()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["episode-00001.rrd"]
    steps, reward = read_series(tmp_path / "episode-00001.rrd", "/env/reward",
                                timeline="env_step")
    np.testing.assert_array_equal(steps, np.arange(1, 11))
    np.testing.assert_array_equal(reward.ravel(), np.array(out["reward"]))
    _, obs = read_series(tmp_path / "episode-00001.rrd", "/env/observation",
                         timeline="env_step")
    np.testing.assert_array_equal(obs[0], np.asarray(ref["obs"][0], dtype=np.float64))

# -- which episodes are recorded: gymnasium RecordVideo's trigger convention ----------------


class _Counter(gym.Env):
    """Episodes of the lengths in ``lengths`` (cycled); the observation is the step in the
    episode, the reward the step over all episodes."""

    observation_space = gym.spaces.Box(0.0, 1e6, (1,), dtype=np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)

    def __init__(self, lengths):
        self.lengths, self.episode, self.total = lengths, -1, 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.episode += 1
        self.k = 0
        return np.zeros(1, dtype=np.float32), {"t": 0.0}

    def step(self, action):
        self.k += 1
        self.total += 1
        over = self.k == self.lengths[self.episode % len(self.lengths)]
        return (np.array([self.k], dtype=np.float32), float(self.total), False, over,
                {"t": 0.01 * self.k})


def _expected_recordings(lengths, n_episodes, episode_trigger, step_trigger, length):
    """RecordVideo's rules, step by step (a reset ends a recording; a step trigger starts
    one at the state it reached; with ``length`` a recording takes that many steps), with
    the recorder's two limits: a recording ends with its episode, and a step trigger on an
    episode's last step starts nothing. Returns (file stem, first, last episode step)."""
    if episode_trigger is None and step_trigger is None:
        episode_trigger = lambda e: e < 1000 and round(e ** (1 / 3)) ** 3 == e  # noqa: E731
    out, step_id = [], -1
    for e in range(n_episodes):
        n = lengths[e % len(lengths)]
        cur = None
        if episode_trigger is not None and episode_trigger(e):
            cur = [f"episode-{e:05d}", 0, 0]
            out.append(cur)
        for k in range(1, n + 1):
            step_id += 1
            if cur is not None:
                cur[2] = k
                if k == n or k - cur[1] == length:
                    cur = None
            if step_trigger is not None and step_trigger(step_id) and k < n:
                cur = [f"episode-{e:05d}-step-{step_id:010d}", k, k]
                out.append(cur)
    return [tuple(r) for r in out]


def test_capped_cubic_schedule_is_record_videos_default():
    from limenv.logging import capped_cubic_schedule

    chosen = [e for e in range(5001) if capped_cubic_schedule(e)]
    assert chosen == [k ** 3 for k in range(10)] + [1000, 2000, 3000, 4000, 5000]
    try:
        from gymnasium.utils.save_video import capped_cubic_video_schedule
    except (ImportError, gym.error.DependencyNotInstalled):  # it needs moviepy
        return
    assert all(capped_cubic_video_schedule(e) == capped_cubic_schedule(e)
               for e in range(5001))


TRIGGERS = {
    "default": (None, None, 0),
    "every 7th episode": (lambda e: e % 7 == 0, None, 0),
    "every 11th step": (None, lambda s: s % 11 == 0, 0),
    "both, 2 steps long": (lambda e: e % 5 == 1, lambda s: s % 9 == 4, 2),
}


@pytest.mark.parametrize("name", list(TRIGGERS))
def test_triggers_choose_the_recorded_episodes_and_steps(tmp_path, monkeypatch, name):
    monkeypatch.delenv(ENV_VAR, raising=False)
    episode_trigger, step_trigger, length = TRIGGERS[name]
    lengths, n_episodes = (3, 5, 4), 30
    env = RerunRecorder(_Counter(lengths), tmp_path, episode_trigger=episode_trigger,
                        step_trigger=step_trigger, recording_length=length)
    for _ in range(n_episodes):
        env.reset()
        while not env.step(np.zeros(1, dtype=np.float32))[3]:
            pass
    env.close()
    want = _expected_recordings(lengths, n_episodes, episode_trigger, step_trigger, length)
    assert len(want) >= 4
    assert [p.stem for p in env.recorder.paths] == [stem for stem, _, _ in want]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"{s}.rrd" for s, _, _ in want)
    for path, (_, first, last) in zip(env.recorder.paths, want, strict=True):
        steps, obs = read_series(path, "/env/observation", timeline="env_step")
        np.testing.assert_array_equal(steps, np.arange(first, last + 1))
        np.testing.assert_array_equal(obs[:, 0], steps)  # the episode's own step numbers
        steps, _ = read_series(path, "/env/reward", timeline="env_step")
        np.testing.assert_array_equal(steps, np.arange(first + 1, last + 1))


def test_bad_triggers_are_refused(tmp_path):
    for kw in ({"episode_trigger": 5}, {"step_trigger": "often"}):
        with pytest.raises(TypeError, match=f"{next(iter(kw))} must be None or a function"):
            RerunRecorder(_Counter((3,)), tmp_path, **kw)
    with pytest.raises(ValueError, match="recording_length"):
        RerunRecorder(_Counter((3,)), tmp_path, recording_length=-1)


def test_recording_started_by_a_step_is_the_rest_of_the_full_recording(tmp_path, reference,
                                                                       monkeypatch):
    """A step trigger opens a recording mid-passage: from the state after that step (10 x 3
    physics steps, not a multiple of the 4 of the default rate) it holds exactly what the
    recording of the whole episode holds, on every timeline, traced or copied."""
    monkeypatch.delenv(ENV_VAR, raising=False)
    acts, _ = reference
    trigger = lambda s: s == 2  # noqa: E731  (the third step: episode step 3)
    envs = {"full": RerunRecorder(_make(), tmp_path / "full", episode_trigger=lambda e: True,
                                  flush_steps=7),
            "traced": RerunRecorder(_make(), tmp_path / "traced", step_trigger=trigger,
                                    flush_steps=7),
            "copied": RerunRecorder(_Same(_make()), tmp_path / "copied", step_trigger=trigger,
                                    flush_steps=7)}
    for env in envs.values():
        _rollout(env, acts)
        env.close()
    assert envs["traced"].recorder.paths == [tmp_path / "traced" / "episode-00000-step-"
                                             "0000000002.rrd"]
    full = _recorded(envs["full"].recorder.paths[0])
    first_row = {"/env/observation": 3, "/env/info": 3}  # the others start with step 4
    for name in ("traced", "copied"):
        got = _recorded(envs[name].recorder.paths[0])
        assert list(got) == list(full)
        for entity, (names, t, vals, steps) in full.items():
            keep = steps >= (31 if entity.startswith("/metrics") else first_row.get(entity, 4))
            assert got[entity][0] == names
            for a, b in zip(got[entity][1:], (t[keep], vals[keep], steps[keep]), strict=True):
                np.testing.assert_array_equal(a, b, err_msg=f"{name} {entity}")


def test_render_mode_rerun_records_the_default_schedule(tmp_path, monkeypatch):
    """render_mode="rerun" records the episodes 0, 1, 8, ... (RecordVideo's default), not
    every episode."""
    monkeypatch.setenv("LIMENV_RERUN_DIR", str(tmp_path))
    monkeypatch.delenv(ENV_VAR, raising=False)
    env = gym.make("LimBridge-v0", render_mode="rerun", **{**ENV_KW, "speed_kmh": 300.0})
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    for seed in range(10):
        env.reset(seed=seed)
        while not any(env.step(zero)[2:4]):
            pass
    env.close()
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "episode-00000.rrd", "episode-00001.rrd", "episode-00008.rrd"]
    assert [p.name for p in env.unwrapped._recorder.paths] == [
        "episode-00000.rrd", "episode-00001.rrd", "episode-00008.rrd"]
