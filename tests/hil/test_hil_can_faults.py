"""Acceptances 3 and 5 of the CAN issue, over a real vcan0 inside the HIL VM.

3. Bad frames are counted and ignored, each kind on its own counter: wrong
   DLC, unknown ID, a repeated and a stale rolling counter, an invalid raw
   value, and a burst of 1,000 junk frames written back to back; frames
   outside the firmware's kernel filter never reach it. State loss on the bus
   faults `stale_state` after the freshness limit (20 ticks), as over LCM
   (tests/integration/test_fw_bad_input.py), with zero-torque safe commands.
5. Zero heap calls in the firmware over >= 10,000 steady ticks over CAN: the
   2-link closed loop with rcs-sim under the LD_PRELOAD heap probe, with the
   same bad frames and burst injected half way, which the loop rides through.

One VM run (tests/hil/can_faults_payload.sh) does both; can_inject.c says
what it sends. The counts asserted are exact: the injector reports what it
sent, the firmware's CTRL_STATUS what it refused and why."""
import base64
import gzip
import json
import re
import subprocess
import sys

import numpy as np
import pytest

from test_vm_smoke import BUILD, ENV, ROOT

sys.path.insert(0, str(ROOT / "host" / "tools"))
sys.path.insert(0, str(BUILD / "gen/py"))
import analyze_run  # noqa: E402
import lcmlog  # noqa: E402
import rcs_run  # noqa: E402
import scenarios  # noqa: E402


def block(out, name):
    m = re.search(name + r"-BEGIN\n(.*?)\n?" + name + "-END", out, re.S)
    assert m and m.group(1).strip(), f"no {name} block came back from the VM:\n" + out[-3000:]
    return gzip.decompress(base64.b64decode(m.group(1)))


def statuses(path):
    from rcs import controller_status_t
    return [controller_status_t.decode(ev.data) for ev in lcmlog.LogReader(str(path))
            if ev.channel == "CTRL_STATUS"]


# The closed loop of phase B (and the firmware of A and S): 11 s of arm2_pi_sat,
# the plant at the VM's sub-steps (tests/integration/fault_cells.py).
sys.path.insert(0, str(ROOT / "tests" / "integration"))
from fault_cells import CAN_SUBSTEPS  # noqa: E402
SCENARIO = ("arm2_pi_sat", ["duration_s=11", f"plant.substeps={CAN_SUBSTEPS['arm2']}"])


@pytest.fixture(scope="module")
def vm(tmp_path_factory):
    d = tmp_path_factory.mktemp("can_faults")
    (d / "scenario.sh").write_text(rcs_run.vm_script(scenarios.load(*SCENARIO)))
    cmd = [str(ROOT / "tests/hil/vm.sh"), "run", "--payload", str(ROOT / "tests/hil/can_faults_payload.sh"),
           "--bin", str(BUILD / "bin/rcs-fw"), "--bin", str(BUILD / "bin/rcs-sim"), "--bin", str(BUILD / "bin/rcs-logger"),
           "--bin", str(BUILD / "hil/bin/can_inject"),
           "--file", f"{BUILD / 'lib/heap_probe.so'}:/hil/heap_probe.so",
           "--file", f"{ROOT / 'host/robots'}:/hil/host/robots",
           "--file", f"{ROOT / 'firmware/can/rcs.dbc'}:/hil/rcs.dbc", "--file", f"{d / 'scenario.sh'}:/hil/scenario.sh",
           "--timeout", "600", "--smp", "2"]
    p = subprocess.run(cmd, capture_output=True, text=True, env=ENV, timeout=700)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    out = p.stdout
    r = {"out": out}
    for phase in "ASB":
        r["inj_" + phase] = json.loads(block(out, "INJ-" + phase))
        r["fw_" + phase] = block(out, "FW-" + phase).decode()
        log = d / f"{phase}.lcmlog"
        log.write_bytes(block(out, "LOG-" + phase))
        r["log_" + phase] = log
        r["rc_" + phase] = int(re.search(rf"fw_{phase.lower()}_rc=(\d+)", out).group(1))
    r["heap"] = block(out, "HEAP-B").decode()
    return r


def assert_refusals_match(st, inj):
    """Every frame sent is accounted for on its own counter; none was lost."""
    assert st.frames_lost_kernel == 0
    assert st.frames_bad_dlc == inj["wrong_dlc"] + inj["burst_bad_dlc"]
    assert st.frames_bad_id == inj["unknown_id"] + inj["burst_bad_id"]    # the filtered ones never arrive
    assert st.frames_bad_range == inj["bad_range"] == 5
    assert st.frames_other == 0
    assert inj["burst_bad_id"] + inj["burst_bad_dlc"] == 1000


def test_bad_frames_are_counted_by_kind_and_ignored(vm):
    st = statuses(vm["log_A"])[-1]
    inj = vm["inj_A"]
    # A ends with silence beyond its 300-tick freshness limit
    assert vm["rc_A"] == 3 and st.fault_reason == "stale_state", vm["fw_A"]
    first = next(s for s in statuses(vm["log_A"]) if s.state_name == "fault")
    assert first.states_received == 1000, vm["fw_A"]      # no fault while the junk came
    assert inj["good_states"] == 1000 and inj["write_retries"] == 0
    assert_refusals_match(st, inj)
    # the plant is this injector: repeated and stale are exact here
    assert st.frames_repeated == inj["repeated"] == 5
    assert st.frames_stale == inj["stale"] == 5
    assert st.states_received == 1000, vm["fw_A"]             # every good state, nothing else
    # the transport-neutral counters are the sums of the CAN ones
    assert st.states_malformed == st.frames_bad_id + st.frames_bad_dlc + st.frames_bad_range + st.frames_other
    assert st.states_rejected == st.frames_repeated + st.frames_stale
    assert st.sets_dropped == 0
    assert "0 lost in the kernel" in vm["fw_A"]


def test_state_loss_on_the_bus_faults_stale_state_with_safe_commands(vm):
    sts = statuses(vm["log_S"])
    assert vm["rc_S"] == 3, vm["fw_S"]                          # rcs-fw exits 3 on a fault
    first = next(s for s in sts if s.state_name == "fault")
    assert first.fault_reason == "stale_state"
    # the fault came with the silence, not before: every good state was in
    assert first.states_received == vm["inj_S"]["good_states"] == 500, vm["fw_S"]
    assert first.bridged_ticks >= 20
    inj = vm["inj_S"]
    # the safe reaction: MODE_SAFE from the fault on, the torque ramped to zero
    # within 100 ticks (fw_limits.h): at most 2 joints x 100 nonzero values
    assert inj["cmds_safe"] > 100 and inj["cmds_bad_mode"] == 0
    assert inj["cmds_safe_nonzero"] <= 2 * 100, inj


def test_after_a_100_state_silence_the_firmware_seq_and_time_are_the_plants(vm):
    """The states after the silence (seq 600..799: 100 were never sent) are
    taken with the plant's seq and time: the 16-bit STATE_FD counter tells
    100 lost states from stale data, where a 4-bit one would have unwrapped
    them 96 states short (t 0.703 s for the plant's 0.799 s)."""
    inj = vm["inj_S"]
    assert inj["good_states"] == 500 and inj["resumed_states"] == 200 and inj["last_seq"] == 799, inj
    last = statuses(vm["log_S"])[-1]
    assert last.states_received == 700, vm["fw_S"]        # every resumed state taken, none refused as stale
    assert last.frames_stale == 0 and last.frames_repeated == 0
    assert last.t_us == inj["last_seq"] * 1000, (last.t_us, vm["fw_S"])


def test_zero_heap_calls_over_10000_ticks_over_can_with_junk_injected(vm):
    m = re.match(r"calls=(\d+) ticks=(\d+)", vm["heap"])
    assert m, vm["heap"]
    calls, ticks = int(m.group(1)), int(m.group(2))
    assert ticks >= 10000, vm["heap"]
    assert calls == 0, f"heap calls in steady state over CAN: {vm['heap']}"
    assert vm["rc_B"] == 0, vm["fw_B"]
    st = statuses(vm["log_B"])[-1]
    inj = vm["inj_B"]
    assert_refusals_match(st, inj)
    # the plant runs on: a "repeated" frame can be stale by the time it lands.
    # rcs-sim sends a state again when no answer came in 200 ms of wall time
    # (its commands_late); under TCG on a loaded host the firmware, working
    # through the burst, can be that late, and it refuses the copy as repeated.
    from rcs import sim_status_t
    resent = [sim_status_t.decode(ev.data) for ev in lcmlog.LogReader(str(vm["log_B"]))
              if ev.channel == "SIM_STATUS"][-1].commands_late
    assert inj["repeated"] + inj["stale"] == 10
    assert 10 <= st.frames_repeated + st.frames_stale <= 10 + resent, (st.frames_repeated, st.frames_stale, resent)
    assert st.states_received >= 11000 and st.state_name == "running"


def test_the_closed_loop_rides_through_the_junk(vm):
    r = analyze_run.analyze_log(str(vm["log_B"]), keep_series=True)
    assert r["final_state"] == "running" and r["num_states"] == 11001       # rcs-logger kept them all
    t, e = r["series"]["t"], r["series"]["e"]
    before = np.max(np.abs(e[(t >= 0.5) & (t < 5.0)]), axis=0)
    after = np.max(np.abs(e[t >= 5.0]), axis=0)
    # the junk arrives after 5,000 states: no joint's error grows beyond the
    # first part's (same trajectory and disturbance phase family)
    (BUILD / "hil").mkdir(exist_ok=True)
    (BUILD / "hil/can_faults_summary.json").write_text(json.dumps({
        "max_abs_e_0_5_to_5s_rad": before.tolist(), "max_abs_e_after_5s_rad": after.tolist(),
        "injected_A": vm["inj_A"], "injected_B": vm["inj_B"], "heap": vm["heap"].strip(),
        "timing_A": {f: getattr(statuses(vm["log_A"])[-1], f) for f in analyze_run.TIMING_FIELDS}}, indent=1))
    assert np.all(after <= 1.5 * before + 1e-5), (before, after)
