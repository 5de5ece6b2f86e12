"""Issue 7, acceptance 1 over CAN: the fault matrix of the 2-link arm
(smc_pi_sat, the paper's scenario) over a real vcan0 inside the HIL VM
(tests/hil/fault_matrix_payload.sh: one VM boot, eight cells). The cells and
their checks are tests/integration/fault_cells.py's (no crash, nothing lost
from the LCM log, the stated outcome); the rows join the LCM ones in
$RCS_BUILD/fault_matrix.json with transport "can".

Over CAN the outcomes differ where the protocol does: a NaN cannot be sent
in an integer signal; the drive reports a failed sensor with the signal's
invalid raw value, which the firmware refuses (frames_bad_range, a missing
state, bridged), so a 5-tick NaN burst is ridden through instead of faulting
nonfinite_state. Bus-off (an error frame with CAN_ERR_BUSOFF, then 400 ms
without state frames) faults stale_state after stale_ticks + 1 ticks; that
cell needs the 1 kHz real-time clock, which TCG cannot keep: it is asserted
(outcome, tick bound) only when the plant had no overrun, else xfailed with
what happened (the error frame and the log's completeness are checked anyway)."""
import base64
import gzip
import re
import subprocess
import sys
from pathlib import Path

import pytest

from test_vm_smoke import BUILD, ENV, ROOT

sys.path.insert(0, str(ROOT / "tests" / "integration"))
import fault_cells as fc  # noqa: E402

CAN_CELLS = {   # name -> (clock, duration, expected outcome, figure factor / tick bound)
    "clean": ("lockstep", 1.5, "tracking", None),
    "drop5": ("lockstep", 1.5, "tracking", 2.0),
    "duplicate5": ("lockstep", 1.5, "tracking", 2.0),
    "reorder5": ("lockstep", 1.5, "tracking", 2.0),
    "delay1": ("lockstep", 1.5, "tracking", 2.0),
    "nan": ("lockstep", 1.5, "tracking", 2.0),          # refused frames, not a NaN state: see above
    "payload_step": ("lockstep", 1.5, "tracking", 3.0),
    "bus_off": ("realtime", 1.5, "fault:stale_state", fc.STALE_TICKS + 1),   # 1 kHz under TCG: see the payload
}


def block(out, name):
    m = re.search(name + r"-BEGIN\n(.*?)\n?" + name + "-END", out, re.S)
    assert m and m.group(1).strip(), f"no {name} block came back from the VM:\n" + out[-3000:]
    return gzip.decompress(base64.b64decode(m.group(1)))


@pytest.fixture(scope="module")
def vm(tmp_path_factory):
    d = tmp_path_factory.mktemp("hil_fault_matrix")
    cmd = [str(ROOT / "tests/hil/vm.sh"), "run", "--payload", str(ROOT / "tests/hil/fault_matrix_payload.sh"),
           "--bin", str(BUILD / "bin/rcs-fw"), "--bin", str(BUILD / "bin/rcs-sim"), "--bin", str(BUILD / "bin/rcs-logger"),
           "--file", f"{ROOT / 'host/robots'}:/hil/host/robots",
           "--file", f"{ROOT / 'firmware/can/rcs.dbc'}:/hil/rcs.dbc", "--timeout", "200", "--smp", "2"]
    p = subprocess.run(cmd, capture_output=True, text=True, env=ENV, timeout=300)
    assert p.returncode == 0 and "MATRIX-DONE" in p.stdout, p.stdout[-3000:] + p.stderr[-3000:]
    cells = {}
    for name, (clock, dur, expect, _) in CAN_CELLS.items():
        log = d / f"arm2_{name}_can.lcmlog"
        log.write_bytes(block(p.stdout, "LOG-" + name))
        rc = re.search(rf"rc {name} fw=(\d+) sim=(\d+)", p.stdout)
        cell = {"robot": "arm2", "fault": name, "transport": "can", "clock": clock, "duration_s": dur,
                "sim_args": [], "expect": expect, "fw_rc": int(rc.group(1)), "sim_rc": int(rc.group(2)),
                "fw_stderr": block(p.stdout, "FW-" + name).decode(), "sim_stderr": block(p.stdout, "SIM-" + name).decode()}
        cell.update(fc.measure(log, "arm2"))
        cell["fw_rc"], cell["sim_rc"] = int(rc.group(1)), int(rc.group(2))
        m = re.search(r"overruns=(\d+)", cell["sim_stderr"])
        cell["sim_overruns"] = int(m.group(1)) if m else None
        cells[name] = cell
    return cells


@pytest.mark.parametrize("name", list(CAN_CELLS))
def test_fault_cell_can(vm, name):
    cell, ref = vm[name], vm["clean"]
    clock, dur, expect, bound = CAN_CELLS[name]
    c = cell["counts"]
    ctx = (f"arm2/{name} over CAN: {cell['outcome']}, figure {cell['figure']} (clean {ref['figure']}), "
           f"ticks_to_fault {cell['ticks_to_fault']}, {cell['status']}, {c}\n{cell['fw_stderr'][-1500:]}"
           f"{cell['sim_stderr'][-800:]}")
    assert cell["sim_rc"] == 0 and cell["fw_rc"] in (0, 3), ctx          # no crash
    fc.check_log_complete(cell, ctx)                                      # nothing lost from the log
    if name == "bus_off":
        assert c["injected_bus_off"] == 1 and c["can_error_frames"] == 1 and c["can_write_errors"] == 0, ctx
        # the firmware received the error frame (CAN_RAW_ERR_FILTER) and counted it
        assert cell["status"]["frames_other"] == 1, ctx
        if cell["sim_overruns"]:
            fc.record(BUILD, cell, ref)
            pytest.xfail(f"TCG cannot keep the 1 kHz loop ({cell['sim_overruns']} plant ticks overran): "
                         f"outcome {cell['outcome']}, ticks_to_fault {cell['ticks_to_fault']} recorded only")
    fc.check_run(cell)
    assert cell["outcome"] == expect, ctx
    if expect == "tracking" and bound:
        assert cell["figure"] <= bound * ref["figure"], ctx
    if expect.startswith("fault:"):
        assert cell["ticks_to_fault"] is not None and 0 <= cell["ticks_to_fault"] <= bound, ctx
    if name == "duplicate5":
        assert c["injected_duplicates"] > 0 and cell["status"]["states_rejected"] == c["injected_duplicates"], ctx
    if name == "reorder5":
        assert c["injected_reorders"] > 0 and cell["status"]["states_rejected"] == c["injected_reorders"], ctx
    if name == "nan":
        assert c["injected_nans"] == fc.NAN_TICKS and cell["status"]["states_malformed"] == fc.NAN_TICKS, ctx
    fc.record(BUILD, cell, ref)
