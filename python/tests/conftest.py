"""Fixtures: the `caudal` binary the Python results are compared with, and scratch folders."""

import os
import pathlib
import shutil
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]

# Run from python/ (`python -m pytest`), the source folder `caudal/` is first on the path and
# would shadow the installed package; without its compiled half (`maturin develop` puts one
# there, `pip install` does not) the tests are to import the installed one.
_SOURCE = pathlib.Path(__file__).resolve().parents[1]
if not any(p.suffix in (".so", ".pyd") for p in (_SOURCE / "caudal").glob("_caudal*")):
    sys.path[:] = [p for p in sys.path if pathlib.Path(p or os.curdir).resolve() != _SOURCE]


def _binary() -> pathlib.Path | None:
    given = os.environ.get("CAUDAL_BIN")
    if given:
        return pathlib.Path(given)
    built = [REPO / "target" / p / "caudal" for p in ("debug", "release")]
    built = [b for b in built if b.is_file()]
    if built:
        # The one built last is the one built from this tree.
        return max(built, key=lambda b: b.stat().st_mtime)
    found = shutil.which("caudal")
    return pathlib.Path(found) if found else None


@pytest.fixture(scope="session")
def caudal_bin() -> pathlib.Path:
    """The command-line binary (CAUDAL_BIN, else the repository's newest build, else PATH).
    Under CI a missing binary fails the tests that need it; elsewhere they are skipped,
    saying why."""
    b = _binary()
    if b is None or not b.is_file():
        message = "no caudal binary: set CAUDAL_BIN or run `cargo build --release` first"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    return b
