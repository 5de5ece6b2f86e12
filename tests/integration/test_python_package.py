"""The rcs Python package (host/python): its own tests (host/python/tests),
one entry per test file, run by the venv's interpreter where `make py`
installed the wheel (build/venv). make test builds it first; run alone, this
builds it with `make py`."""
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("RCS_BUILD", ROOT / "build"))
TESTS = sorted((ROOT / "host/python/tests").glob("test_*.py"))


@pytest.fixture(scope="module")
def venv_python():
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    p = subprocess.run(["make", "--no-print-directory", "-C", str(ROOT), f"BUILD={BUILD}", "py"], env=env,
                       capture_output=True, text=True)
    assert p.returncode == 0, "make py failed:\n" + p.stdout[-3000:] + p.stderr[-3000:]
    return BUILD / "venv/bin/python"


@pytest.mark.parametrize("test_file", TESTS, ids=[t.name for t in TESTS])
def test_package(venv_python, test_file, tmp_path):
    env = dict(os.environ, RCS_BUILD=str(BUILD), PYTHONDONTWRITEBYTECODE="1")
    p = subprocess.run([str(venv_python), "-m", "pytest", "-q", "-p", "no:cacheprovider", "--basetemp",
                        str(tmp_path / "t"), str(test_file)], cwd=tmp_path, env=env, capture_output=True, text=True,
                       timeout=900)
    assert p.returncode == 0, p.stdout[-8000:] + p.stderr[-3000:]
