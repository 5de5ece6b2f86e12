import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("RCS_BUILD", ROOT / "build"))
sys.path.insert(0, str(ROOT / "host" / "tools"))
sys.path.insert(0, str(ROOT / "host" / "python" / "rcs"))  # lcmlog, the one LCM log reader
sys.path.insert(0, str(BUILD / "gen" / "py"))
sys.path.insert(0, str(Path(__file__).resolve().parent))


@pytest.fixture(scope="session")
def build():
    for exe in ("bin/rcs-fw", "bin/rcs-sim"):
        if not (BUILD / exe).exists():
            pytest.fail(f"{BUILD / exe} is missing: run `make all` first")
    return BUILD


def heap_probe_env(build, out):
    """Environment that runs a program under tests/unit/heap_probe.c."""
    return {"LD_PRELOAD": str(build / "lib/heap_probe.so"), "RCS_HEAP_PROBE_OUT": str(out)}


def read_heap_probe(out):
    """{'calls': .., 'ticks': .., 'first_tick': .., 'last_tick': ..} from the probe's report."""
    return {k: int(v) for k, v in (kv.split("=") for kv in out.read_text().split())}
