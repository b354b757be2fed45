"""One wheel-rail contact geometry: the contact points 2 b0 = 1.493 m apart (gauge 1435 mm
plus the railhead width, docs/CONTACT.md) for the vertical contact, the roll, the
cross-level and creep."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from limenv.sim import BatchSimulator, Scenario
from limenv.track import MeasuredProfile
from limenv.vehicle.config import VehicleConfig
from limenv.vehicle.creep_car import build_creep_car
from limenv.vehicle.guidance import CreepContact
from limenv.vehicle.hertz_car import build_hertz_car

B0 = 0.7465  # [m] (1435 mm + railhead width) / 2, docs/CONTACT.md


def test_the_vehicle_and_the_creep_contact_share_the_contact_points():
    assert VehicleConfig().contact_half_spacing == B0
    assert CreepContact().half_spacing == B0


def test_the_hertz_springs_sit_at_the_contact_points():
    """Each wheel's contact row moves with the wheelset's roll by +-b0 (left, right)."""
    car = build_hertz_car()
    roll = [car.dof_names.index(f"wheelset {w} roll") for w in range(4)]
    rows = np.asarray(car.contact_rows).reshape(4, 2, -1)
    for w, i in enumerate(roll):
        np.testing.assert_allclose(rows[w, :, i], [B0, -B0], rtol=1e-15)


def test_the_cross_level_is_the_rail_height_difference_over_the_contact_points():
    x = np.linspace(-200.0, 400.0, 601)
    d = np.zeros((4, x.size))
    d[0], d[1] = 5e-3, -5e-3  # 10 mm cross-level, left rail up
    batch = BatchSimulator([Scenario(n_cars=1, irregularity=MeasuredProfile(x, d), taper=0.0)])
    table = batch.irregularity_table(batch.scenarios[0], None)
    inside = np.abs(table[:, 1, 0]) > 0.0
    assert inside.sum() > 100
    np.testing.assert_allclose(table[inside, 1, 0], 10e-3 / (2 * B0), rtol=1e-12)


def test_two_contact_geometries_are_refused():
    with pytest.raises(ValueError, match="half_spacing"):
        build_creep_car(creep=dataclasses.replace(CreepContact(), half_spacing=0.75))
    with pytest.raises(ValueError, match="contact_half_spacing"):
        build_creep_car(dataclasses.replace(VehicleConfig(), contact_half_spacing=0.72))
