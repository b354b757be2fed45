"""The output schema and the passage constants that ``Results`` is built from."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from limenv.bridge import BridgeConfig
from limenv.sim import BatchSimulator, OutputSchema, Scenario
from limenv.sim.outputs import OUTPUT_SERIES
from limenv.vehicle import build_car

SMALL = dict(n_cars=1, bridge=BridgeConfig(n_spans=1, n_modes=6, calibrate=False),
             run_in=2.0, run_out=0.0, taper=2.0, speed_kmh=120.0)


def test_schema_lays_out_every_series_by_its_axes():
    """Offsets follow the series order, each series as large as the product of its axis
    sizes; column(), view() and the kernel's Layout agree."""
    sizes = dict(car=3, motor=2, span=4, direction=2, point=6, wheelset=4, side=2, actuator=5,
                 contact_wheelset=4, guided_wheelset=3)
    schema = OutputSchema.build(n_cars=3, n_motors=2, n_spans=4, n_points=6, n_wheelsets=4,
                                n_actuators=5, n_contact_wheelsets=4, n_guided_wheelsets=3)
    pos = 0
    for s in OUTPUT_SERIES:
        sig = schema[s.name]
        assert sig.offset == pos
        assert sig.shape == tuple(sizes[a] for a in s.axes)
        pos += int(np.prod(sig.shape))
    assert schema.width == pos
    rows = np.arange(2 * pos, dtype=float).reshape(2, pos)
    dpp = schema.view(rows, "dpp")
    assert dpp.shape == (2, 3, 4, 2)
    assert dpp[1, 2, 3, 1] == rows[1, schema.column("dpp", 2, 3, 1)]
    assert schema.layout.obs_acc == schema["carbody_acc"].offset
    assert schema.layout.act_force == schema["actuator_force"].offset
    assert schema.layout.width == pos
    with pytest.raises(KeyError, match="no output signal 'nope'"):
        schema["nope"]
    with pytest.raises(ValueError, match="axes"):
        schema.column("gap", 0)


def test_results_travel_without_the_models_and_use_each_passage_own_static_loads():
    """Schema and passage constants pickle small (the writer process rebuilds no model);
    a batch of an AW2 and an AW0 passage gives each its own static wheel loads, as the
    car model of its load case has them, and its own Prud'homme limit."""
    from limenv.metrics import prudhomme_limit

    batch = BatchSimulator([Scenario(load="AW2", **SMALL), Scenario(load="AW0", **SMALL)])
    rng = np.random.default_rng(0)
    for b in range(2):
        batch.reset(b, rng)
    out, done = batch.step(400)
    assert done.tolist() == [400, 400]
    for b, load in enumerate(("AW2", "AW0")):
        res = batch.results(out[b], b)
        want = np.asarray(build_car(batch.scenarios[b].vehicle, load).static_wheel_loads,
                          dtype=float).reshape(-1, 2)
        np.testing.assert_array_equal(res.passage.static_wheel_loads, want)
        axle = want.sum(axis=1).max()
        assert res.extra_indices()["prudhomme_limit_kN"] == pytest.approx(
            1e-3 * float(prudhomme_limit(axle)), rel=1e-15)
        blob = pickle.dumps((res.schema, res.passage))
        # the irregularity table (3 columns) and the plate's (5), no model
        assert len(blob) < batch.n_grid * (3 + 5) * 8 + 20_000
        schema, passage = pickle.loads(blob)
        assert schema == res.schema
        np.testing.assert_array_equal(passage.irregularity, res.passage.irregularity)
    aw2, aw0 = (batch.results(out[b], b).passage.static_wheel_loads for b in range(2))
    assert aw2.sum() > aw0.sum()
