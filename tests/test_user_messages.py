"""What a user reads: error messages name the input as it was given and state what is
accepted; the env card and the output documentation say what the code does."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import limenv  # noqa: F401  (registers LimBridge-v0)
from limenv.bridge import BridgeConfig, build_bridge
from limenv.env.core import LimBridgeEnv
from limenv.sim import Scenario, Simulator
from limenv.sim.outputs import SERIES
from limenv.track import MeasuredProfile, load_profile_csv
from limenv.vehicle.car import build_car
from limenv.vehicle.creep_car import build_creep_car
from limenv.vehicle.hertz_car import build_hertz_car

README = Path(__file__).resolve().parents[1] / "README.md"


def test_non_increasing_profile_x_names_the_file_line(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("x_m,z_left_mm,z_right_mm,y_left_mm,y_right_mm\n# a comment\n"
                    "0,0,0,0,0\n50,0,0,0,0\n50.0,0,0,0,0\n60,0,0,0,0\n")
    with pytest.raises(ValueError) as caught:
        load_profile_csv(path)
    text = str(caught.value)
    assert f"{path}, line 5" in text and "50.0 after 50 (line 4)" in text
    assert "np.float64" not in text
    with pytest.raises(ValueError) as caught:
        MeasuredProfile(np.array([0.0, 50.0, 50.0, 60.0]), np.zeros((4, 4)))
    assert "np.float64" not in str(caught.value) and "50 m after 50 m" in str(caught.value)


def test_n_modes_message_states_the_range_the_model_accepts():
    """The lower bound the configuration's message states is the one the model enforces
    (the first vertical mode of the default bridge), not 1."""
    with pytest.raises(ValueError) as config_error:
        BridgeConfig(n_modes=0)
    text = str(config_error.value)
    assert "[1, " not in text and "(4 on the default bridge" in text
    assert f"to {BridgeConfig().n_free_dofs}" in text
    with pytest.raises(ValueError, match="n_modes must be at least 4$"):
        build_bridge(BridgeConfig(n_modes=3))


def test_sensor_noise_on_the_full_observation_is_a_sentence():
    with pytest.raises(ValueError) as caught:
        gym.make("LimBridge-v0", observation="full", acc_noise_density=1e-3, n_cars=1,
                 n_modes=8)
    text = str(caught.value)
    assert text.startswith("acc_noise_density: sensor noise applies to observation=")
    assert "model the sensors" not in text and "observation='full'" in text


def test_reset_band_needing_a_finer_table_names_the_option():
    env = gym.make("LimBridge-v0", n_cars=1, n_modes=8)
    with pytest.raises(ValueError) as caught:
        env.reset(seed=0, options={"band": (0.1, 80.0)})
    text = str(caught.value)
    assert text.startswith("options['band'] = (0.1, 80)") and "scenario." not in text
    assert "band=(0.1, 80)" in text
    env.reset(seed=0, options={"band": (2.0, 80.0)})  # a coarser band runs
    env.close()


def test_env_card_gives_each_contacts_car_dof_count():
    card = " ".join(LimBridgeEnv.__doc__.split())
    assert "15-DOF" not in card
    n = {"creep": build_creep_car().n_free, "hertz": build_hertz_car().n_free,
         "rigid": build_car().n_free}
    assert (f"({n['creep']} DOF each on the default ``contact=\"creep\"``" in card
            and f"{n['hertz']} on 'hertz', {n['rigid']} on 'rigid'" in card)


def test_contact_loss_is_documented_for_every_contact_that_writes_it():
    contacts = ("rigid", "hertz", "creep", "linear")
    written = [c for c in contacts
               if any(col.name.startswith("contact_loss.") for col in
                      Simulator(Scenario(contact=c, n_cars=1)).batch.schema.columns())]
    assert "creep" in written and "rigid" not in written
    meaning = SERIES["contact_loss"].meaning
    row = next(line for line in README.read_text().splitlines()
               if line.startswith("| `contact_loss` |"))
    for text in (meaning, row):
        assert "only" not in text
        assert all(f"'{c}'" in text for c in written), (written, text)
