"""The numba the package runs on is one it was tested with, and the check says so loudly."""

import numba
import pytest

from limenv.numba_compat import TESTED_NUMBA, check_numba_version, numba_version_tuple


def test_installed_numba_is_in_the_tested_range():
    """Fails on an untested numba release: the compiled solver relies on its internals."""
    lo, hi = TESTED_NUMBA
    assert lo <= numba_version_tuple(numba.__version__) <= hi, numba.__version__


def test_pin_matches_the_tested_range():
    """pyproject.toml's numba requirement is the tested range, no wider."""
    import pathlib
    import re

    text = (pathlib.Path(__file__).resolve().parents[1] / "pyproject.toml").read_text()
    spec = re.search(r'"numba>=(\d+)\.(\d+),<(\d+)\.(\d+)"', text)
    assert spec is not None, "numba must be pinned as numba>=A.B,<C.D"
    lo, hi = TESTED_NUMBA
    assert (int(spec[1]), int(spec[2])) == lo
    assert (int(spec[3]), int(spec[4])) == (hi[0], hi[1] + 1)


@pytest.mark.parametrize("version", ["0.59.1", "0.70.0", "1.0.0", "0.69.0rc1"])
def test_untested_numba_fails_at_import_time(version):
    lo, hi = TESTED_NUMBA
    if lo <= numba_version_tuple(version) <= hi:
        pytest.skip("inside the tested range")
    with pytest.raises(RuntimeError, match=f"found {version}"):
        check_numba_version(version, environ={})
    check_numba_version(version, environ={"LIMENV_UNTESTED_NUMBA": "1"})  # the override


def test_tested_versions_pass():
    lo, hi = TESTED_NUMBA
    check_numba_version(f"{lo[0]}.{lo[1]}.0", environ={})
    check_numba_version(f"{hi[0]}.{hi[1]}.9", environ={})
