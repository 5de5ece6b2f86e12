"""The fault matrix of each robot's controller
(arm2 smc_pi_sat in the paper's scenario, the Puma 560 smc_pi_sat tracking
run, the tendon robot's tendon_ctc of alpha_2) over a real vcan0 inside the
HIL VM: one VM boot per robot (tests/hil/fault_matrix_payload.sh), the cells
written from host/scenarios/campaigns/fault_matrix.toml ([can], read by
tests/integration/fault_cells.py):
the same runs, injections and checks as over LCM: no crash, nothing lost from
the LCM log, the stated outcome). The rows join the LCM ones in
$RCS_BUILD/fault_matrix.json with transport "can".

Where CAN differs ([can.cell.*] of the matrix file): a NaN cannot be sent in an
integer signal, the drive sends the signal's invalid raw value, which the
firmware refuses (frames_bad_range: a missing state, bridged), so a 5-tick
burst is ridden through; the link's loss is a bus-off (an error frame with
CAN_ERR_BUSOFF, then 100 ms without state frames): fault bus_off at the next
tick, in lockstep like every cell (TCG cannot keep a 1 kHz loop)."""
import base64
import gzip
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from test_vm_smoke import BUILD, ENV, ROOT

sys.path.insert(0, str(ROOT / "tests" / "integration"))
import fault_cells as fc  # noqa: E402

FW_CAN = ["--transport", "can", "--iface", "vcan0", "--can", "fd"]
SIM_CAN = FW_CAN + ["--dbc", "rcs.dbc"]
# Under TCG on a busy host the plant's 100 silent steps of a bus-off can take
# the tendon robot's simulator more than the firmware's default 2 s lockstep
# timeout of wall time (measured: firmware ticks of 58 ms, and stalls of seconds
# with other VMs running); the run ends on
# the plant's time, so a longer timeout only waits out a slow plant.
FW_TIMEOUT = ["--lockstep-timeout", "30"]
NAMES = ("clean",) + fc.CAN_FAULTS        # the cells of each robot, in VM order
CELLS = [(robot, fault) for robot in fc.ROBOTS for fault in NAMES]


def block(out, name):
    m = re.search(name + r"-BEGIN\n(.*?)\n?" + name + "-END", out, re.S)
    assert m and m.group(1).strip(), f"no {name} block came back from the VM:\n" + out[-3000:]
    return gzip.decompress(base64.b64decode(m.group(1)))


def cells_script(robot):
    """/hil/cells.sh of one robot: its run's arguments and one line per cell."""
    path, fw, sim = fc.robot_args(robot, root="/hil")
    q = lambda args: shlex.quote(" ".join(args))  # noqa: E731 (busy-box sh splits $FW_ARGS on spaces)
    lines = [f"FW_ARGS={q(['--robot', path] + FW_CAN + FW_TIMEOUT + fw)}", f"SIM_ARGS={q(['--robot', path] + SIM_CAN + sim)}"]
    for fault in NAMES:
        sim_extra = fc.spec(robot, fault, "can")["sim"]
        lines.append(" ".join(["cell", fault, "lockstep", str(fc.CAN_RUN_S[robot])] + [shlex.quote(a) for a in sim_extra]))
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def vm(tmp_path_factory):
    """Cells of a robot, one VM boot per robot, on first use."""
    cache = {}

    def get(robot):
        if robot in cache:
            return cache[robot]
        d = tmp_path_factory.mktemp(f"hil_fault_matrix_{robot}")
        (d / "cells.sh").write_text(cells_script(robot))
        cmd = [str(ROOT / "tests/hil/vm.sh"), "run", "--payload", str(ROOT / "tests/hil/fault_matrix_payload.sh"),
               "--bin", str(BUILD / "bin/rcs-fw"), "--bin", str(BUILD / "bin/rcs-sim"),
               "--bin", str(BUILD / "bin/rcs-logger"), "--file", f"{ROOT / 'host/robots'}:/hil/host/robots",
               "--file", f"{ROOT / 'firmware/can/rcs.dbc'}:/hil/rcs.dbc", "--file", f"{d / 'cells.sh'}:/hil/cells.sh",
               "--timeout", "900", "--smp", "2"]
        p = subprocess.run(cmd, capture_output=True, text=True, env=ENV, timeout=1000)
        (d / "vm_stdout.txt").write_text(p.stdout)
        assert p.returncode == 0 and "MATRIX-DONE" in p.stdout, p.stdout[-3000:] + p.stderr[-3000:]
        cells = {}
        for fault in NAMES:
            s = fc.spec(robot, fault, "can")
            log = d / f"{robot}_{fault}_can.lcmlog"
            log.write_bytes(block(p.stdout, "LOG-" + fault))
            rc = re.search(rf"rc {fault} fw=(\d+) sim=(\d+)", p.stdout)
            cell = {"robot": robot, "fault": fault, "transport": "can", "clock": "lockstep",
                    "duration_s": fc.CAN_RUN_S[robot], "sim_args": s["sim"], "expect": s["expect"],
                    "fw_stderr": block(p.stdout, "FW-" + fault).decode(),
                    "sim_stderr": block(p.stdout, "SIM-" + fault).decode()}
            try:
                cell.update(fc.measure(log, robot))
            except Exception as e:  # noqa: BLE001 (the cell's test reports it, with both programs' stderr)
                cell["error"] = f"{robot}/{fault}: {e}\n{cell['fw_stderr'][-1500:]}{cell['sim_stderr'][-1500:]}"
            cell["fw_rc"], cell["sim_rc"] = int(rc.group(1)), int(rc.group(2))
            m = re.search(r"overruns=(\d+)", cell["sim_stderr"])
            cell["sim_overruns"] = int(m.group(1)) if m else None
            cells[fault] = cell
        cache[robot] = cells
        return cells
    return get


@pytest.mark.parametrize("robot,fault", CELLS, ids=[f"{r}-{f}" for r, f in CELLS])
def test_fault_cell_can(vm, robot, fault):
    cells = vm(robot)
    cell, ref = cells[fault], cells["clean"]
    assert "error" not in cell and "error" not in ref, cell.get("error") or ref.get("error")
    c = cell["counts"]
    ctx = (f"{robot}/{fault} over CAN: {cell['outcome']}, figure {cell['figure']} (clean {ref['figure']}), "
           f"ticks_to_fault {cell['ticks_to_fault']}, {cell['status']}, {c}\n{cell['fw_stderr'][-1500:]}"
           f"{cell['sim_stderr'][-800:]}")
    fc.check_run(cell)                     # no crash, nothing lost from the log
    if fault == "clean":
        assert cell["outcome"] == "tracking", ctx
    else:
        fc.judge(cell, ref)                # the stated outcome
    if fault == "bus_off":
        assert c["injected_bus_off"] == 1 and c["can_error_frames"] == 1 and c["can_write_errors"] == 0, ctx
        # the error frame came through CAN_RAW_ERR_FILTER, was counted and was the reason
        assert cell["status"]["frames_other"] == 1 and cell["outcome"] == "fault:bus_off", ctx
    if fault == "nan":
        # every NaN state went out as invalid raw values and was refused, none faulted
        assert c["injected_nans"] == fc.NAN_TICKS and cell["status"]["states_malformed"] == fc.NAN_TICKS, ctx
    fc.record(BUILD, cell, ref)
