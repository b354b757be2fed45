"""LimBridge-v0 closer to service: bounded failure penalty, sensor noise and delay, actuator
rate limit, track preview, vehicle randomisation; each against an oracle (the spec's RMS,
the undelayed run shifted, a naive limiter, the irregularity table through scipy's
Hermite spline, the static deflection F/k), and the vector env and the SB3 adapter
against single environments with every feature on."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode
from scipy.interpolate import CubicHermiteSpline
from test_env import ID, SHORT, assert_sb3_adapter_matches, assert_vector_env_equals_sync

from limenv.env import LimBridgeEnv
from limenv.env.reward import limit_step_cost
from limenv.env.sensing import DATASHEET_NOISE, noise_rms
from limenv.sim.kernel import STATUS_COLLISION

EVERYTHING = dict(acc_noise_density=0.01, rate_noise_density=1e-3,
                  displacement_noise_density=1e-4, sensor_delay=2, preview_distance=6.0,
                  preview_spacing=1.5, wheelbase_preview=True, stiffness_tolerance=0.1,
                  damping_tolerance=0.1, payload_range=(0.0, 1.0))


def zeros(env):
    return np.zeros(env.action_space.shape, dtype=np.float32)


def run(env, actions, seed):
    """Observations of the reset and of each step with ``actions`` (stops at the end)."""
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, _, term, trunc, _ = env.step(a)
        out.append(obs)
        if term or trunc:
            break
    return np.array(out)


# -- failure penalty ------------------------------------------------------------------


def fail_run(env, seed, full_steps, then):
    """Return and end of an episode: action +1 for ``full_steps`` steps, then ``then``."""
    env.reset(seed=seed)
    full = np.ones(env.action_space.shape, dtype=np.float32)
    ret, k = 0.0, 0
    while True:
        _, r, term, trunc, info = env.step(full if k < full_steps else then(env))
        ret += r
        k += 1
        if term or trunc:
            return ret, k, term, info


def test_failure_costs_the_rest_of_the_passage_at_the_limits_and_no_more():
    env = LimBridgeEnv(control="motor", current_delta=0.9, **SHORT)
    w = env.reward_weights
    assert w["failure"] == limit_step_cost(w) == pytest.approx(2.1)
    ret, steps, term, info = fail_run(env, 0, 10**6, zeros)
    assert term and info["status"] == STATUS_COLLISION
    left = env.episode_steps - steps
    assert info["reward_failure"] == 1 + left
    # the bound: at least the limit cost of this step and of every step left ...
    fail_reward = -sum(w[k] * info[f"reward_{k}"] for k in w)
    assert fail_reward <= -w["failure"] * (1 + left)
    # ... and the scale: the failure term is at most the limit cost of a whole passage
    assert w["failure"] * info["reward_failure"] <= limit_step_cost(w) * env.episode_steps
    # every continuation that does not fail returns more than failing (same seed, the
    # same steps before): passive and random policies from each earlier step
    rng = np.random.default_rng(0)
    survived = 0
    for start in range(steps):
        for policy in (zeros, lambda e: rng.uniform(-1, 1, e.action_space.shape)):
            other, _, failed, _ = fail_run(env, 0, start, policy)
            if not failed:
                survived += 1
                assert other > ret
    assert survived >= 2


def test_failure_weight_keeps_its_keyword():
    env = LimBridgeEnv(control="motor", current_delta=0.9, w_failure=7.0, **SHORT)
    assert env.reward_weights["failure"] == 7.0
    _, steps, _, info = fail_run(env, 0, 10**6, zeros)
    assert info["reward_failure"] == 1 + env.episode_steps - steps


# -- sensor noise and delay -------------------------------------------------------------


def test_datasheet_noise_gives_the_documented_rms_per_step():
    from limenv.env.config import EnvConfig

    cfg = EnvConfig(**DATASHEET_NOISE)  # ctrl_dt 0.01: 50 Hz
    assert noise_rms(cfg, "car 0 body vertical acc front") == pytest.approx(1.73e-3, rel=3e-3)
    assert noise_rms(cfg, "car 0 front bogie lateral acc") == pytest.approx(1.73e-3, rel=3e-3)
    assert noise_rms(cfg, "car 0 body roll rate") == pytest.approx(4.94e-4, rel=3e-3)
    assert noise_rms(cfg, "car 0 stroke 2") == pytest.approx(2.24e-7, rel=3e-3)
    assert noise_rms(cfg, "car 0 motor 1 gap") == pytest.approx(2.24e-7, rel=3e-3)
    for label in ("car 0 actuator force 0", "speed", "car 0 motor 0 current"):
        assert noise_rms(cfg, label) == 0.0
    assert noise_rms(EnvConfig(**DATASHEET_NOISE, sensor_bandwidth=200.0),
                      "car 0 body roll rate") == pytest.approx(math.radians(0.004) * 200**0.5)


def test_noise_rms_matches_the_spec_over_many_steps_and_is_seeded():
    noise = dict(acc_noise_density=0.01, rate_noise_density=2e-4,
                 displacement_noise_density=5e-5)
    clean = LimBridgeEnv(**SHORT)
    noisy = LimBridgeEnv(**SHORT, **noise)
    labels = clean.observation_labels
    assert noisy.observation_labels == labels
    diffs = []
    for seed in range(6):
        a = run(clean, [zeros(clean)] * 10**4, seed)
        b = run(noisy, [zeros(clean)] * 10**4, seed)
        assert np.array_equal(b, run(noisy, [zeros(clean)] * 10**4, seed))  # reproducible
        diffs.append((b - a).astype(float))
    d = np.concatenate(diffs)
    scale = noisy._engine.obs_map.scale
    expected = np.array([noise_rms(noisy.config, k) for k in labels]) * np.abs(scale)
    kinds = {"acc": [], "rate": [], "disp": [], "none": []}
    for i, label in enumerate(labels):
        kind = ("acc" if " acc" in label else "rate" if label.endswith(" rate")
                else "disp" if ("stroke" in label or label.endswith(" gap")) else "none")
        kinds[kind].append(i)
    assert np.all(d[:, kinds["none"]] == 0.0)  # actuator forces, speed, position: exact
    for kind in ("acc", "rate", "disp"):
        cols = kinds[kind]
        assert len(cols) >= 2
        z = d[:, cols] / expected[cols]
        assert z.size > 1500
        assert np.sqrt(np.mean(z**2)) == pytest.approx(1.0, abs=0.05), kind
        assert abs(np.mean(z)) < 0.1, kind


@pytest.mark.parametrize("delay", [1, 3])
def test_delay_of_k_steps_is_the_undelayed_observation_k_steps_later(delay):
    rng = np.random.default_rng(4)
    plain = LimBridgeEnv(**SHORT)
    late = LimBridgeEnv(**SHORT, sensor_delay=delay)
    actions = [rng.uniform(-1, 1, plain.action_space.shape) for _ in range(60)]
    a = run(plain, actions, 9)
    b = run(late, actions, 9)
    assert np.array_equal(b[delay:], a[:-delay])
    assert all(np.array_equal(row, a[0]) for row in b[:delay])


def test_features_off_are_todays_environment():
    off = dict(acc_noise_density=0.0, rate_noise_density=0.0, displacement_noise_density=0.0,
               sensor_delay=0, preview_distance=0.0, wheelbase_preview=False,
               stiffness_tolerance=0.0, damping_tolerance=0.0, payload_range=None,
               force_rate_limit=None)
    env = LimBridgeEnv(**SHORT, **off)
    assert not env._interface.observes and not env._interface.rate_limit.active
    assert not env._engine.randomizer.active
    ref = LimBridgeEnv(**SHORT)
    rng = np.random.default_rng(2)
    actions = [rng.uniform(-1.3, 1.3, ref.action_space.shape) for _ in range(50)]
    assert np.array_equal(run(env, actions, 5), run(ref, actions, 5))
    assert env.observation_space == ref.observation_space
    assert "action_rate_limited" not in env.step(actions[0])[4]  # no rate limit, no key


# -- actuator rate limit ----------------------------------------------------------------


def test_rate_limit_bounds_each_command_change_as_a_naive_limiter_does():
    rate = 2.0e5  # N/s: 2 kN per 10 ms step, a fifth of the vertical force limit
    env = LimBridgeEnv(**SHORT, force_rate_limit=rate)
    limits = env._engine.act_limits
    step = rate * env.dt / limits
    env.reset(seed=1)
    rng = np.random.default_rng(3)
    prev = np.zeros(env.action_space.shape)
    held = limited = 0
    for k in range(80):
        a = rng.uniform(-1.5, 1.5, env.action_space.shape)
        if k % 4 == 0:  # a change within the limit: the command is the action
            a = prev + 0.5 * step * rng.uniform(-1.0, 1.0, env.action_space.shape)
        _, _, _, _, info = env.step(a.astype(np.float32))
        forces = env._engine.episode.forces[0]
        naive = np.clip(np.clip(a.astype(np.float32), -1, 1), prev - step, prev + step)
        assert np.allclose(forces / limits, naive, rtol=0, atol=1e-12)
        assert np.all(np.abs(forces / limits - prev) <= step + 1e-12)
        changed = naive != np.clip(a.astype(np.float32), -1, 1)
        held += int(np.sum(changed))
        assert info["action_rate_limited"] is bool(changed.any())
        limited += info["action_rate_limited"]
        prev = naive
        # clipped counts only entries reaching the actuator at the bound
        at_bound = (np.abs(a.astype(np.float32)) > 1) & (np.abs(naive) == 1)
        assert info["action_clipped"] == int(at_bound.sum())
    assert held > 100  # the limit acted
    assert limited == 60  # on every step but the ones within the limit


def test_current_rate_limit_and_bad_rate_limits():
    env = LimBridgeEnv(**SHORT, control="motor", current_rate_limit=5.0)  # 0.05 per step
    env.reset(seed=0)
    prev = np.ones(env.action_space.shape)
    for sign in (1, -1, 1):
        for _ in range(3):
            info = env.step(np.full(env.action_space.shape, sign, dtype=np.float32))[4]
            assert info["action_rate_limited"] is True
            cur = env._engine.episode.currents[0].copy()
            assert np.allclose(np.abs(cur - prev), 0.05, rtol=0, atol=1e-12)
            prev = cur
    with pytest.raises(ValueError, match="action must be finite"):
        env.step(np.full(env.action_space.shape, np.inf, dtype=np.float32))
    with pytest.raises(ValueError, match="force_rate_limit"):
        LimBridgeEnv(**SHORT, control="motor", force_rate_limit=1e5)
    with pytest.raises(ValueError, match="current_rate_limit must be > 0"):
        LimBridgeEnv(**SHORT, control="motor", current_rate_limit=0.0)


# -- preview ----------------------------------------------------------------------------


def _spline(env, comp):
    m = env.batch.passages
    x = m.irr_x0[0] + env.batch.shared.irr_dx * np.arange(m.irr.shape[1])
    return CubicHermiteSpline(x, m.irr[0, :, comp, 0], m.irr[0, :, comp, 1])


def test_preview_reads_the_irregularity_table_ahead_and_under_the_wheelsets():
    # 120 km/h: a 2 m wheelbase is 6 control steps
    env = LimBridgeEnv(**SHORT, preview_distance=5.0, preview_spacing=0.7,
                       wheelbase_preview=True)
    labels = env.observation_labels
    n_base = env._engine.obs_map.size
    ahead = 0.7 * np.arange(8)  # 0 ... 4.9 m
    assert labels[n_base:n_base + 8] == tuple(f"track vertical {d:g} m ahead" for d in ahead)
    assert labels[-1] == "car 0 wheelset 3 track roll"
    assert env.observation_space.shape == (n_base + 3 * (8 + 3),)
    obs = run(env, [zeros(env)] * 40, 3)
    axle = env.scenario.vehicle.axle_offsets()
    offsets = np.concatenate([ahead, axle[1:] - axle[0]])
    x0 = env.batch.x_front0
    speed = env.scenario.speed
    for k in (0, 10, 39):
        x = x0 + speed * k * env.dt + offsets
        for j, comp in enumerate((2, 0, 1)):  # vertical, lateral, roll
            want = _spline(env, comp)(x) / 1e-3
            got = obs[k, n_base + j * 11:n_base + (j + 1) * 11]
            assert np.allclose(got, want, rtol=1e-5, atol=1e-6)
    assert np.abs(obs[39, n_base:]).max() > 0.05  # the irregularity is there
    # what the front wheelset felt 2 m (6 steps) earlier is under wheelset 1 now
    ws1 = n_base + 8  # car 0 wheelset 1 track vertical
    assert np.allclose(obs[16:, ws1], obs[10:-6, n_base], rtol=1e-5, atol=1e-6)


def test_preview_at_grid_points_is_the_table_value():
    from limenv.env.preview import table_values

    rng = np.random.default_rng(0)
    irr = rng.normal(size=(2, 30, 3, 3))
    x0 = np.array([-3.0, 1.0])
    i = rng.integers(0, 30, (2, 5))
    x = x0[:, None] + 0.25 * i
    values = table_values(irr, x0, 0.25, x)
    assert np.allclose(values, irr[np.arange(2)[:, None], i, :, 0], rtol=0, atol=1e-13)
    # held at the ends
    past = table_values(irr, x0, 0.25, x0[:, None] + np.array([[-5.0, 100.0]]))
    assert np.allclose(past[:, 0], irr[:, 0, :, 0]) and np.allclose(past[:, 1], irr[:, -1, :, 0])


# -- vehicle randomisation --------------------------------------------------------------


def test_drawn_parameters_are_within_bounds_per_episode_and_seeded():
    env = LimBridgeEnv(**SHORT, stiffness_tolerance=0.1, damping_tolerance=0.15,
                       payload_range=(0.25, 0.75))
    nominal = LimBridgeEnv(**SHORT).config.scenario.vehicle
    seen = []
    for seed in range(6):
        env.reset(seed=seed)
        v = env.scenario.vehicle
        seen.append(v)
        tare, full = nominal.car_body_mass_for("AW0"), nominal.car_body_mass
        assert tare + 0.25 * (full - tare) <= v.car_body_mass <= tare + 0.75 * (full - tare)
        assert v.car_body_mass_for("AW0") == pytest.approx(tare)
        r = v.car_body_mass / full
        assert v.car_body_pitch_inertia == pytest.approx(r * nominal.car_body_pitch_inertia)
        for name, tol in (("secondary_vertical_stiffness", 0.1),
                          ("primary_lateral_stiffness", 0.1),
                          ("secondary_lateral_damping", 0.15)):
            assert abs(getattr(v, name) / getattr(nominal, name) - 1) <= tol
        # the static wheel loads carry the drawn car-body mass
        loads = env.batch.passages.P_static[0].sum()
        ref = LimBridgeEnv(**SHORT).batch.passages.P_static[0].sum()
        assert loads - ref == pytest.approx((v.car_body_mass - full) * v.gravity, rel=1e-9)
    assert len({v.secondary_vertical_stiffness for v in seen}) == 6
    env.reset(seed=3)
    assert env.scenario.vehicle == seen[3]
    # the same track and speed as without randomisation
    plain = LimBridgeEnv(**SHORT)
    plain.reset(seed=3)
    assert np.array_equal(plain.batch.passages.irr, env.batch.passages.irr)


def test_drawn_secondary_stiffness_reaches_the_static_deflection():
    """Equal vertical actuator forces F on a car at rest on a perfect track: each secondary
    spring deflects by F / k2v in equilibrium, whatever the rest of the car."""
    kw = dict(SHORT, irregularity="none", run_in=150.0, taper=0.0, speed_kmh=60.0,
              stiffness_tolerance=0.3)
    env = LimBridgeEnv(**kw)
    names = env.batch.car.actuator_names
    vertical = np.array(["lateral" not in n for n in names])
    action = np.where(vertical, 0.5, 0.0).astype(np.float32)
    force = 0.5 * env.config.max_vertical_force
    schema = env.batch.schema
    strokes = []
    for seed in (0, 1):
        env.reset(seed=seed)
        for _ in range(700):  # 7 s: the car-body bounce (about 1 Hz, 30 % damping) settles
            env.step(action)
        row = env.last_outputs[-1]
        k = env.scenario.vehicle.secondary_vertical_stiffness
        stroke = np.array([row[schema.column("stroke", 0, a)] for a in range(len(names))])
        assert np.allclose(np.abs(stroke[vertical]), force / k, rtol=2e-3)
        strokes.append(np.abs(stroke[vertical]).mean())
    assert abs(strokes[0] / strokes[1] - 1) > 0.02  # the draws differ, so do the strokes


def test_randomisation_checks():
    with pytest.raises(ValueError, match="payload_range"):
        LimBridgeEnv(**SHORT, payload_range=(0.0, 1.0), load="AW0")
    env = LimBridgeEnv(**SHORT, payload_range=(0.0, 1.0))
    with pytest.raises(ValueError, match="options\\['load'\\] must be 'AW2'"):
        env.reset(seed=0, options={"load": "AW0"})
    with pytest.raises(ValueError, match="stiffness_tolerance must be in"):
        LimBridgeEnv(**SHORT, stiffness_tolerance=0.6)
    with pytest.raises(ValueError, match="payload_range\\[1\\] must be in"):
        LimBridgeEnv(**SHORT, payload_range=(0.5, 0.2))
    with pytest.raises(ValueError, match="observation='sensors'"):
        LimBridgeEnv(**SHORT, observation="full", acc_noise_density=1e-3)
    with pytest.raises(ValueError, match="sensor_delay must be an integer in"):
        LimBridgeEnv(**SHORT, sensor_delay=-1)
    with pytest.raises(ValueError, match="preview_spacing must be in"):
        LimBridgeEnv(**SHORT, preview_distance=1.0, preview_spacing=0.0)
    with pytest.raises(ValueError, match="at most 1000 preview points"):
        LimBridgeEnv(**SHORT, preview_distance=100.0, preview_spacing=0.01)
    with pytest.raises(TypeError, match="wheelbase_preview must be True or False"):
        LimBridgeEnv(**SHORT, wheelbase_preview=1)


# -- conventions with every feature on --------------------------------------------------


def test_checkers_are_clean_with_every_feature_on():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(ID, control="both", force_rate_limit=2e5, current_rate_limit=5.0,
                       **SHORT, **EVERYTHING)
        check_env(env.unwrapped)
        env.reset(seed=0)
        env.step(env.action_space.sample())
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_checker.check_env(gym.make(ID, **SHORT, **EVERYTHING).unwrapped, warn=True)


FEATURES = dict(SHORT, speed_kmh=(110.0, 130.0), force_rate_limit=3e5, **EVERYTHING)
FAILING = dict(SHORT, control="motor", current_delta=0.9, speed_kmh=(110.0, 130.0),
               current_rate_limit=20.0, **EVERYTHING)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("kw", [FEATURES, FAILING], ids=["truncations", "terminations"])
def test_vector_env_equals_sync_vector_env_with_every_feature_on(mode, kw):
    assert_vector_env_equals_sync(mode, kw, failing=kw is FAILING)
    env = gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point", **kw)
    assert env.unwrapped.observation_labels == LimBridgeEnv(**kw).observation_labels


def test_sb3_adapter_matches_dummy_vec_env_with_every_feature_on():
    pytest.importorskip("stable_baselines3")
    assert_sb3_adapter_matches(FEATURES)


def test_vector_env_reports_the_rate_limit_per_sub_env():
    env = gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point",
                       force_rate_limit=2.0e5, **SHORT)
    env.reset(seed=4)
    n = env.single_action_space.shape[0]
    step = 2.0e5 * env.unwrapped.dt / env.unwrapped._engine.act_limits
    for k in range(4):
        small = 0.5 * step * (k + 1) / 4  # within the limit from the last command
        big = np.full(n, 1.0 if k % 2 == 0 else -1.0)  # beyond it
        actions = np.stack([small, big]).astype(np.float32)
        infos = env.step(actions)[4]
        assert infos["action_rate_limited"].tolist() == [False, True]
        assert infos["_action_rate_limited"].tolist() == [True, True]
    env.close()
