"""The numba disk cache of the package's kernels follows every compiled source file."""

import shutil

from limenv import kernel_cache
from limenv.env import _kernels
from limenv.sim import kernel


def test_package_kernels_use_the_package_stamped_locator():
    for fn in (kernel.advance_passage, _kernels.end_step):
        locator = fn._cache._impl._locator
        assert isinstance(locator, kernel_cache._PackageStamp), type(locator)
        own, package = locator.get_source_stamp()
        assert package == kernel_cache.package_stamp()


def test_the_stages_and_the_env_kernels_are_among_the_stamped_sources():
    names = {p.relative_to(kernel_cache.PACKAGE_DIR).as_posix()
             for p in kernel_cache.compiled_sources()}
    assert {"sim/kernel.py", "sim/stages/car.py", "sim/stages/lim.py", "env/_kernels.py",
            "lim/force.py"} <= names
    assert "cli/paper.py" not in names  # no kernels there: editing it recompiles nothing


def test_editing_a_stage_changes_the_stamp_of_every_kernel(tmp_path):
    root = tmp_path / "limenv"
    shutil.copytree(kernel_cache.PACKAGE_DIR, root,
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    before = kernel_cache.sources_stamp(kernel_cache.compiled_sources(root), root)
    assert before == kernel_cache.package_stamp()  # same contents, same stamp
    stage = root / "sim" / "stages" / "lim.py"
    stage.write_text(stage.read_text() + "\n# changed\n")
    after = kernel_cache.sources_stamp(kernel_cache.compiled_sources(root), root)
    assert after != before


def test_functions_outside_the_package_keep_numbas_locators(tmp_path):
    outside = tmp_path / "user_module.py"
    outside.write_text("def f(x):\n    return x\n")
    ns = {}
    exec(compile(outside.read_text(), str(outside), "exec"), ns)
    assert kernel_cache.PackageInTreeCacheLocator.from_function(ns["f"], str(outside)) is None


def test_the_multi_core_step_reuses_the_serial_steps_compiled_passage():
    """prange's loop index is unsigned: passed on as it is, the multi-core step compiled an
    ``advance_passage`` (the whole coupled step, a minute or more of compiling) of its own
    for an unsigned batch index, next to the serial step's. Every cached specialisation of
    ``advance_passage`` under these sources takes an int64 index (numba's cache index, read
    as ``limenv.numba_compat.in_disk_cache`` reads it), after a multi-core step ran."""
    import numpy as np
    from numba import types

    from limenv.bridge import BridgeConfig
    from limenv.sim import BatchSimulator, Scenario

    sc = Scenario(n_cars=1, run_in=2.0, run_out=0.0, taper=2.0, speed_kmh=120.0,
                  bridge=BridgeConfig(n_spans=1, n_modes=6, calibrate=False))
    batch = BatchSimulator([sc, sc], parallel=True)
    for b in range(2):
        batch.reset(b, np.random.default_rng(b))
    batch.step(2)
    assert batch.parallel
    index = kernel.advance_passage._cache._cache_file._load_index()
    assert index  # the serial step's specialisations at least (the multi-core one calls it)
    assert {key[0][5] for key in index} == {types.int64}
