"""The README's shell blocks run as written.

Each ```sh block of README.md is run with bash -e in a scratch folder that links the repo's
folders (and RCS_BUILD as build/), one block after the other, so a later block may use what an
earlier one wrote (analyze_run.py reads the run's log). The one change made to a block: the LCM
port of an `export LCM_DEFAULT_URL=...` line becomes a port of this test's own, so parallel
runs never hear each other. Not run here, and why:
- blocks that call `make` (the build and its targets: CI runs them itself),
- blocks that need a CAN interface (`sudo`, `--transport can`: this kernel has no CAN; the same
  commands run in the VM of tests/hil).
"""
import os
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("RCS_BUILD", ROOT / "build"))
LINKED = ("host", "firmware", "identification", "lcmtypes", "tests")


def sh_blocks():
    text = (ROOT / "README.md").read_text()
    return [m.group(1) for m in re.finditer(r"^```sh\n(.*?)^```", text, flags=re.M | re.S)]


def not_run_why(block):
    if re.search(r"^\s*make\b|\bmake \w", block, flags=re.M):
        return "calls make"
    if "sudo" in block or "--transport can" in block:
        return "needs a CAN interface"
    return None


BLOCKS = sh_blocks()


def test_readme_has_blocks_to_run():
    runnable = [b for b in BLOCKS if not not_run_why(b)]
    assert len(BLOCKS) >= 10 and len(runnable) >= 6, (len(BLOCKS), len(runnable))


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    d = tmp_path_factory.mktemp("readme")
    (d / "build").symlink_to(BUILD)
    for name in LINKED:
        (d / name).symlink_to(ROOT / name)
    return d


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_block_runs(scratch, index):
    block = BLOCKS[index]
    why = not_run_why(block)
    if why:
        pytest.skip(f"README block {index} {why}: {block.splitlines()[0]}")
    if "build/fault_matrix.json" in block and not (BUILD / "fault_matrix.json").exists():
        pytest.skip("the fault matrix has not been recorded in this build (tests/integration/test_fault_matrix.py)")
    port = 7700 + (os.getpid() * 53 + index) % 8000
    script = re.sub(r"(udpm://[0-9.]+:)\d+", rf"\g<1>{port}", block)
    p = subprocess.run(["bash", "-e", "-c", script], cwd=scratch, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, f"README block {index} exited {p.returncode}:\n{block}\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}"
