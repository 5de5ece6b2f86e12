"""The simulator rejects bad commands (non-finite, wrong joint count, unknown
mode, undecodable) and counts them, never integrating them: the test plays
the firmware in lockstep and compares the trajectory with a clean run."""
import math
import subprocess
import time

import lcmnet
import scenario
from rcs import arm_command_t, arm_state_t, param_set_t, sim_status_t

ROBOT = str(scenario.ROOT / "host/robots/arm2.robot")
STEPS = 60


def command(seq, tau=(0.3, 0.1), n=2, mode=arm_command_t.MODE_TORQUE):
    c = arm_command_t()
    c.seq = seq
    c.state_seq = seq
    c.t_us = seq * 1000
    c.num_joints = n
    c.mode = mode
    c.tau_nm = list(tau) + [0.0] * (7 - len(tau))
    return c.encode()


def run_plant(build, bad_every):
    url = scenario.lcm_url()
    peer = lcmnet.Peer(url)
    sim = subprocess.Popen([str(build / "bin/rcs-sim"), "--robot", ROBOT, "--clock", "lockstep",
                            "--duration", str(STEPS / 1000), "--lcm-url", url, "--wait-ready", "5", "--quiet"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    hello = param_set_t()
    hello.source, hello.robot, hello.kind = "firmware", "arm2", "test"
    states, statuses, rejected_sent = {}, [], 0
    t_end = time.monotonic() + 20
    while sim.poll() is None and time.monotonic() < t_end:
        if not states:
            peer.publish("CTRL_CONFIG", hello.encode())
        for ch, data in peer.receive(0.02):
            if ch == "SIM_STATUS":
                statuses.append(sim_status_t.decode(data))
            if ch != "ARM_STATE":
                continue
            s = arm_state_t.decode(data)
            if s.seq in states:
                continue
            states[s.seq] = s
            if bad_every and s.seq % bad_every == 0 and s.seq < STEPS:   # the last state is not answered
                # three bad answers first: each must be refused, then the good one
                for bad in (command(s.seq, tau=(math.nan, 0.1)), command(s.seq, n=3),
                            command(s.seq, mode=7), b"\x00junk"):
                    peer.publish("ARM_COMMAND", bad)
                    rejected_sent += 1
            peer.publish("ARM_COMMAND", command(s.seq))
    out, err = sim.communicate(timeout=10)
    # what was still on its way when the simulator exited (a loaded machine)
    for ch, data in peer.receive(0.2):
        if ch == "SIM_STATUS":
            statuses.append(sim_status_t.decode(data))
        elif ch == "ARM_STATE":
            s = arm_state_t.decode(data)
            states.setdefault(s.seq, s)
    peer.close()
    assert sim.returncode == 0, err
    return states, statuses[-1], rejected_sent


def test_bad_commands_are_rejected_counted_and_never_integrated(build):
    clean, st_clean, _ = run_plant(build, bad_every=0)
    dirty, st_dirty, sent = run_plant(build, bad_every=5)
    assert st_dirty.done == 1 and st_clean.done == 1
    assert st_clean.commands_rejected == 0
    assert st_dirty.commands_rejected == sent > 0
    assert len(clean) == len(dirty) == STEPS + 1
    k = max(clean)
    for i in range(2):
        assert dirty[k].q_rad[i] == clean[k].q_rad[i]
        assert dirty[k].qd_rad_s[i] == clean[k].qd_rad_s[i]
    # the torque applied is the good command's, never the NaN one
    assert all(math.isfinite(x) for s in dirty.values() for x in s.tau_applied_nm)
