"""The package's layout: `pytest` run from inside python/ tests the installed package."""

import os
import pathlib
import shutil
import subprocess
import sys

import caudal

HERE = pathlib.Path(__file__).resolve().parent


def test_pytest_from_inside_the_source_folder_imports_the_installed_package(tmp_path):
    """After `pip install`, python/caudal/ holds the Python half alone; run from python/,
    `python -m pytest` puts that folder first on the path. The tests must still import the
    installed package, compiled half and all: here a copy of the installed package stands in
    a folder of its own, and a copy of the source folder without the compiled half stands
    where python/ is, with this suite's conftest."""
    package = pathlib.Path(caudal.__file__).resolve().parent
    installed = tmp_path / "site"
    shutil.copytree(package, installed / "caudal")
    source = tmp_path / "python"
    shutil.copytree(
        package, source / "caudal", ignore=shutil.ignore_patterns("_caudal*.so", "_caudal*.pyd")
    )
    assert not list((source / "caudal").glob("_caudal*.so"))
    (source / "tests").mkdir()
    shutil.copy(HERE / "conftest.py", source / "tests" / "conftest.py")
    (source / "tests" / "test_probe.py").write_text(
        "import pathlib\n"
        "import caudal\n\n"
        "def test_probe():\n"
        f"    assert pathlib.Path(caudal.__file__).resolve().parent == pathlib.Path({str(installed / 'caudal')!r})\n"
        "    assert caudal.Design.builtin().inspect()['caudal_fin']['aspect_ratio'] > 0\n"
    )
    env = dict(os.environ, PYTHONPATH=str(installed))
    run = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "tests"],
        cwd=source,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert "1 passed" in run.stdout, run.stdout
