"""Test-session settings and the path of the reference twins (tests/naive.py)."""

import os
import sys
import tempfile

import pytest

# Small eigenproblems and 2 cores: threaded BLAS only adds contention (bridge builds).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(__file__))

# Recordings made with render_mode="rerun" during the tests go to a scratch folder.
os.environ.setdefault("LIMENV_RERUN_DIR", tempfile.mkdtemp(prefix="limenv-rerun-"))

_WARM_SECONDS = pytest.StashKey[float]()


def pytest_configure(config):
    """Under pytest-xdist (``make test``: ``-n 2``) the controller compiles the numba
    kernels once, split over two processes (``tests/warm_kernels.py``), before the workers
    start, so that the workers load them from the disk cache instead of each compiling
    them again. A warm cache makes this a few seconds; without xdist nothing runs here."""
    workers = getattr(config.option, "numprocesses", None)
    if hasattr(config, "workerinput") or not workers or config.option.collectonly:
        return
    import warm_kernels

    seconds, failed = warm_kernels.warm_all()
    config.stash[_WARM_SECONDS] = seconds
    for text in failed:
        config.issue_config_time_warning(
            pytest.PytestWarning(f"kernel warm-up {text}"), stacklevel=1)


def pytest_report_header(config):
    seconds = config.stash.get(_WARM_SECONDS, None)
    if seconds is not None:
        return f"numba kernels warmed in {seconds:.0f} s (tests/warm_kernels.py)"
    return None

