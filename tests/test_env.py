"""LimBridge-v0: Gymnasium and SB3 conformance, solver equivalence, episode semantics,
vector environment equivalence.

Most tests use a short passage (one car, one uncalibrated span, 6 modes, 2 m run-in) so
that an episode is ~140 control steps; the paper configuration is used where the
property is about it (registration, TimeLimit).
"""

from __future__ import annotations

import math
import subprocess
import sys
import warnings

import env_oracle
import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.utils.env_match import check_environments_match
from gymnasium.vector import AutoresetMode

from limenv.bridge import BridgeConfig
from limenv.env import TERMS, LimBridgeEnv, LimBridgeVectorEnv
from limenv.env.reward import limit_step_cost
from limenv.sim import BatchSimulator, Scenario, Simulator
from limenv.sim.kernel import STATUS_COLLISION

ID = "LimBridge-v0"
SHORT_BRIDGE = BridgeConfig(n_spans=1, n_modes=6, calibrate=False)
SHORT = dict(n_cars=1, bridge=SHORT_BRIDGE, run_in=2.0, run_out=0.0, taper=2.0,
             speed_kmh=120.0)


def rollout(env, n, policy, seed=0):
    """Observations, rewards, flags and infos of ``n`` steps (resetting at episode ends)."""
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    out = []
    for _ in range(n):
        obs, r, term, trunc, info = env.step(policy(env))
        out.append((obs, r, term, trunc, info))
        if term or trunc:
            env.reset()
    return out


def zero(env):
    return np.zeros(env.action_space.shape, dtype=np.float32)


def test_registration_and_paper_passage_length():
    spec = gym.spec(ID)
    assert spec.entry_point == "limenv.env:LimBridgeEnv"
    assert spec.vector_entry_point == "limenv.env:LimBridgeVectorEnv"
    assert spec.max_episode_steps is None  # the environment ends each passage itself
    env = LimBridgeEnv()
    sim = BatchSimulator([Scenario(actuator_tau=0.01)])
    expected = math.ceil(sim.n_steps(0) / 10)
    assert env.longest_episode_steps == expected == 1224  # the card's number
    assert env.max_episode_steps is None
    assert env.dt == 0.01
    assert env.observation_space.shape == (4 * 24 + 2,)
    assert env.action_space.shape == (4 * 6,)


@pytest.mark.parametrize("control", ["suspension", "motor", "both"])
def test_check_env_warnings_as_errors(control):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(ID, control=control, **SHORT)
        check_env(env.unwrapped)
        env.reset(seed=0)
        env.step(env.action_space.sample())


def test_check_env_full_observation():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(ID, control="both", observation="full", **SHORT)
        check_env(env.unwrapped)
    n_modes = env.unwrapped.batch.shared.diag_a.shape[0]
    assert env.observation_space.shape == (30 + 8 + 2 * n_modes + 2,)


@pytest.mark.parametrize("contact", ["rigid", "hertz", "creep"])
def test_full_observation_reads_each_cars_own_state(contact):
    """Each car's entries come from its own block of the state: 15 DOF per car with rigid
    contact, 31 with 'hertz' (the free wheelsets and rails follow the 15 of the bodies), 39
    with 'creep' (and the wheelsets' lateral and yaw motion)."""
    env = gym.make(ID, observation="full", contact=contact, **dict(SHORT, n_cars=2)).unwrapped
    env.reset(seed=2)
    for _ in range(20):
        obs = env.step(np.zeros(env.action_space.shape, dtype=np.float32))[0]
    st, car = env._engine.sim.state, env._engine.sim.car
    assert st.u.shape[-1] == car.n_free == {"rigid": 15, "hertz": 31, "creep": 39}[contact]
    for c in range(2):
        for body, motion in (("car body", "z"), ("rear bogie", "pitch")):
            i = env.observation_labels.index(f"car {c} {body} {motion} u")
            k = car.dof_names.index(f"{body} {motion}")
            assert obs[i] == np.float32(st.u[0, c, k] / 0.01)  # DISP scale
        assert st.u[0, c, car.dof_names.index("car body z")] != 0.0


def test_sb3_check_env():
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_checker.check_env(gym.make(ID, **SHORT).unwrapped, warn=True)


def test_determinism_across_episodes():
    kw = dict(SHORT, speed_kmh=(110.0, 130.0), load=("AW0", "AW2"))
    check_environments_match(gym.make(ID, **kw), gym.make(ID, **kw), num_steps=300, seed=7)


def test_reset_seed_reproduces_and_seeds_differ():
    env = gym.make(ID, **SHORT)
    a = rollout(env, 30, zero, seed=3)
    b = rollout(env, 30, zero, seed=3)
    c = rollout(env, 30, zero, seed=4)
    assert all(np.array_equal(x[0], y[0]) for x, y in zip(a, b, strict=True))
    assert not all(np.array_equal(x[0], y[0]) for x, y in zip(a, c, strict=True))


@pytest.mark.parametrize("control", ["suspension", "both"])
def test_zero_action_episode_is_the_passive_simulator_bit_for_bit(control):
    env = gym.make(ID, control=control, **SHORT)
    env.reset(seed=11)
    u = env.unwrapped
    assert u.batch.n_steps(0) % 10 != 0  # the last control step is a short one
    rows, n, trunc = [], 0, False
    while not trunc:
        _, _, term, trunc, _ = env.step(zero(env))
        assert not term
        rows.append(u.last_outputs)
        n += 1
    assert n == u.episode_steps == math.ceil(u.batch.n_steps(0) / 10)
    rows = np.concatenate(rows)
    passive = Simulator(u.scenario).run(rng=np.random.default_rng(11))
    assert rows.shape == passive.rows.shape
    assert np.array_equal(rows, passive.rows)
    assert u.results(rows).paper_maxima() == passive.paper_maxima()


def test_reward_is_minus_the_weighted_sum_of_its_terms():
    env = gym.make(ID, control="both", **SHORT)
    w = env.unwrapped.reward_weights
    assert set(w) == set(TERMS)
    for _, r, _, _, info in rollout(env, 150, lambda e: e.action_space.sample()):
        assert r == -sum(w[k] * info[f"reward_{k}"] for k in TERMS)
        assert info["cost"] == sum(info["costs"].values()) >= 0.0
        assert all(info[f"reward_{k}"] >= 0.0 for k in TERMS)


def test_info_reads_every_key_from_its_column():
    """The info dict is written out by hand: each key must come from the evaluation-output
    column of its name, and no key may be missing or extra."""
    from limenv.env._kernels import FIELDS
    from limenv.env.core import info_from_row
    from limenv.env.reward import COSTS, SIGNALS

    info = info_from_row([float(i) for i in range(len(FIELDS))], 70.0)
    plain = {f"reward_{k}": k for k in TERMS} | {"cost": "cost"} | {
        k: k for k in (*SIGNALS, "t", "x_front", "status", "action_clipped")}
    assert set(info) == set(plain) | {"costs", "speed_kmh"}
    for key, field in plain.items():
        assert info[key] == FIELDS.index(field), key
    assert info["costs"] == {k: FIELDS.index(f"cost_{k}") for k in COSTS}
    assert type(info["status"]) is int and type(info["action_clipped"]) is int
    assert info["speed_kmh"] == 70.0


def _flat(info: dict) -> dict:
    return {f"{k}/{s}" if isinstance(v, dict) else k: x
            for k, v in info.items() for s, x in (v.items() if isinstance(v, dict) else [(0, v)])}


def test_trace_records_what_the_steps_return():
    """``start_trace``: the compiled step copies every step's observation, clipped action,
    reward and info values, and the solver rows of the physics steps 0, 3, 6, ... of the
    episode into the trace, equal to what ``step`` and ``last_outputs`` give; ``take``
    empties it, a full trace records nothing more (counted), and the episode is the same
    as without the trace."""
    env, plain = (gym.make(ID, control="both", **SHORT) for _ in range(2))
    base = env.unwrapped
    with pytest.raises(RuntimeError, match="reset"):
        base.start_trace(10)
    for e in (env, plain):
        e.reset(seed=4)
    for bad in (dict(capacity=0), dict(capacity=5, stride=0), dict(capacity=2.5)):
        with pytest.raises(ValueError, match="capacity|stride"):
            base.start_trace(**bad)
    trace = base.start_trace(16, stride=3)
    assert base.tracing
    with pytest.raises(RuntimeError, match="running"):
        base.start_trace(16)
    other = plain.unwrapped.start_trace(16)
    base.stop_trace(other)  # not this env's trace: this one runs on
    assert base.tracing
    base.stop_trace(trace)
    assert not base.tracing
    plain.unwrapped.stop_trace()
    trace = base.start_trace(16, stride=3)
    rng = np.random.default_rng(1)
    got, want, rows = [], [], []
    for k in range(base.episode_steps):
        raw = rng.uniform(-1.3, 1.3, env.action_space.shape)
        step = env.step(raw)
        assert all(np.array_equal(x, y) for x, y in zip(step[:4], plain.step(raw)[:4],
                                                        strict=True))
        want.append((step[0], raw.clip(-1, 1), step[1], _flat(step[4])))
        rows.append(base.last_outputs)
        if k == 52:  # full again at k = 47, 16 steps after the last take: 5 steps lost
            assert trace.full and trace.dropped == 5
            break
        if trace.full and len(got) < 2:
            got.append(trace.take())
    assert [d["env_step"][0] for d in got] == [1, 17]
    obs, act, rew, info = (np.array(x) for x in zip(*want[:32], strict=True))
    np.testing.assert_array_equal(np.concatenate([d["obs"] for d in got]), obs)
    np.testing.assert_array_equal(np.concatenate([d["action"] for d in got]), act)
    np.testing.assert_array_equal(np.concatenate([d["reward"] for d in got]), rew)
    values = np.concatenate([d["info"] for d in got])
    names = list(trace.info_names)
    assert set(names) == set(info[0])
    for j, name in enumerate(names):
        np.testing.assert_array_equal(values[:, j], [i[name] for i in info], err_msg=name)
    np.testing.assert_array_equal(np.concatenate([d["t"] for d in got]), [i["t"] for i in info])
    all_rows = np.concatenate(rows[:32])
    np.testing.assert_array_equal(np.concatenate([d["rows"] for d in got]), all_rows[::3])
    base.stop_trace()
    assert not base.tracing
    env.step(zero(env))
    assert trace.held == 16 and trace.dropped == 5


def naive_observation(e) -> np.ndarray:
    """The observation as its definition states it: the concatenated source vector of
    ``SourceLayout``, each entry picked, offset, scaled, clipped, NaN set to 0."""
    from limenv.env.observation import OBS_BOUND

    st, B, om = e.sim.state, e.size, e.obs_map
    src = np.concatenate([e.episode.last_row, st.u.reshape(B, -1), st.ud.reshape(B, -1),
                          st.udd.reshape(B, -1), st.f_act.reshape(B, -1), e.episode.currents, st.q,
                          st.qd, e.sim.passages.speed[:, None]], axis=1)
    assert src.shape[1] == om.src.size
    x = (src[:, om.index] - om.offset) * om.scale
    return np.where(np.isnan(x), 0.0, np.clip(x, -OBS_BOUND, OBS_BOUND)).astype(np.float32)


@pytest.mark.parametrize("observation", ["sensors", "full"])
def test_one_call_step_equals_the_step_by_step_path(observation):
    """The compiled one-call control step (``PassageBatch.step``) against its twin: the
    controls computed here, the separate calls it stands for (physics steps, evaluation)
    and the observation computed naively from its definition. Equal bit for bit, with
    random actions of every kind, some clipped, to the end of the passage (whose last step
    is shorter)."""
    fused, twin = (gym.make(ID, control="both", observation=observation, **SHORT).unwrapped
                   for _ in range(2))
    rng = np.random.default_rng(3)
    for env in (fused, twin):
        env.reset(seed=5)
    e1, e2 = fused._engine, twin._engine
    for _ in range(fused.episode_steps):
        raw = rng.uniform(-1.2, 1.2, (1, e1.n_action))
        got = e1.step(raw.copy())  # clips in place
        a = raw.clip(-1, 1)
        clipped = (np.abs(raw) > 1).sum(axis=1)
        # the controls as the action space defines them (control="both")
        e2.episode.forces[:] = a[:, :e2.n_susp] * e2.act_limits
        e2.episode.currents[:] = 1.0 + e2.cfg.current_delta * a[:, e2.n_susp:]
        env_oracle.advance(e2)  # also the last, shorter step of the passage
        want = (*env_oracle.evaluate_arrays(e2, a, clipped), naive_observation(e2), clipped)
        np.testing.assert_array_equal(e2.observe(), want[-2])
        for x, y in zip(got, want, strict=True):
            np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(e1.episode.step_rows, e2.episode.step_rows)
        if got[3][0] or got[4][0]:
            break
    assert got[4][0]  # truncated at the end of the passage


@pytest.mark.parametrize("parallel", [False, True])
def test_passages_that_end_early_take_their_own_step_count(parallel):
    """Passages of one batch at different speeds end in different control steps, within a
    control step: the compiled step (one call, a physics step count per passage) against
    the oracle that steps the batch level by level and holds the finished passages by
    saving and restoring their state. Equal bit for bit: rows, state, evaluation,
    observation, through every passage's last step and on past it."""
    kw = dict(SHORT, speed_kmh=(100.0, 130.0), load=("AW0", "AW2"), control="both")
    fused, twin = (LimBridgeVectorEnv(3, parallel=parallel, **kw) for _ in range(2))
    for env in (fused, twin):
        env.reset(seed=11)
    e1, e2 = fused._engine, twin._engine
    assert len(set(e1.episode.n_phys % e1.substeps)) > 1  # the passages end at different substeps
    rng = np.random.default_rng(4)
    for _ in range(int(e1.episode.n_phys.max() // e1.substeps) + 2):
        raw = rng.uniform(-1.2, 1.2, (3, e1.n_action))
        got = e1.step(raw.copy())
        a = raw.clip(-1, 1)
        env_oracle.apply_controls(e2, a)
        env_oracle.advance(e2)
        want = (*env_oracle.evaluate_arrays(e2, a, (np.abs(raw) > 1).sum(axis=1)),
                naive_observation(e2))
        for x, y in zip(got, want, strict=False):
            np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(e1.episode.step_rows, e2.episode.step_rows)
        for f in env_oracle.STATE_FIELDS:
            np.testing.assert_array_equal(getattr(e1.sim.state, f), getattr(e2.sim.state, f))
    assert (e1.episode.taken >= e1.episode.n_phys).all()


def test_truncation_at_the_end_of_the_passage_matches_the_time_limit():
    env = gym.make(ID)  # paper passage: the TimeLimit and the passage end coincide
    env.reset(seed=0)
    u = env.unwrapped
    flags = [env.step(zero(env))[2:4] for _ in range(u.episode_steps)]
    assert flags[-1] == (False, True)
    assert not any(t or tr for t, tr in flags[:-1])
    assert u.batch.state.t[0] == pytest.approx(u.batch.n_steps(0) * 1e-3, rel=1e-12)


def test_step_after_the_end_raises():
    env = LimBridgeEnv(**SHORT)
    env.reset(seed=0)
    for _ in range(env.episode_steps):
        env.step(zero(env))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(zero(env))


def test_motor_striking_the_plate_terminates_with_the_failure_penalty():
    env = LimBridgeEnv(control="motor", current_delta=0.9, **SHORT)
    env.reset(seed=0)
    full = np.ones(env.action_space.shape, dtype=np.float32)
    steps = 0
    while True:
        _, r, term, trunc, info = env.step(full)
        steps += 1
        if term or trunc:
            break
    assert term and not trunc
    assert info["status"] == STATUS_COLLISION
    left = env.episode_steps - steps
    assert info["reward_failure"] == 1 + left
    w = env.reward_weights
    assert w["failure"] == limit_step_cost(w)
    # failing pays at least the limit cost of this step and of every step left
    assert r <= -w["failure"] * (1 + left)
    assert env.observation_space.contains(env.unwrapped._engine.observe()[0])


def test_actions_are_validated_and_clipped():
    env = LimBridgeEnv(control="both", **SHORT)
    n = env.action_space.shape[0]
    env.reset(seed=0)
    for bad in (np.zeros(n + 1), np.zeros((1, n)), np.full(n, np.nan), np.full(n, np.inf),
                "x"):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)
    big = np.full(n, 3.0, dtype=np.float32)
    big[0] = -0.5
    obs_big, r_big, *_, info_big = env.step(big)
    assert info_big["action_clipped"] == n - 1
    env.reset(seed=0)
    one = np.ones(n, dtype=np.float32)
    one[0] = -0.5
    obs_one, r_one, *_, info_one = env.step(one)
    assert info_one["action_clipped"] == 0
    assert np.array_equal(obs_big, obs_one) and r_big == r_one


def test_suspension_action_drives_the_actuators_through_the_lag():
    env = LimBridgeEnv(**SHORT)  # actuator_tau = 10 ms, one control step = 10 ms
    env.reset(seed=0)
    a = np.zeros(6, dtype=np.float32)
    a[0], a[2] = 1.0, -0.5
    env.step(a)
    f = env.batch.state.f_act[0, 0]
    lag = 1.0 - math.exp(-1e-3 / 0.01)
    expected = 1.0 - (1.0 - lag) ** 10  # ten first-order steps towards the command
    assert f[0] == pytest.approx(10e3 * expected, rel=1e-12)
    assert f[2] == pytest.approx(-0.5 * 5e3 * expected, rel=1e-12)
    assert f[1] == f[3] == f[4] == f[5] == 0.0


def test_scenario_sampling_and_reset_options():
    env = LimBridgeEnv(**dict(SHORT, speed_kmh=(100.0, 130.0), load=("AW0", "AW2")))
    speeds, loads = set(), set()
    for s in range(12):
        _, info = env.reset(seed=s)
        assert 100.0 <= info["speed_kmh"] <= 130.0
        assert env.scenario.speed_kmh == info["speed_kmh"]
        speeds.add(info["speed_kmh"])
        loads.add(env.scenario.load)
        assert env.episode_steps == math.ceil(env.batch.n_steps(0) / 10)
    assert len(speeds) == 12 and loads == {"AW0", "AW2"}
    env.reset(seed=0, options={"speed_kmh": 100.0})
    assert env._engine.passage_steps(100.0) == env.batch.n_steps(0)
    assert env.longest_episode_steps == env.episode_steps  # the slowest passage
    _, info = env.reset(seed=0, options={"speed_kmh": 90.0, "load": "AW0",
                                         "irregularity": "none"})
    assert info["speed_kmh"] == 90.0 and env.scenario.load == "AW0"
    assert env.scenario.irregularity == "none"
    _, info = env.reset(seed=0)
    assert info["speed_kmh"] != 90.0
    with pytest.raises(ValueError, match="reset option"):
        env.reset(options={"n_cars": 2})
    with pytest.raises(ValueError, match="options\\['speed_kmh'\\]"):
        env.reset(options={"speed_kmh": -1.0})


def test_bad_keywords_are_rejected():
    for kw, match in ((dict(ctrl_dt=0.0105), "integer"), (dict(control="brakes"), "control"),
                      (dict(speed_kmh=(90.0, 80.0)), "speed_kmh"), (dict(load="AW9"), "load"),
                      (dict(irregularity="cobbles"), "irregularity"),
                      (dict(current_delta=1.5), "current_delta")):
        with pytest.raises(ValueError, match=match):
            LimBridgeEnv(**dict(SHORT, **kw))


def test_observations_stay_in_the_space_and_render():
    env = gym.make(ID, control="both", observation="full", render_mode="rgb_array", **SHORT)
    for obs, *_ in rollout(env, 60, lambda e: e.action_space.sample()):
        assert env.observation_space.contains(obs)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert len(env.unwrapped.observation_labels) == env.observation_space.shape[0]


def _infos_equal(a, b):
    assert a.keys() == b.keys()
    for k in a:
        if isinstance(a[k], dict):
            _infos_equal(a[k], b[k])
        elif a[k].dtype == object:
            for x, y in zip(a[k], b[k], strict=True):
                assert (x is None and y is None) or np.array_equal(x, y)
        else:
            assert a[k].dtype == b[k].dtype, k
            assert np.array_equal(a[k], b[k]), k


FAILING = dict(SHORT, control="motor", current_delta=0.9, speed_kmh=(110.0, 130.0))


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("kw", [dict(SHORT, speed_kmh=(110.0, 130.0)), FAILING],
                         ids=["truncations", "terminations"])
def test_vector_env_equals_sync_vector_env(mode, kw):
    assert_vector_env_equals_sync(mode, kw, failing=kw is FAILING)


def assert_vector_env_equals_sync(mode, kw, failing):
    """The native vector env and a SyncVectorEnv of ``kw`` step alike over 320 steps of
    random actions (mostly +1 when ``failing``), through at least one episode end each."""
    n = 3
    native = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point",
                          autoreset_mode=mode, **kw)
    sync = gym.make_vec(ID, num_envs=n, vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": mode}, **kw)
    assert isinstance(native.unwrapped, LimBridgeVectorEnv)
    assert native.metadata["autoreset_mode"] == mode
    obs_a, info_a = native.reset(seed=5)
    obs_b, info_b = sync.reset(seed=5)
    assert np.array_equal(obs_a, obs_b)
    _infos_equal(info_a, info_b)
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(320):
        act = rng.uniform(-1.2, 1.2, native.action_space.shape).astype(np.float32)
        if failing:
            act = np.where(rng.random(act.shape) < 0.9, 1.0, act).astype(np.float32)
        a = native.step(act)
        b = sync.step(act)
        for x, y in zip(a[:4], b[:4], strict=True):
            assert x.dtype == y.dtype and np.array_equal(x, y)
        _infos_equal(a[4], b[4])
        ends += int(np.sum(a[2] | a[3]))
    assert ends >= n


def test_async_vector_env_smoke():
    env = gym.make_vec(ID, num_envs=2, vectorization_mode="async", **SHORT)
    try:
        obs, _ = env.reset(seed=0)
        obs2, r, term, trunc, info = env.step(env.action_space.sample())
        assert obs2.shape == (2, 26) and r.shape == (2,) and "cost" in info
    finally:
        env.close()


def test_module_prefix_make_in_a_fresh_interpreter():
    code = ("import sys, gymnasium as gym\n"
            "assert 'limenv' not in sys.modules\n"
            "env = gym.make('limenv:LimBridge-v0', n_cars=1, n_modes=6, run_in=2.0)\n"
            "obs, _ = env.reset(seed=0)\n"
            "obs, r, term, trunc, info = env.step(env.action_space.sample())\n"
            "assert env.spec.max_episode_steps is None and obs.shape == (26,)\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stderr


def test_sb3_adapter_matches_dummy_vec_env_and_trains():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    ours = assert_sb3_adapter_matches(dict(SHORT, speed_kmh=(110.0, 130.0)))
    model = PPO("MlpPolicy", ours, n_steps=32, batch_size=32, n_epochs=1, seed=0,
                device="cpu")
    model.learn(64)


def assert_sb3_adapter_matches(kw):
    """``LimBridgeSB3VecEnv`` of ``kw`` steps as ``make_vec_env``'s DummyVecEnv over 300
    random steps, through at least two episode ends; returns it."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv

    from limenv.env.sb3 import LimBridgeSB3VecEnv

    ours = LimBridgeSB3VecEnv(2, **kw)
    ref = make_vec_env(ID, n_envs=2, vec_env_cls=DummyVecEnv,
                       env_kwargs=dict(kw, render_mode=None))
    ours.seed(3)
    ref.seed(3)
    assert np.array_equal(ours.reset(), ref.reset())
    rng = np.random.default_rng(1)
    done_seen = 0
    for _ in range(300):
        act = rng.uniform(-1, 1, (2, 6)).astype(np.float32)
        oa, ra, da, ia = ours.step(act)
        ob, rb, db, ib = ref.step(act)
        assert np.array_equal(oa, ob) and np.array_equal(ra, rb) and np.array_equal(da, db)
        for x, y in zip(ia, ib, strict=True):
            assert x["TimeLimit.truncated"] == y["TimeLimit.truncated"]
            assert x["reward_carbody_acc"] == y["reward_carbody_acc"]
            assert ("terminal_observation" in x) == ("terminal_observation" in y)
            if "terminal_observation" in x:
                assert np.array_equal(x["terminal_observation"], y["terminal_observation"])
        done_seen += int(da.sum())
    assert done_seen >= 2
    return ours
