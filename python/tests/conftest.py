"""Fixtures: the `caudal` binary the Python results are compared with, and scratch folders."""

import os
import pathlib
import shutil

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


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
