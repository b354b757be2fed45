"""Named tasks of LimBridge-v0 (``limenv.env.tasks``): presets, overrides, refusals."""

import gymnasium as gym
import numpy as np
import pytest

import limenv  # noqa: F401
from limenv.env import EnvConfig, LimBridgeVectorEnv
from limenv.env.sensing import DATASHEET_NOISE
from limenv.env.tasks import PENDING, get_task

ID = "LimBridge-v0"
# the first round's training scenario (agents/hyperparams/ppo.yml), written out
NOMINAL = {"n_cars": 1, "n_modes": 8, "speed_kmh": (50.0, 90.0), "load": ("AW0", "AW2")}


def _steps(env, n, seed=3):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    action = np.full(env.action_space.shape, 0.3, dtype=np.float32)
    for _ in range(n):
        obs, reward, *_ = env.step(action)
        out.append(np.append(obs, reward))
    return out


def test_nominal_is_the_training_scenario_bit_for_bit():
    task = gym.make(ID, task="nominal")
    explicit = gym.make(ID, **NOMINAL)
    assert task.unwrapped.config == explicit.unwrapped.config
    for a, b in zip(_steps(task, 5), _steps(explicit, 5), strict=True):
        assert np.array_equal(a, b)


def test_service_has_the_datasheet_noise_delay_rate_limits_randomisation_and_speeds():
    cfg = gym.make(ID, task="service").unwrapped.config
    for name, value in DATASHEET_NOISE.items():
        assert getattr(cfg, name) == value
    assert cfg.sensor_delay == 1
    # zero to the 10 kN limit in 20 ms
    assert cfg.force_rate_limit == pytest.approx(cfg.max_vertical_force / 0.02)
    assert cfg.current_rate_limit is None  # no motor currents with control='suspension'
    assert cfg.payload_range == (0.0, 1.0)
    assert cfg.stiffness_tolerance == cfg.damping_tolerance == 0.15
    assert cfg.speed_range == (40.0, 100.0)
    both = gym.make(ID, task="service", control="both").unwrapped.config
    assert both.current_rate_limit == pytest.approx(both.current_delta / 0.02)
    assert both.force_rate_limit == cfg.force_rate_limit
    motor = gym.make(ID, task="service", control="motor").unwrapped.config
    assert motor.force_rate_limit is None and motor.current_rate_limit is not None
    assert get_task("service").n_eval_passages >= 60


def test_given_keywords_override_the_task_and_every_env_takes_it():
    cfg = gym.make(ID, task="service", speed_kmh=70.0, sensor_delay=0).unwrapped.config
    assert cfg.speed_kmh == 70.0 and cfg.sensor_delay == 0
    assert cfg.acc_noise_density == DATASHEET_NOISE["acc_noise_density"]
    vec = LimBridgeVectorEnv(2, task="service")
    assert vec.config == EnvConfig.from_kwargs({"task": "service"})
    vec.close()


def test_unknown_and_pending_tasks_are_refused_by_name(monkeypatch):
    with pytest.raises(ValueError, match="task must be one of 'nominal', 'service', 'curve'"):
        gym.make(ID, task="hard")
    monkeypatch.setitem(PENDING, "tunnel", "the tunnel's aerodynamics")
    with pytest.raises(ValueError, match="task='tunnel' needs the tunnel's aerodynamics"):
        gym.make(ID, task="tunnel")
    with pytest.raises(ValueError, match="accepted: .*task"):
        gym.make(ID, tsak="service")


def test_curve_is_service_on_the_curved_paper_case_within_the_cant_deficiency_limit():
    """The curve task: the service task's sensing, actuators and spread on the curve of
    PAPER_CASE_CURVED; its speeds keep the cant deficiency h_eq - h (h_eq = 2 b0 V^2 /
    (g R)) within the metros' 110 mm and the cant excess within 80 mm; 64 held-out
    passages."""
    from limenv.sim.presets import PAPER_CASE_CURVED

    cfg = gym.make(ID, task="curve").unwrapped.config
    service = gym.make(ID, task="service").unwrapped.config
    sc = cfg.scenario
    assert (sc.curve_radius, sc.cant, sc.transition) == (
        PAPER_CASE_CURVED.curve_radius, PAPER_CASE_CURVED.cant, PAPER_CASE_CURVED.transition)
    for name in ("sensor_delay", "force_rate_limit", "payload_range", "stiffness_tolerance",
                 *DATASHEET_NOISE):
        assert getattr(cfg, name) == getattr(service, name)
    b0, g = sc.creep.half_spacing, sc.vehicle.gravity
    h_eq = [2 * b0 * (v / 3.6) ** 2 / (g * sc.curve_radius) for v in cfg.speed_range]
    deficiency = 1e3 * np.array(h_eq) - sc.cant
    assert deficiency[0] > -80.0 and deficiency[1] < 110.0
    task = get_task("curve")
    assert task.n_eval_passages >= 60 and not set(task.eval_seeds) & set(task.tune_seeds)
    assert min(task.eval_speeds) >= cfg.speed_range[0]
    assert max(task.eval_speeds) <= cfg.speed_range[1]
