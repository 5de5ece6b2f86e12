import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("RCS_BUILD", ROOT / "build"))
sys.path.insert(0, str(ROOT / "host" / "tools"))
sys.path.insert(0, str(BUILD / "gen" / "py"))
sys.path.insert(0, str(ROOT / "tests" / "integration"))
sys.path.insert(0, str(Path(__file__).resolve().parent))


@pytest.fixture(scope="session")
def build():
    for exe in ("bin/rcs-fw", "bin/rcs-sim", "bin/rcs-mcu", "mcu/m7/rcs-fw-mcu.elf", "mcu/m7/heap-probe.elf"):
        if not (BUILD / exe).exists():
            pytest.fail(f"{BUILD / exe} is missing: run `make all tests` first")
    return BUILD
