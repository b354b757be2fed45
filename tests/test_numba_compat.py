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


def test_row_view_writes_reach_the_arrays_through_their_own_names():
    """``row_view``'s fields are views of the passage's rows: writes through a name of their
    own, in the caller or in an inlined function it passes the array to, reach the
    arrays; the solver's stages write only that way (see ``row_view``)."""
    from typing import NamedTuple

    import numpy as np
    from numba import njit

    from limenv.numba_compat import borrowed, row_view

    class Rows(NamedTuple):
        a: np.ndarray
        s: float

    @njit(inline="always")
    def fill(x, value):
        x[0] = value

    @njit
    def write(t, b):
        v = row_view(t, b)
        x = v.a
        x[1] = 2.0
        fill(v.a, 3.0)
        w = borrowed(t)
        y = w.a
        y[0, 2] = 4.0
        return v.s

    t = Rows(np.zeros((2, 3)), 1.5)
    assert write(t, 1) == 1.5
    np.testing.assert_array_equal(t.a, [[0.0, 0.0, 4.0], [3.0, 2.0, 0.0]])
