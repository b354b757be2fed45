"""The environment's contract with the solver (``limenv.sim.SolverHandle``) and its one
episode state.

No module of ``limenv/env`` reads a field of the solver's tuples by name (so that renaming
a solver field touches ``limenv.sim`` only), nor imports the solver's internals; the
episodes' mutable state is one ``EpisodeState``, whose arrays no other object holds.
"""

from __future__ import annotations

import ast
import dataclasses
import typing
from pathlib import Path

import numpy as np
import pytest

import limenv.env
from limenv.sim import OutputSchema, Scenario
from limenv.sim.contacts.registry import CONTACTS
from limenv.sim.kernel import SolverArgs

ENV_DIR = Path(limenv.env.__file__).resolve().parent

# Solver field names that are also attributes of the public objects the env reads; each
# entry names that object's class (checked below), the env may read those.
SHARED_NAMES = {"shape": np.ndarray, "width": OutputSchema, "dt": Scenario}

# the modules of ``limenv.sim`` the env may import from: the public package, the handle,
# and the configuration and output schema
SIM_MODULES = {"limenv.sim", "limenv.sim.handle", "limenv.sim.config", "limenv.sim.outputs",
               "limenv.sim.presets"}


def solver_classes() -> list[type]:
    """The named tuple classes of the solver: ``SolverArgs``, the tuples it holds and every
    registered contact's four tuples."""
    hints = typing.get_type_hints(SolverArgs)
    classes = [SolverArgs] + [t for t in hints.values() if hasattr(t, "_fields")]
    for model in CONTACTS.values():
        classes += [model.Shared, model.Passage, model.State, model.Scratch]
    return classes


def solver_fields() -> set[str]:
    return {name for cls in solver_classes() for name in cls._fields}


def field_reads(path: Path, fields: set[str]) -> list[str]:
    """``file:line: expression`` of each attribute access ``x.<field>`` (and
    ``getattr(x, "<field>")``) in ``path`` whose name is in ``fields``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    for node in ast.walk(tree):
        name = None
        if isinstance(node, ast.Attribute):
            name = node.attr
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
              and node.func.id in ("getattr", "setattr", "hasattr") and len(node.args) >= 2
              and isinstance(node.args[1], ast.Constant)):
            name = node.args[1].value
        if name in fields:
            out.append(f"{path.name}:{node.lineno}: {ast.unparse(node)}")
    return out


def test_solver_classes_are_found():
    classes = solver_classes()
    names = {c.__name__ for c in classes}
    assert {"SharedModel", "PassageModel", "KernelState", "Workspace", "Layout"} <= names
    assert len(classes) == 6 + 4 * len(CONTACTS)
    fields = solver_fields()
    assert {"u", "ud", "udd", "lim_z0", "speed", "status", "irr", "t_cols", "shared"} <= fields


def test_shared_names_are_attributes_of_the_public_objects():
    fields = solver_fields()
    for name, cls in SHARED_NAMES.items():
        assert name in fields  # else drop it from the list
        assert hasattr(cls, name) or name in getattr(cls, "__dataclass_fields__", {}), name
    assert dataclasses.is_dataclass(Scenario)


def test_no_env_module_reads_a_solver_field():
    fields = solver_fields() - set(SHARED_NAMES)
    reads = [r for path in sorted(ENV_DIR.glob("*.py")) for r in field_reads(path, fields)]
    assert not reads, "solver fields read in limenv/env:\n" + "\n".join(reads)


def test_the_scan_finds_a_field_read(tmp_path):
    # the oracle of the scan itself: a module that reads a state field and one by getattr
    src = tmp_path / "probe.py"
    src.write_text("def f(sim):\n    a = sim.state.u\n    return getattr(sim, 'shared')\n")
    reads = field_reads(src, solver_fields())
    assert sorted(r.split(": ")[1] for r in reads) == ["getattr(sim, 'shared')", "sim.state",
                                                       "sim.state.u"]


def test_env_imports_no_solver_internals():
    bad = []
    for path in sorted(ENV_DIR.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            mods = []
            if isinstance(node, ast.ImportFrom) and node.module:
                mods = [node.module]
            elif isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            for mod in mods:
                if mod.startswith("limenv.sim") and mod not in SIM_MODULES:
                    bad.append(f"{path.name}:{node.lineno}: {mod}")
    assert not bad, "\n".join(bad)


# -- the handle and the episode state -------------------------------------------------------

SHORT = dict(contact="rigid", n_cars=1, speed_kmh=100.0, run_in=5.0, run_out=5.0, n_modes=8)


@pytest.fixture(scope="module")
def stepped_env():
    from limenv.env import LimBridgeEnv

    env = LimBridgeEnv(control="both", **SHORT)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(5):
        env.step(rng.uniform(-1, 1, env.action_space.shape))
    return env


def test_handle_views_are_the_solver_state_read_only(stepped_env):
    from limenv.sim import SolverHandle

    batch = stepped_env.batch
    h = stepped_env._engine.solver
    assert isinstance(h, SolverHandle) and h.tuples is batch.solver
    st, p = batch.state, batch.passages
    pairs = [(h.displacements, st.u), (h.velocities, st.ud), (h.accelerations, st.udd),
             (h.actuator_forces, st.f_act), (h.modal_displacements, st.q),
             (h.modal_velocities, st.qd), (h.train_speeds, p.speed), (h.status, st.status),
             (h.static_wheel_loads, p.P_static), (h.lim_parameters, batch.shared.lim_params),
             (h.mode_shape_coefficients, batch.shared.shape)]
    for view, arr in pairs:
        assert np.shares_memory(view, arr) and np.array_equal(view, arr)
        with pytest.raises(ValueError):
            view.flat[0] = 1.0
    assert np.abs(h.displacements).max() > 0.0  # the steps moved the car
    assert h.design_gap == batch.shared.lim_z0 and h.start_position == -SHORT["run_in"]
    assert h.motors_per_car * SHORT["n_cars"] == batch.n_motors
    assert h.n_modes == batch.shared.diag_a.shape[0] == len(batch.kept_modes)


def test_handle_track_is_the_table_at_its_grid_points(stepped_env):
    h = stepped_env._engine.solver
    p = stepped_env.batch.passages
    k = np.array([[3, 10, 40]])
    x = p.irr_x0[0] + h.irregularity_step * k
    assert np.allclose(h.track_irregularity(x, np.array([0]))[0], p.irr[0, k[0], :, 0],
                       rtol=1e-12, atol=1e-15)


def test_handle_refuses_a_vehicle_outside_the_sparse_pattern(stepped_env):
    batch, h = stepped_env.batch, stepped_env._engine.solver
    scenario = batch.scenarios[0]
    h.set_vehicle_parameters(0, scenario)  # the batch's own vehicle fits
    saved = batch.passages.T0[0].copy()
    allowed = np.zeros(saved.shape, dtype=bool)
    m = batch.shared
    for i in range(m.t_count.size):
        allowed[i, m.t_cols[i, :m.t_count[i]]] = True
    assert not allowed.all()
    i, j = np.argwhere(~allowed)[0]

    real_load = batch.load_car

    def load_and_break(b, s):
        real_load(b, s)
        batch.passages.T0[b, i, j] = 1.0

    batch.load_car = load_and_break
    try:
        with pytest.raises(RuntimeError, match="T0 outside the sparse pattern"):
            h.set_vehicle_parameters(0, scenario)
    finally:
        del batch.load_car
        h.set_vehicle_parameters(0, scenario)
    assert np.array_equal(batch.passages.T0[0], saved)


def _arrays_of(obj) -> list[tuple[str, np.ndarray]]:
    out = []
    for name, value in vars(obj).items():
        if isinstance(value, np.ndarray):
            out.append((name, value))
        elif isinstance(value, tuple) and not hasattr(value, "_fields"):
            out += [(f"{name}[{i}]", v) for i, v in enumerate(value) if isinstance(v, np.ndarray)]
    return out


@pytest.mark.parametrize("vector", [False, True])
def test_one_episode_state_without_aliases(vector):
    from limenv.env import LimBridgeEnv, LimBridgeVectorEnv

    kw = dict(SHORT, control="both", sensor_delay=2, acc_noise_density=1e-3,
              force_rate_limit=1e5, preview_distance=4.0)
    env = LimBridgeVectorEnv(2, **kw) if vector else LimBridgeEnv(**kw)
    ep = env._engine.episode
    assert ep.needs_reset.all() and ep.never_reset.all()
    env.reset(seed=1)
    env.step(np.zeros(env.action_space.shape))
    engine, face = env._engine, env._interface
    assert engine.episode is ep  # updated in place
    assert not ep.never_reset.any() and (ep.steps == 1).all()
    owners = {"env": env, "engine": engine, "interface": face, "rate_limit": face.rate_limit,
              "sensors": face.sensors, "preview": face.preview, "randomizer": engine.randomizer}
    held = [(f"{o}.{n}", a) for o, obj in owners.items() for n, a in _arrays_of(obj)]
    arrays = [(f, a) for f, a in zip(ep._fields, ep, strict=True) if isinstance(a, np.ndarray)]
    for field, a in arrays:
        for where, b in held:
            assert not np.shares_memory(a, b), f"episode.{field} is also {where}"
    for k, (f, a) in enumerate(arrays):  # nor two fields of one array
        for g, b in arrays[k + 1:]:
            assert not np.shares_memory(a, b), (f, g)
    for name in ("_stepped", "_over", "_speed_kmh", "_needs_reset", "_never_reset"):
        assert not hasattr(env, name), name
