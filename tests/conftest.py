"""Test-session settings and the path of the reference twins (tests/naive.py)."""

import os
import sys
import tempfile

# Small eigenproblems and 2 cores: threaded BLAS only adds contention (bridge builds).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(__file__))

# Recordings made with render_mode="rerun" during the tests go to a scratch folder.
os.environ.setdefault("LIMENV_RERUN_DIR", tempfile.mkdtemp(prefix="limenv-rerun-"))
