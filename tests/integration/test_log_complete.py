"""A 60 s logged run shows zero missing messages.

The 2-link paper scenario (PI-sat) for 60 s on the 1 kHz clock (both
programs realtime), over LCM, recorded by rcs-logger through scenario.run
(clock="realtime"; SCHED_FIFO where the kernel allows it). Every message sent
must be in the log:

* the firmware's ARM_COMMAND and ARM_SETPOINT and both status streams carry
  a per-message counter (seq 0, 1, 2, ..): no value may be missing or twice,
  and the number of commands is the firmware's commands_sent;
* the tick-keyed channels (ARM_TRUTH, ARM_STATE; analyze_run's "gaps"): a
  tick the simulator skipped on a realtime overrun is never sent (rcs-sim's
  policy: the plant moves on, state k is not published; its summary counts
  them), so missing ticks must be exactly those: the same ticks on both
  channels and as many as rcs-sim's overruns (zero on a quiet machine);
* analyze_run's answer gaps of ARM_COMMAND/ARM_SETPOINT (states without an
  answer) are exactly the states the firmware superseded (two in one poll:
  states_received - fresh_ticks), their duplicates exactly its bridged ticks.

Then the analysis must see a loss: a copy of the log with events cut out
(ARM_TRUTH, ARM_STATE and ARM_COMMAND of a few ticks) is reported with those
gaps, and by the log's event numbers.

    RCS_BUILD=$PWD/build /usr/bin/python3 -m pytest -q tests/integration/test_log_complete.py
"""
import struct

import pytest

import analyze_run
import fault_cells as fc
import lcmlog
import scenario

RUN_S = 60.0


@pytest.fixture(scope="module")
def run60(build, tmp_path_factory):
    d = tmp_path_factory.mktemp("log_complete")
    # the firmware stops 0.1 s before the plant: on its own clock it would
    # otherwise outlive the plant's last state and fault stale_state at the end.
    # No overrun budget: this run is about messages; a shared CI machine gave
    # a burst of > 10 overruns in 1000 ticks once in 60 s (34 in all) and the
    # SCHED_FIFO default budget faulted the run. The budget has its own test
    # (test_fw_faults.py, --inject-compute-us).
    fw = ["--duration", str(RUN_S - 0.1), "--overrun-budget", "-1"]
    res = scenario.run_scenario(d / "arm2_rt60.lcmlog", "arm2_pi_sat", build, fw_extra=fw, duration_s=RUN_S,
                                clock="realtime", rt_priority=20, timeout_s=RUN_S + 60)
    assert res["sim_rc"] == 0 and res["fw_rc"] == 0, res["fw_stderr"][-2000:] + res["sim_stderr"][-2000:]
    return res


def overruns(res):
    import re
    return int(re.search(r"overruns=(\d+)", res["sim_stderr"]).group(1))


def test_60s_realtime_run_loses_no_message(run60):
    a = analyze_run.analyze_log(run60["log"])
    msgs = fc.read_log(run60["log"])
    st = msgs["CTRL_STATUS"][-1]
    assert a["final_state"] == "running", a["fault_reason"]
    assert a["duration_s"] >= RUN_S - 0.01
    assert not a["log_info"]["event_number_gaps"] and not a["log_info"]["truncated"]
    # per-message counters: nothing lost, nothing twice
    for ch in ("ARM_COMMAND", "ARM_SETPOINT", "CTRL_STATUS", "SIM_STATUS"):
        g = fc.counter_gaps(msgs[ch])
        assert g["missing"] == 0 and g["duplicates"] == 0, (ch, g)
    # one command per tick run; how many ticks ran is the machine's business
    # (a realtime tick that overran skips to the next deadline, counted)
    assert len(msgs["ARM_COMMAND"]) == st.commands_sent == st.ticks, (st.commands_sent, st.ticks, st.overruns)
    # tick-keyed channels: only the ticks the simulator never sent
    skipped = overruns(run60)
    g = a["gaps"]
    truth = {m.seq for m in msgs["ARM_TRUTH"]}
    sensed = {m.seq for m in msgs["ARM_STATE"]}
    assert truth == sensed, (sorted(truth ^ sensed)[:20])
    assert g["ARM_TRUTH"]["missing"] == g["ARM_STATE"]["missing"] == skipped, (g["ARM_TRUTH"], skipped)
    assert g["ARM_TRUTH"]["duplicates"] == g["ARM_STATE"]["duplicates"] == 0
    # the log has every state sent; the firmware (stopped 0.1 s before the plant,
    # and its own link: UDP, its 30-message LCM queue) did not take them all
    assert st.states_received <= len(sensed) and len(sensed) - st.states_received <= 0.005 * len(sensed), \
        (st.states_received, len(sensed))
    # answers: states the firmware superseded, ticks it bridged
    # (a state taken in after the last tick, the firmware stopping first, is
    # received but neither answered nor a gap: at most one)
    for ch in ("ARM_COMMAND", "ARM_SETPOINT"):
        superseded = st.states_received - st.fresh_ticks
        assert superseded - 1 <= g[ch]["missing"] <= superseded, (ch, g[ch], st.states_received, st.fresh_ticks)
        assert g[ch]["duplicates"] == st.bridged_ticks, (ch, g[ch], st.bridged_ticks)
    print(f"60 s realtime: {len(truth)} ticks logged, {skipped} skipped by rcs-sim overruns, "
          f"{st.states_received - st.fresh_ticks} states superseded and {st.bridged_ticks} ticks bridged "
          f"in rcs-fw; 0 messages lost")


def _cut(src, dst, drop):
    """Copies an LCM log without the events for which drop(event) is true
    (event numbers kept: the copy has holes, as a lossy recorder's would)."""
    out = bytearray()
    hdr = struct.Struct(">Iqqii")
    for ev in lcmlog.LogReader(str(src)):
        if drop(ev):
            continue
        ch = ev.channel.encode()
        out += hdr.pack(lcmlog.SYNC_WORD, ev.event_number, ev.timestamp_us, len(ch), len(ev.data)) + ch + ev.data
    dst.write_bytes(bytes(out))


def _complete_window(truth, answered, start, n):
    """The first n consecutive ticks from start that the run logged in full."""
    k = start
    while not all(t in truth and t in answered for t in range(k, k + n)):
        k += 1
    return set(range(k, k + n))


def test_analysis_reports_a_gap_cut_out_of_the_log(run60, tmp_path):
    from rcs import arm_command_t, arm_state_t
    full = analyze_run.analyze_log(run60["log"])
    msgs = fc.read_log(run60["log"])
    truth = {m.seq for m in msgs["ARM_TRUTH"]}
    answered = {m.state_seq for m in msgs["ARM_COMMAND"]}
    cut_truth = _complete_window(truth, answered, 20000, 3)     # three ticks of ground truth
    cut_state = _complete_window(truth, answered, 30000, 1)     # one sensed state
    cut_cmd = _complete_window(truth, answered, 40000, 10)      # the answers to ten states

    def drop(ev):
        if ev.channel == "ARM_TRUTH":
            return arm_state_t.decode(ev.data).seq in cut_truth
        if ev.channel == "ARM_STATE":
            return arm_state_t.decode(ev.data).seq in cut_state
        if ev.channel == "ARM_COMMAND":
            return arm_command_t.decode(ev.data).state_seq in cut_cmd
        return False
    cut = tmp_path / "cut.lcmlog"
    _cut(run60["log"], cut, drop)
    a = analyze_run.analyze_log(str(cut))
    g, g0 = a["gaps"], full["gaps"]
    assert g["ARM_TRUTH"]["missing"] == g0["ARM_TRUTH"]["missing"] + 3
    assert g["ARM_STATE"]["missing"] == g0["ARM_STATE"]["missing"] + 1
    assert g["ARM_COMMAND"]["missing"] == g0["ARM_COMMAND"]["missing"] + 10
    # the answers to the ticks whose truth was cut now answer no state
    assert g["ARM_COMMAND"]["orphans"] == g0["ARM_COMMAND"]["orphans"] + 3
    assert a["log_info"]["event_number_gaps"], "event-number holes of the cut events not reported"
    assert any("ARM_TRUTH" in w and "missing" in w for w in a["warnings"]), a["warnings"]
    assert any("event-number gaps" in w for w in a["warnings"]), a["warnings"]
    # and the per-message counter shows the commands lost
    assert fc.counter_gaps(fc.read_log(cut)["ARM_COMMAND"])["missing"] >= 10
