"""The flat rl-zoo3 hyperparameter file, read as rl-zoo3's ExperimentManager reads it
(rl_zoo3/exp_manager.py: read_hyperparameters, _preprocess_hyperparams,
_preprocess_normalization, create_envs), without rl-zoo3 itself."""

from pathlib import Path

import gymnasium as gym
import torch as th
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize
from torch import nn

import limenv  # noqa: F401  (--gym-packages limenv)

ZOO = Path(__file__).parents[1] / "agents" / "zoo" / "ppo.yml"
ZOO_KEYS = ("n_timesteps", "n_envs", "normalize", "frame_stack", "env_wrapper",
            "vec_env_wrapper", "callback", "monitor_kwargs")  # rl-zoo3's own keys


def zoo_preprocess(entry: dict) -> tuple[dict, dict, int]:
    """(PPO keyword arguments, VecNormalize keyword arguments, n_envs) as rl-zoo3 makes them."""
    hp = dict(entry)
    n_envs = hp.get("n_envs", 1)
    for key in ("learning_rate", "clip_range", "clip_range_vf", "delta_std"):
        if isinstance(hp.get(key), str):
            schedule, initial = hp[key].split("_")
            assert schedule == "lin"
            hp[key] = lambda progress, v=float(initial): progress * v
    normalize = hp.pop("normalize", False)
    norm = eval(normalize, {"nn": nn, "th": th}) if isinstance(normalize, str) else {}
    if "gamma" in hp and (normalize or norm):
        norm["gamma"] = hp["gamma"]
    if isinstance(hp.get("policy_kwargs"), str):
        hp["policy_kwargs"] = eval(hp["policy_kwargs"], {"nn": nn, "th": th})
    for key in ZOO_KEYS:
        hp.pop(key, None)
    return hp, norm, n_envs


def test_the_flat_file_has_rl_zoo3s_layout():
    table = yaml.safe_load(ZOO.read_text())
    assert list(table) == ["LimBridge-v0"]  # keyed by the environment id alone
    entry = table["LimBridge-v0"]
    assert all(not isinstance(v, dict) for v in entry.values())  # flat: no nested entries
    assert isinstance(entry["policy_kwargs"], str) and isinstance(entry["normalize"], str)
    assert isinstance(entry["n_timesteps"], float) and entry["n_envs"] == 16
    own = yaml.safe_load((ZOO.parents[1] / "hyperparams" / "ppo.yml").read_text())
    nested = own["LimBridge-v0"]["suspension"]
    for key, value in entry.items():
        if key not in ("normalize", "policy_kwargs"):
            assert value == nested[key], key  # the same settings as agents.train's


def test_rl_zoo3_builds_ppo_on_the_service_task_from_it():
    hp, norm, n_envs = zoo_preprocess(yaml.safe_load(ZOO.read_text())["LimBridge-v0"])
    assert norm == {"norm_obs": True, "norm_reward": True, "gamma": 0.98}
    assert hp["policy_kwargs"]["activation_fn"] is nn.Tanh
    spec = gym.spec("LimBridge-v0")
    venv = make_vec_env(lambda **kw: spec.make(**kw), n_envs=2, seed=0,
                        env_kwargs={"task": "service"})  # --env-kwargs task:"'service'"
    venv = VecNormalize(venv, **norm)
    model = PPO(env=venv, seed=0, device="cpu", **hp)  # every key a PPO argument
    assert model.n_steps == 256 and model.batch_size == 512
    assert model.policy.action_net.out_features == 6
    assert abs(model.lr_schedule(1.0) - 1e-4) < 1e-12
    venv.close()
