"""numba's disk cache, invalidated when any compiled source of the package changes.

numba keys a cached kernel on the content of the one file that defines it. The solver's
step (``limenv.sim.kernel``) inlines stages from ``limenv.sim.stages``, and the
environment's kernels (``limenv.env._kernels``) call the step: after an edit of a stage
(or a package upgrade that changes it), their cached machine code would still be loaded,
silently running the old physics. Here every kernel of the package is stamped with its own
file's hash *and* a hash of every compiled source file of the package (the files that
import numba), so any change to one of them recompiles every kernel once.

Importing the module registers the locators with numba; ``limenv/__init__.py`` does that
before any kernel is defined. Functions outside the package keep numba's own locators.
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

from limenv.numba_compat import (
    InTreeCacheLocator,
    UserProvidedCacheLocator,
    install_cache_locators,
)

PACKAGE_DIR = Path(__file__).resolve().parent


def compiled_sources(root: Path = PACKAGE_DIR) -> list[Path]:
    """The package's Python files that import numba, sorted."""
    out = []
    for path in sorted(root.rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        if "import numba" in text or "from numba" in text:
            out.append(path)
    return out


def sources_stamp(paths: list[Path], root: Path = PACKAGE_DIR) -> str:
    """SHA-256 over the relative names and contents of ``paths``."""
    h = hashlib.sha256()
    for path in paths:
        h.update(str(path.relative_to(root)).encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


@functools.lru_cache(maxsize=1)
def package_stamp() -> str:
    """The stamp of this process's package sources (computed once)."""
    return sources_stamp(compiled_sources())


def _in_package(py_file: str) -> bool:
    try:
        return Path(py_file).resolve().is_relative_to(PACKAGE_DIR)
    except OSError:
        return False


class _PackageStamp:
    """Locator mixin: the file's own stamp plus the package's compiled sources."""

    def get_source_stamp(self):
        return (super().get_source_stamp(), package_stamp())

    @classmethod
    def from_function(cls, py_func, py_file):
        if not _in_package(py_file):
            return None
        return super().from_function(py_func, py_file)


class PackageUserCacheLocator(_PackageStamp, UserProvidedCacheLocator):
    """``$NUMBA_CACHE_DIR`` for the package's kernels, stamped with the package sources."""


class PackageInTreeCacheLocator(_PackageStamp, InTreeCacheLocator):
    """``__pycache__`` beside the sources, stamped with the package sources."""


def install() -> None:
    """Put the package's locators ahead of numba's own (idempotent)."""
    install_cache_locators(PackageUserCacheLocator, PackageInTreeCacheLocator)


if os.environ.get("NUMBA_CACHE_LOCATOR_CLASSES") is None:
    install()
