"""Shared fixtures of the rcs package tests: the repo's build (RCS_BUILD, for
rcs-robot and friends) and the robots."""
import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
BUILD = Path(os.environ.get("RCS_BUILD", ROOT / "build"))


def cli(*args):
    """Runs build/bin/rcs-robot ARGS and returns its JSON."""
    exe = BUILD / "bin" / "rcs-robot"
    if not exe.exists():
        pytest.fail(f"{exe} is missing: run make")
    p = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def csv(v):
    return ",".join(repr(float(x)) for x in v)
