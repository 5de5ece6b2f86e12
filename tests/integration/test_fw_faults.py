"""Every fault reason of the firmware is reachable and
asserted over LCM, the test playing the plant (lcmnet.Peer) as in
test_fw_bad_input.py; the safe reaction (a linear torque ramp to zero within
--safe-ramp-ticks with damping opposing qd, MODE_SAFE on every command after
the fault), the latch (good states do not clear a fault) and the explicit
reset on CTRL_RESET (refused while the condition persists, then armed ->
running); the state sequence init -> armed -> running. tension_limit of the
tendon robot: a lockstep run of its diverging output (alpha1)."""
import math
import subprocess
import time

import pytest

import analyze_run
import lcmnet
import scenario
from rcs import arm_command_t, arm_state_t, controller_status_t, ctrl_reset_t, param_set_t

ROBOT = str(scenario.ROOT / "host/robots/arm2.robot")
Q0 = (1.0899, 1.1448)          # near the IK of (0, 0.3): the paper's start
D_ARM2 = 0.5                   # default safe damping of arm2, N m s/rad
RAMP = 100                     # default --safe-ramp-ticks


def state(seq, q=Q0, qd=(0.0, 0.0)):
    m = arm_state_t()
    m.seq = seq
    m.t_us = seq * 1000
    m.num_joints = 2
    m.q_rad = list(q) + [0.0] * 5
    m.qd_rad_s = list(qd) + [0.0] * 5
    return m.encode()


def reset_msg(seq, reason=b"test"):
    m = ctrl_reset_t()
    m.seq = seq
    m.reason = reason.ljust(32, b"\0")[:32]
    return m.encode()


class Firmware:
    """rcs-fw in real-time mode on a private LCM URL, with this test as plant.
    The trajectory is a hold (from = to = Q0), so a plant standing at Q0 is on it."""

    def __init__(self, build, *args, duration=1.5):
        self.url = scenario.lcm_url()
        self.peer = lcmnet.Peer(self.url)
        q = ",".join(str(x) for x in Q0)
        cmd = [str(build / "bin/rcs-fw"), "--robot", ROBOT, "--clock", "realtime", "--lcm-url", self.url,
               "--controller", "smc_pi_sat", "--duration", str(duration), "--wait-state", "5",
               "--from-q", q, "--to-q", q] + list(args)
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.msgs = []
        self.seq = 0
        t_end = time.monotonic() + 5
        while time.monotonic() < t_end and not any(c == "CTRL_CONFIG" for c, _ in self.msgs):
            self.msgs += self.peer.receive(0.05)
        assert any(c == "CTRL_CONFIG" for c, _ in self.msgs), "firmware did not announce itself"

    def play(self, n, q=Q0, qd=(0.0, 0.0), every=1, extra=None, period_s=0.001):
        """n plant ticks; a state on every `every`-th; extra(k) -> [(channel, bytes)] more."""
        t = time.monotonic()
        for k in range(n):
            if k % every == 0:
                self.peer.publish("ARM_STATE", state(self.seq, q, qd))
            self.seq += 1
            for ch, data in (extra(k) if extra else []):
                self.peer.publish(ch, data)
            t += period_s
            while time.monotonic() < t:
                self.msgs += self.peer.receive(0.0)

    def silence(self, n, extra=None):
        t = time.monotonic()
        for k in range(n):
            self.seq += 1
            for ch, data in (extra(k) if extra else []):
                self.peer.publish(ch, data)
            t += 0.001
            while time.monotonic() < t:
                self.msgs += self.peer.receive(0.0)

    def finish(self):
        out, err = self.proc.communicate(timeout=30)
        self.msgs += self.peer.receive(0.2)
        self.peer.close()
        self.stderr = err
        return self.proc.returncode

    def statuses(self):
        return [controller_status_t.decode(d) for c, d in self.msgs if c == "CTRL_STATUS"]

    def commands(self):
        return sorted((arm_command_t.decode(d) for c, d in self.msgs if c == "ARM_COMMAND"), key=lambda c: c.seq)

    def config(self):
        m = [param_set_t.decode(d) for c, d in self.msgs if c == "CTRL_CONFIG"][-1]
        return dict(zip(m.names, m.values))

    def sequence(self):
        """State names in order, repeats collapsed."""
        out = []
        for s in sorted(self.statuses(), key=lambda s: s.seq):
            if not out or out[-1] != s.state_name:
                out.append(s.state_name)
        return out


def fault_of(fw):
    st = fw.statuses()[-1]
    return st.state_name, st.fault_reason


def check_safe_after_fault(fw, check_ramp=True):
    """Every command after the first safe one is safe; the arms' ramp: the
    j-th safe command is (1 - (j+1)/R) tau_last - D qd (qd of a fresh state,
    0 on a bridged tick), exactly zero from j = R on."""
    cmds = fw.commands()
    i0 = next(i for i, c in enumerate(cmds) if c.mode == arm_command_t.MODE_SAFE)
    assert i0 > 0, "the fault came before any torque command"
    assert all(c.mode == arm_command_t.MODE_SAFE for c in cmds[i0:])
    last = cmds[i0 - 1]
    assert last.mode == arm_command_t.MODE_TORQUE and last.seq == cmds[i0].seq - 1
    damped = 0
    prev_seq = last.state_seq
    for c in cmds[i0:]:
        j = c.seq - cmds[i0].seq
        fresh = c.state_seq != prev_seq
        prev_seq = c.state_seq
        if not check_ramp:
            continue
        if j >= RAMP:
            assert list(c.tau_nm[:2]) == [0.0, 0.0], (j, c.tau_nm[:2])
            continue
        s = 1.0 - (j + 1) / RAMP
        for i in range(2):
            residual = c.tau_nm[i] - s * last.tau_nm[i]
            if fresh and fw.qd_of(c.state_seq) is not None:
                qd = fw.qd_of(c.state_seq)[i]
                assert residual == pytest.approx(-D_ARM2 * qd, abs=1e-9), (j, i)
                if qd != 0.0:
                    assert residual * qd < 0, "damping opposes the velocity"
                    damped += 1
            elif not fresh:
                assert residual == pytest.approx(0.0, abs=1e-9), (j, i)
    return cmds[i0:], last, damped


@pytest.fixture
def fw_factory(build):
    made = []

    def make(*args, **kw):
        fw = Firmware(build, *args, **kw)
        fw.qd_by_seq = {}
        fw.qd_of = lambda seq: fw.qd_by_seq.get(seq)
        made.append(fw)
        return fw
    yield make
    for fw in made:
        if fw.proc.poll() is None:
            fw.proc.kill()


def test_state_sequence_init_armed_running_and_the_limits_are_published(fw_factory):
    fw = fw_factory(duration=0.6)
    fw.play(800)
    rc = fw.finish()
    assert rc == 0, fw.stderr
    assert fw.sequence() == ["init", "armed", "running"], fw.sequence()
    cmds = fw.commands()
    assert all(c.mode == arm_command_t.MODE_TORQUE for c in cmds)
    cfg = fw.config()
    assert cfg["arm_ticks"] == 10 and cfg["torque_limit_ticks"] == 50 and cfg["link_window_ticks"] == 1000
    assert cfg["link_quality_min"] == 0.5 and cfg["safe_ramp_ticks"] == 100
    assert cfg["overrun_budget"] == -1, "no SCHED_FIFO asked: the budget is off, overruns are counted"
    assert cfg["joint_margin_rad"] == 0.05 and cfg["velocity_margin"] == pytest.approx(0.1)
    assert cfg["safe_damping_nm_s_rad_1"] == 0.5 and cfg["lost_packets_margin"] == 3
    assert cfg["rt_requested"] == 0
    st = fw.statuses()[-1]
    assert st.resets_accepted == 0 and st.resets_refused == 0 and st.torque_rate_clamps == 0
    assert st.compute_p50_us <= st.compute_p99_us <= st.compute_p999_us <= st.compute_max_us + 1


def test_stale_state_safe_ramp_latch_and_reset(fw_factory):
    fw = fw_factory("--stale-ticks", "20", duration=2.0)
    fw.play(300)
    fw.silence(60, extra=lambda k: [("CTRL_RESET", reset_msg(k))] if k == 50 else [])   # refused: no state
    fw.play(300)                                   # good states again: still latched
    mid = fw.statuses()[-1]
    assert (mid.state_name, mid.fault_reason) == ("fault", "stale_state")
    assert mid.resets_refused == 1 and mid.resets_accepted == 0
    # the condition is gone: accepted. Sent amid fresh states (20 ticks in):
    # the statuses() above took milliseconds without a state, and a reset
    # then is (rightly) refused, the last tick having had no fresh state.
    # A loaded machine can stall this Python plant for a tick just as well,
    # so the reset is sent again every 100 ticks until a status shows it
    # accepted; each one sent is counted as accepted or refused.
    sent = []

    def reset_until_accepted(k):
        if k % 100 == 20 and not any(s.resets_accepted for s in fw.statuses()):
            sent.append(k)
            return [("CTRL_RESET", reset_msg(fw.seq))]
        return []
    fw.play(1400, extra=reset_until_accepted)     # outlasts the 2 s
    rc = fw.finish()
    assert rc == 0, fw.stderr
    st = fw.statuses()[-1]
    assert st.state_name == "running" and st.fault_reason == ""
    assert st.resets_accepted == 1 and st.resets_refused == 1 + len(sent) - 1, (sent, st.resets_refused)
    seq = fw.sequence()
    assert seq[:3] == ["init", "armed", "running"] and seq[3:] == ["fault", "armed", "running"], seq
    # the ramp: from the last torque command to zero in 100 ticks, no damping on bridged ticks
    cmds = fw.commands()
    i0 = next(i for i, c in enumerate(cmds) if c.mode == arm_command_t.MODE_SAFE)
    last = cmds[i0 - 1]
    assert abs(last.tau_nm[0]) > 0.1                # gravity: the ramp has something to do
    safe = [c for c in cmds[i0:] if c.mode == arm_command_t.MODE_SAFE]
    for c in safe:
        j = c.seq - cmds[i0].seq
        if c.state_seq == last.state_seq:           # bridged ticks of the silence: pure ramp
            for i in range(2):
                assert c.tau_nm[i] == pytest.approx(max(0.0, 1 - (j + 1) / RAMP) * last.tau_nm[i], abs=1e-12), j
        if j >= RAMP:
            assert list(c.tau_nm[:2]) == [0.0, 0.0], j   # complete within safe_ramp_ticks
    assert len(safe) > RAMP
    # after the reset: torque again, armed first (10 ticks holding the pose)
    i1 = i0 + len(safe)
    assert all(c.mode == arm_command_t.MODE_TORQUE for c in cmds[i1:])


def test_nonfinite_state(fw_factory):
    fw = fw_factory()
    fw.play(200)
    fw.peer.publish("ARM_STATE", state(fw.seq, q=(float("nan"), 1.0)))
    fw.seq += 1
    fw.play(300)
    rc = fw.finish()
    assert rc == 3 and fault_of(fw) == ("fault", "nonfinite_state")
    check_safe_after_fault(fw, check_ramp=False)


def test_joint_limit_with_damped_ramp_and_reset_refused_while_outside(fw_factory):
    qd = (0.4, -0.3)
    fw = fw_factory(duration=1.2)
    fw.play(300)                                    # at rest on the (hold) trajectory
    out = (Q0[0], 3.1416 + 0.06)                    # q2 beyond q_max + 0.05, moving
    for k in range(300, 900):
        fw.qd_by_seq[k] = qd
    fw.play(100, q=out, qd=qd, extra=lambda k: [("CTRL_RESET", reset_msg(k))] if k == 50 else [])
    fw.play(500, qd=qd)                             # back inside: still latched
    rc = fw.finish()
    assert rc == 3, fw.stderr
    st = fw.statuses()[-1]
    assert (st.state_name, st.fault_reason) == ("fault", "joint_limit")
    assert st.resets_refused == 1 and st.resets_accepted == 0
    safe, last, damped = check_safe_after_fault(fw)
    assert damped > 20, damped                      # damping acted on the fresh states of the ramp
    assert len(safe) > RAMP + 100


def test_velocity_limit(fw_factory):
    fw = fw_factory()
    fw.play(200)
    fw.play(5, qd=(0.0, 20.0 * 1.1 + 0.5))         # beyond qd_max (1 + 0.1)
    fw.play(300)
    rc = fw.finish()
    assert rc == 3 and fault_of(fw) == ("fault", "velocity_limit")
    check_safe_after_fault(fw, check_ramp=False)


def test_velocity_inside_the_margin_is_no_fault(fw_factory):
    # this plant holds q while it reports qd: frozen_state would (rightly) see
    # an encoder that stopped, so that check is off here
    fw = fw_factory("--frozen-ticks", "0", duration=0.5)
    fw.play(100)
    fw.play(5, qd=(0.0, 20.0 * 1.1 - 0.5))
    fw.play(500)
    assert fw.finish() == 0, fw.stderr
    assert fw.statuses()[-1].state_name == "running"


def test_torque_limit_when_the_law_saturates(fw_factory):
    # computed torque with a stiff gain, the plant held 0.5 rad off: u ~ 1e4 H >> tau_max = 50
    fw = fw_factory("--controller", "ctc", "--kp", "20000", "--kd", "100", duration=1.0)
    fw.play(600, q=(Q0[0] + 0.5, Q0[1]))
    rc = fw.finish()
    assert rc == 3 and fault_of(fw) == ("fault", "torque_limit")
    cmds = fw.commands()
    torque = [c for c in cmds if c.mode == arm_command_t.MODE_TORQUE]
    # clamped from the first tick: 50 ticks (--torque-limit-ms 50 at 1 kHz) of torque, then safe
    assert len(torque) == 50, len(torque)
    assert all(abs(c.tau_nm[0]) == 50.0 for c in torque)
    assert fw.statuses()[-1].torque_clamps >= 50


def test_link_quality_every_third_state(fw_factory):
    fw = fw_factory("--stale-ticks", "20", duration=2.0)
    fw.play(1800, every=3)
    rc = fw.finish()
    assert rc == 3, fw.stderr
    st = fw.statuses()[-1]
    assert (st.state_name, st.fault_reason) == ("fault", "link_quality")
    first = next(s for s in sorted(fw.statuses(), key=lambda s: s.seq) if s.state_name == "fault")
    assert first.ticks >= 1000, "only evaluated once the 1000-tick window is full"
    assert first.link_quality < 0.5 and first.bridged_ticks > 0
    check_safe_after_fault(fw, check_ramp=False)


def test_overrun_budget_with_injected_compute_time(fw_factory):
    fw = fw_factory("--inject-compute-us", "1500", "--overrun-budget", "10", duration=1.0)
    fw.play(800)
    rc = fw.finish()
    assert rc == 3, fw.stderr
    st = fw.statuses()[-1]
    assert (st.state_name, st.fault_reason) == ("fault", "overrun_budget")
    first = next(s for s in sorted(fw.statuses(), key=lambda s: s.seq) if s.state_name == "fault")
    assert first.overruns == 11 and first.overruns_window == 11, (first.overruns, first.overruns_window)
    assert st.compute_p50_us >= 1500
    check_safe_after_fault(fw, check_ramp=False)


def test_overruns_without_a_budget_are_counted_not_a_fault(fw_factory):
    fw = fw_factory("--inject-compute-us", "1500", duration=0.3)
    fw.play(500)
    assert fw.finish() == 0, fw.stderr
    assert fw.statuses()[-1].overruns > 11


def test_require_rt_refuses_to_start_when_not_granted(build):
    # CPU 1023 does not exist here: affinity is denied, so --require-rt must refuse
    p = subprocess.run([str(build / "bin/rcs-fw"), "--robot", ROBOT, "--require-rt", "--cpu", "1023",
                        "--wait-state", "0.2", "--lcm-url", scenario.lcm_url()],
                       capture_output=True, text=True, timeout=10)
    assert p.returncode == 5, p.stderr
    assert "affinity cpu 1023 denied" in p.stderr and "--require-rt: real time not granted" in p.stderr


def test_tension_limit_of_the_tendon_robot(build, tmp_path):
    res = scenario.run_tendon(tmp_path / "alpha1.lcmlog", "alpha1", build=build)
    assert res["sim_rc"] == 0, res["sim_stderr"]
    assert res["fw_rc"] == 3, res["fw_stderr"]
    r = analyze_run.analyze_tendon_log(res["log"], gen_dir=build / "gen" / "py")
    assert r["outcome"] == "fault:tension_limit", r["outcome"]


def test_torque_rate_limit_bounds_every_step_and_is_counted(fw_factory):
    fw = fw_factory("--torque-rate-max-nm-s", "2000", duration=0.8)
    fw.play(200)
    fw.play(300, q=(Q0[0] + 0.3, Q0[1]))           # the law asks for a step of several N m
    fw.play(400)
    assert fw.finish() == 0, fw.stderr
    cmds = [c for c in fw.commands() if c.mode == arm_command_t.MODE_TORQUE]
    steps = [max(abs(a - b) for a, b in zip(c.tau_nm[:2], p.tau_nm[:2])) for p, c in zip(cmds, cmds[1:])
             if c.seq == p.seq + 1]
    assert max(steps) <= 2000 * 1e-3 + 1e-9, max(steps)
    assert max(steps) > 1.99                        # it acted
    st = fw.statuses()[-1]
    assert st.torque_rate_clamps > 0 and st.state_name == "running"
    assert fw.config()["tau_rate_max_nm_s_1"] == 2000


def test_rt_report_and_the_overrun_budget_it_implies(fw_factory):
    fw = fw_factory("--rt", "--wait-state", "0.3")
    fw.finish()
    cfg = fw.config()
    assert cfg["rt_requested"] == 1 and cfg["rt_priority"] == 80
    assert "rt: SCHED_FIFO 80 " in fw.stderr and "mlockall " in fw.stderr
    granted = cfg["rt_fifo_granted"] == 1
    assert ("SCHED_FIFO 80 granted" in fw.stderr) == granted
    # the deadline budget needs a real-time thread: 10 under SCHED_FIFO, off otherwise
    assert cfg["rt_thread"] == (1 if granted else cfg["rt_thread"])
    assert cfg["overrun_budget"] == (10 if cfg["rt_thread"] else -1)
