"""Bad input to the running firmware over
LCM. The test plays the plant itself (lcmnet.Peer) so it can send what a
broken or hostile peer would: malformed bytes, wrong types, wrong sizes,
wrong joint counts, repeated states, NaN, and then silence."""
import math
import struct
import subprocess
import time

import pytest

import lcmnet
import scenario
from rcs import arm_command_t, arm_state_t, controller_status_t

ROBOT = str(scenario.ROOT / "host/robots/arm2.robot")


def state(seq, q=(1.0899, 1.1448), qd=(0.0, 0.0), n=2):
    m = arm_state_t()
    m.seq = seq
    m.t_us = seq * 1000
    m.num_joints = n
    m.q_rad = list(q) + [0.0] * (7 - len(q))
    m.qd_rad_s = list(qd) + [0.0] * (7 - len(qd))
    return m.encode()


class Firmware:
    """rcs-fw in real-time mode on a private LCM URL, with this test as plant."""

    def __init__(self, build, *args):
        self.url = scenario.lcm_url()
        self.peer = lcmnet.Peer(self.url)
        cmd = [str(build / "bin/rcs-fw"), "--robot", ROBOT, "--clock", "realtime", "--lcm-url", self.url,
               "--controller", "smc_pi_sat", "--duration", "1.5", "--wait-state", "5"] + list(args)
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.msgs = []
        # the firmware announces itself on CTRL_CONFIG until it has a state
        t_end = time.monotonic() + 5
        while time.monotonic() < t_end and not any(c == "CTRL_CONFIG" for c, _ in self.msgs):
            self.msgs += self.peer.receive(0.05)
        assert any(c == "CTRL_CONFIG" for c, _ in self.msgs), "firmware did not announce itself"

    def play(self, frames, period_s=0.001):
        """Sends each item of frames (list of (channel, bytes)) one per period."""
        t = time.monotonic()
        for group in frames:
            for ch, data in group:
                self.peer.publish(ch, data)
            t += period_s
            while time.monotonic() < t:
                self.msgs += self.peer.receive(0.0)

    def finish(self):
        out, err = self.proc.communicate(timeout=20)
        self.msgs += self.peer.receive(0.2)
        self.peer.close()
        self.stderr = err
        return self.proc.returncode

    def statuses(self):
        return [controller_status_t.decode(d) for c, d in self.msgs if c == "CTRL_STATUS"]

    def commands(self):
        return [arm_command_t.decode(d) for c, d in self.msgs if c == "ARM_COMMAND"]


def good_states(first, count):
    return [[("ARM_STATE", state(first + k))] for k in range(count)]


def test_malformed_and_wrong_size_messages_are_counted_and_ignored(build):
    # a generous freshness limit: this test is about bad bytes, not about timing
    fw = Firmware(build, "--duration", "0.6", "--stale-ticks", "300")
    junk = [
        b"",                                  # empty
        b"\x01\x02\x03",                      # too short for a fingerprint
        state(10)[:-5],                        # truncated
        state(11) + b"\x00" * 8,               # trailing bytes: wrong size
        arm_command_t().encode(),              # another type's fingerprint
        bytes(range(256)) * 2,                 # garbage
    ]
    frames = good_states(0, 100)
    frames += [[("ARM_STATE", j)] for j in junk]            # 6 malformed
    frames += [[("ARM_STATE", state(200 + k, n=3))] for k in range(3)]   # 3 wrong joint count
    frames += [[("ARM_STATE", state(99))]]                   # 1 older than the newest
    frames += good_states(300, 900)          # outlasts the firmware's 0.6 s
    fw.play(frames)
    rc = fw.finish()
    st = fw.statuses()[-1]
    assert st.states_malformed == 6, fw.stderr
    assert st.states_rejected == 4
    assert st.states_received >= 300
    assert st.state_name == "running", (st.state_name, st.fault_reason)
    # every command answers a good state and stays finite
    for c in fw.commands():
        assert c.num_joints == 2 and all(math.isfinite(x) for x in c.tau_nm)
        assert c.state_seq < 200 or c.state_seq >= 300
    assert rc == 0


def test_silence_beyond_the_freshness_limit_faults_stale_state_and_zero_torque(build):
    fw = Firmware(build, "--stale-ticks", "20")
    fw.play(good_states(0, 300))
    fw.play([[] for _ in range(200)])        # the plant goes silent
    rc = fw.finish()
    assert rc == 3
    st = fw.statuses()[-1]
    assert st.state_name == "fault" and st.fault_reason == "stale_state"
    assert st.bridged_ticks >= 20
    cmds = fw.commands()
    safe = [c for c in cmds if c.mode == arm_command_t.MODE_SAFE]
    assert safe, "no safe command after the fault"
    # The safe reaction ramps the torque to zero over --safe-ramp-ticks (100),
    # zero from then on (test_fw_faults.py checks the ramp itself)
    last = max((c for c in cmds if c.mode == arm_command_t.MODE_TORQUE), key=lambda c: c.seq)
    for c in safe:
        j = c.seq - safe[0].seq
        for i in range(2):
            assert c.tau_nm[i] == pytest.approx(max(0.0, 1 - (j + 1) / 100) * last.tau_nm[i], abs=1e-12)
        if j >= 100:
            assert all(x == 0.0 for x in c.tau_nm)
    # the fault came after the limit of bridged ticks, not before
    first_fault = next(s for s in fw.statuses() if s.state_name == "fault")
    assert first_fault.states_received == 300   # every good state was in before the fault


def test_nonfinite_state_faults_nonfinite_state(build):
    fw = Firmware(build)
    bad = [[("ARM_STATE", state(100, q=(float("nan"), 1.0)))]]
    fw.play(good_states(0, 100) + bad + good_states(101, 200))
    rc = fw.finish()
    assert rc == 3
    st = fw.statuses()[-1]
    assert st.state_name == "fault" and st.fault_reason == "nonfinite_state"
    answer = [c for c in fw.commands() if c.state_seq == 100]
    assert answer and answer[0].mode == arm_command_t.MODE_SAFE
    # The first tick of the safe ramp, 0.99 of the last torque (no damping: no usable qd)
    last = max((c for c in fw.commands() if c.mode == arm_command_t.MODE_TORQUE), key=lambda c: c.seq)
    assert list(answer[0].tau_nm[:2]) == pytest.approx([0.99 * x for x in last.tau_nm[:2]], abs=1e-12)
    assert all(c.mode == arm_command_t.MODE_SAFE for c in fw.commands() if c.state_seq > 100)


def test_bad_command_line_and_files_give_clear_errors(build, tmp_path):
    exe = str(build / "bin/rcs-fw")
    cases = [
        ([], "--robot FILE is required"),
        (["--robot", "/nonexistent"], "cannot open"),
        (["--robot", ROBOT, "--controller", "pid"], "bad value 'pid' for --controller: expected smc_sgn"),
        (["--robot", ROBOT, "--C", "5,x"], "bad value '5,x' for --C"),
        (["--robot", ROBOT, "--phi", "0.5,0.5,0.5"], "robot has 2 joints"),
        (["--robot", ROBOT, "--to-xy", "1,1"], "out of reach"),
        (["--robot", ROBOT, "--alpha", "-1"], "expected a number > 0"),
        (["--robot", ROBOT, "--bogus", "1"], "unknown option --bogus"),
        (["--robot", ROBOT, "--tf"], "--tf needs a value"),
    ]
    bad_cfg = tmp_path / "bad.conf"
    bad_cfg.write_text("controller = smc_sat\nki = [75, oops]\n")
    cases.append((["--robot", ROBOT, "--config", str(bad_cfg)], "bad.conf:2: bad number"))
    bad_robot = tmp_path / "bad.robot"
    bad_robot.write_text((scenario.ROOT / "host/robots/arm2.robot").read_text() + "lenght_m = 1\n")
    cases.append((["--robot", str(bad_robot)], "unknown key: lenght_m"))
    for args, msg in cases:
        p = subprocess.run([exe] + args, capture_output=True, text=True, timeout=10)
        assert p.returncode == 2, (args, p.returncode, p.stderr)
        assert msg in p.stderr, (args, p.stderr)
        assert "Traceback" not in p.stderr and len(p.stderr.splitlines()) == 1
    p = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=10)
    assert p.returncode == 0 and "usage: rcs-fw" in p.stdout


def test_config_file_sets_options(build, tmp_path):
    cfg = tmp_path / "pi.conf"
    cfg.write_text("controller = smc_sat\nC = [4, 6]\ngain = 300\nwait_state = 0.2\n")
    p = subprocess.run([str(build / "bin/rcs-fw"), "--robot", ROBOT, "--config", str(cfg),
                        "--lcm-url", scenario.lcm_url()], capture_output=True, text=True, timeout=10)
    assert p.returncode == 3     # no plant: it waited 0.2 s for a state
    assert "smc_sat" in p.stderr and "K = 300.0" in p.stderr
