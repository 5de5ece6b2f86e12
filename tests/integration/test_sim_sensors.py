"""The simulator's sensor model and friction options (for identification
logs): encoder quantization, Gaussian noise on the sensed q, qd and torque,
friction overrides. The test plays the firmware in lockstep over LCM and
compares ARM_STATE (sensed) with ARM_TRUTH (exact) and with independent
computations: the quantization grid, the requested noise std, and the energy
balance of the friction-damped arm computed from the robot file by hand."""
import math
import select
import struct
import subprocess
import time

import numpy as np
import pytest

import lcmnet
import scenario
from rcs import arm_command_t, arm_state_t, param_set_t, tendon_command_t

ROBOTS = scenario.ROOT / "host/robots"
ARM2 = str(ROBOTS / "arm2.robot")
PUMA = str(ROBOTS / "puma560.robot")
XJOINT = str(ROBOTS / "xjoint2.robot")
STEP_16384 = 2 * math.pi / 16384


def arm_command(seq, tau):
    c = arm_command_t()
    c.seq = c.state_seq = seq
    c.t_us = seq * 1000
    c.num_joints = len(tau)
    c.mode = arm_command_t.MODE_TORQUE
    c.tau_nm = list(tau) + [0.0] * (7 - len(tau))
    return "ARM_COMMAND", c.encode()


def tendon_command(seq, f):
    c = tendon_command_t()
    c.seq = c.state_seq = seq
    c.t_us = seq * 1000
    c.num_tendons = 2
    c.mode = tendon_command_t.MODE_TENSION
    c.tension_n = list(f) + [0.0] * 2
    return "TENDON_COMMAND", c.encode()


def receive_some(peer, timeout_s):
    """What arrived, returning as soon as anything did (lcmnet.Peer.receive
    waits out its whole timeout: 1 ms per lockstep period would be 20x slower)."""
    out = []
    if not select.select([peer.rx], [], [], timeout_s)[0]:
        return out
    while True:
        try:
            pkt = peer.rx.recv(65536)
        except BlockingIOError:
            return out
        if len(pkt) < 9 or struct.unpack(">I", pkt[:4])[0] != lcmnet.MAGIC_SHORT:
            continue
        end = pkt.index(b"\0", 8)
        out.append((pkt[8:end].decode(), pkt[end + 1:]))


def drive(build, robot, args, steps, answer):
    """Runs rcs-sim for `steps` periods, answering state k with answer(k).
    Returns (sensed states by seq, true states by seq, the PLANT_CONFIG dict)."""
    url = scenario.lcm_url()
    peer = lcmnet.Peer(url)
    sim = subprocess.Popen([str(build / "bin/rcs-sim"), "--robot", robot, "--clock", "lockstep",
                            "--duration", str(steps / 1000), "--lcm-url", url, "--wait-ready", "5", "--quiet"] +
                           list(args), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    hello = param_set_t()
    hello.source, hello.robot, hello.kind = "firmware", "test", "test"
    sensed, truth, config = {}, {}, {}

    def handle(ch, data):
        nonlocal config
        if ch == "PLANT_CONFIG":
            m = param_set_t.decode(data)
            config = dict(zip(m.names, m.values))
        elif ch == "ARM_TRUTH":
            s = arm_state_t.decode(data)
            truth[s.seq] = s
        elif ch == "ARM_STATE":
            s = arm_state_t.decode(data)
            if s.seq not in sensed:
                sensed[s.seq] = s
                if s.seq < steps:
                    peer.publish(*answer(s.seq))

    t_end = time.monotonic() + 60
    try:
        while sim.poll() is None and time.monotonic() < t_end:
            if not sensed:
                peer.publish("CTRL_CONFIG", hello.encode())
            for ch, data in receive_some(peer, 0.02):
                handle(ch, data)
        _, err = sim.communicate(timeout=10)
        for ch, data in peer.receive(0.1):    # the last state goes out just before the exit
            handle(ch, data)
    finally:
        if sim.poll() is None:
            sim.kill()
        peer.close()
    assert sim.returncode == 0, err
    assert len(sensed) == steps + 1 and all(k in truth for k in sensed), (len(sensed), len(truth))
    return sensed, truth, config


def arrays(states, field, n):
    return np.array([list(getattr(states[k], field))[:n] for k in sorted(states)])


def test_encoder_quantizes_the_sensed_q_and_leaves_the_truth_exact(build):
    tau = (0.8, 0.2)     # the arm swings through many counts
    sensed, truth, cfg = drive(build, ARM2, ["--encoder-counts", "16384"], 400, lambda k: arm_command(k, tau))
    qs, qt = arrays(sensed, "q_rad", 2), arrays(truth, "q_rad", 2)
    counts = qs / STEP_16384
    assert np.max(np.abs(counts - np.round(counts)) * STEP_16384) <= 1e-12
    assert np.max(np.abs(qs - qt)) <= STEP_16384 / 2 + 1e-12
    assert len(np.unique(np.round(counts[:, 0]))) > 50          # it moved over many steps
    assert np.max(np.abs(qt / STEP_16384 - np.round(qt / STEP_16384))) > 0.4   # truth is not on the grid
    # qd and the torque are not quantized; without noise they are exact
    assert np.array_equal(arrays(sensed, "qd_rad_s", 2), arrays(truth, "qd_rad_s", 2))
    assert np.array_equal(arrays(sensed, "tau_applied_nm", 2), arrays(truth, "tau_applied_nm", 2))
    assert cfg["encoder_counts"] == 16384 and cfg["encoder_step_rad"] == pytest.approx(STEP_16384, rel=1e-15)
    assert cfg["q_noise_rad"] == 0 and cfg["tau_noise_nm_1"] == 0


def test_noise_has_the_requested_std_on_the_state_only(build):
    S_q, S_qd, S_tau = 2e-4, 5e-3, (0.05, 0.02)
    tau = (0.3, 0.1)
    args = ["--q-noise-rad", repr(S_q), "--qd-noise-rad-s", repr(S_qd), "--tau-noise-nm", "0.05,0.02", "--seed", "7"]
    sensed, truth, cfg = drive(build, ARM2, args, 2500, lambda k: arm_command(k, tau))
    n_samples = len(sensed) - 1          # state 0 has no applied torque yet
    assert n_samples >= 2000
    dq = arrays(sensed, "q_rad", 2) - arrays(truth, "q_rad", 2)
    dqd = arrays(sensed, "qd_rad_s", 2) - arrays(truth, "qd_rad_s", 2)
    tau_t = arrays(truth, "tau_applied_nm", 2)[1:]
    dtau = arrays(sensed, "tau_applied_nm", 2)[1:] - tau_t
    # ARM_TRUTH's torque is the command, exactly
    assert np.array_equal(tau_t, np.tile(tau, (n_samples, 1)))
    # the sample std of N normal draws has a relative spread of 1/sqrt(2N) = 1.4%: 5% is > 3 sigma
    for d, s in ((dq, (S_q, S_q)), (dqd, (S_qd, S_qd)), (dtau, S_tau)):
        for j in range(2):
            assert np.std(d[:, j]) == pytest.approx(s[j], rel=0.05), (j, s)
            assert abs(np.mean(d[:, j])) < 4 * s[j] / math.sqrt(len(d))
    # white and independent: no lag-1 or cross-joint correlation beyond chance (4 / sqrt(N))
    lim = 4 / math.sqrt(n_samples)
    for d in (dq, dqd, dtau):
        assert abs(np.corrcoef(d[:-1, 0], d[1:, 0])[0, 1]) < lim
        assert abs(np.corrcoef(d[:, 0], d[:, 1])[0, 1]) < lim
    assert (cfg["q_noise_rad"], cfg["qd_noise_rad_s"], cfg["noise_seed"]) == (S_q, S_qd, 7)
    assert (cfg["tau_noise_nm_1"], cfg["tau_noise_nm_2"]) == S_tau


def test_a_seed_reproduces_its_run_and_another_seed_differs(build):
    def run(seed):
        s, _, _ = drive(build, ARM2, ["--tau-noise-nm", "0.1", "--q-noise-rad", "1e-3", "--seed", seed], 50,
                        lambda k: arm_command(k, (0.2, 0.0)))
        return arrays(s, "q_rad", 2), arrays(s, "tau_applied_nm", 2)
    a, b, c = run("3"), run("3"), run("4")
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])


def arm2_file():
    d = {}
    for line in open(ARM2):
        line = line.split("#", 1)[0]
        if "=" in line:
            k, v = (s.strip() for s in line.split("=", 1))
            d[k] = [float(x) for x in v.strip("[]").split(",")] if v.startswith("[") else v
    return d


def arm2_energy(p, q, qd):
    """T + V of the 2-link arm from its link geometry (an independent derivation,
    not the host library's H(q)): point COMs plus rotational inertia, no payload."""
    l1 = p["link_length_m"][0]
    lg1, lg2 = p["com_distance_m"]
    m1, m2 = p["mass_kg"]
    J1, J2 = p["inertia_com_kgm2"]
    g = float(p["gravity_m_s2"])
    q1, q12 = q[:, 0], q[:, 0] + q[:, 1]
    w1, w12 = qd[:, 0], qd[:, 0] + qd[:, 1]
    v1 = np.stack([-lg1 * np.sin(q1) * w1, lg1 * np.cos(q1) * w1], 1)
    v2 = np.stack([-l1 * np.sin(q1) * w1 - lg2 * np.sin(q12) * w12, l1 * np.cos(q1) * w1 + lg2 * np.cos(q12) * w12], 1)
    T = 0.5 * m1 * (v1 ** 2).sum(1) + 0.5 * J1 * w1 ** 2 + 0.5 * m2 * (v2 ** 2).sum(1) + 0.5 * J2 * w12 ** 2
    V = g * (m1 * lg1 * np.sin(q1) + m2 * (l1 * np.sin(q1) + lg2 * np.sin(q12)))
    return T + V


def test_arm2_friction_dissipates_the_energy_it_should(build):
    """Unpowered fall from rest: E(0) - E(t) = int qd . tau_f(qd) dt with
    tau_f = viscous qd + coulomb tanh(qd / vel_scale) (the robot file's law),
    evaluated on ARM_TRUTH by the trapezoid rule."""
    p = arm2_file()
    visc, coul = (0.02, 0.01), (0.03, 0.015)
    vs = float(p["coulomb_vel_scale_rad_s"])
    args = ["--q0", "0.3,0.5", "--viscous", "0.02,0.01", "--coulomb", "0.03,0.015", "--substeps", "20"]
    _, truth, cfg = drive(build, ARM2, args, 1500, lambda k: arm_command(k, (0.0, 0.0)))
    q, qd = arrays(truth, "q_rad", 2), arrays(truth, "qd_rad_s", 2)
    E = arm2_energy(p, q, qd)
    power = sum(qd[:, j] * (visc[j] * qd[:, j] + coul[j] * np.tanh(qd[:, j] / vs)) for j in range(2))
    lost = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * 1e-3)])
    assert lost[-1] > 0.05                           # friction matters in this run (J)
    assert np.max(np.abs((E[0] - E) - lost)) < 0.005 * lost[-1]
    assert (cfg["viscous_nm_s_rad_1"], cfg["viscous_nm_s_rad_2"], cfg["coulomb_nm_1"], cfg["coulomb_nm_2"]) == \
        visc + coul
    # the same fall without friction conserves the energy to the integrator's accuracy
    _, truth0, cfg0 = drive(build, ARM2, ["--q0", "0.3,0.5", "--substeps", "20"], 1500,
                            lambda k: arm_command(k, (0.0, 0.0)))
    E0 = arm2_energy(p, arrays(truth0, "q_rad", 2), arrays(truth0, "qd_rad_s", 2))
    assert np.max(np.abs(E0 - E0[0])) < 1e-3 * lost[-1]
    assert cfg0["viscous_nm_s_rad_1"] == 0 and cfg0["coulomb_nm_1"] == 0


def test_tendon_overrides_and_angle_noise(build):
    f = (20.0, 10.0)
    stiff = ["--spring-stiffness", "1200", "--pivot-viscous", "0.05"]
    noisy = ["--q-noise-rad", "1e-3", "--tau-noise-nm", "1e-3"]
    s_file, t_file, c_file = drive(build, XJOINT, [], 600, lambda k: tendon_command(k, f))
    s_same, _, _ = drive(build, XJOINT, ["--spring-stiffness", "600", "--pivot-viscous", "0.02"], 600,
                         lambda k: tendon_command(k, f))
    s_stiff, t_stiff, c_stiff = drive(build, XJOINT, stiff + noisy, 600, lambda k: tendon_command(k, f))
    assert (c_file["spring_stiffness_n_m"], c_file["pivot_viscous_nm_s_rad"]) == (600, 0.02)
    assert (c_stiff["spring_stiffness_n_m"], c_stiff["pivot_viscous_nm_s_rad"]) == (1200, 0.05)
    # the file's values given explicitly change nothing
    assert np.array_equal(arrays(s_file, "q_rad", 2), arrays(s_same, "q_rad", 2))
    # a stiffer spring deflects less under the same tensions
    assert abs(t_stiff[600].q_rad[0]) < 0.8 * abs(t_file[600].q_rad[0])
    dq = arrays(s_stiff, "q_rad", 2) - arrays(t_stiff, "q_rad", 2)
    assert np.std(dq) == pytest.approx(1e-3, rel=0.1)


@pytest.mark.parametrize("robot,args,words", [
    (ARM2, ["--encoder-counts", "1"], "--encoder-counts"),
    (ARM2, ["--encoder-counts", "2.5"], "--encoder-counts"),
    (ARM2, ["--encoder-counts", "many"], "--encoder-counts"),
    (ARM2, ["--q-noise-rad", "-1e-3"], "--q-noise-rad"),
    (ARM2, ["--q-noise-rad", "nan"], "--q-noise-rad"),
    (ARM2, ["--qd-noise-rad-s", "inf"], "--qd-noise-rad-s"),
    (ARM2, ["--tau-noise-nm", "0.1,0.2,0.3"], "--tau-noise-nm"),
    (ARM2, ["--tau-noise-nm", "0.1,-0.2"], "--tau-noise-nm"),
    (ARM2, ["--tau-noise-nm", "0.1,"], "--tau-noise-nm"),
    (PUMA, ["--start-pose", "qz", "--tau-noise-nm", "0.1,0.2"], "--tau-noise-nm"),
    (ARM2, ["--seed", "-1"], "--seed"),
    (ARM2, ["--seed", "0x10"], "--seed"),
    (ARM2, ["--viscous", "-0.1,0"], "--viscous"),
    (ARM2, ["--viscous", "0.1,0.1,0.1"], "--viscous"),
    (ARM2, ["--coulomb", "nan,0"], "--coulomb"),
    (PUMA, ["--start-pose", "qz", "--viscous", "0.1"], "--viscous"),
    (XJOINT, ["--coulomb", "0.1"], "--coulomb"),
    (ARM2, ["--spring-stiffness", "100"], "--spring-stiffness"),
    (XJOINT, ["--spring-stiffness", "0"], "--spring-stiffness"),
    (XJOINT, ["--pivot-viscous", "-0.01"], "--pivot-viscous"),
    (PUMA, ["--start-pose", "qz", "--pivot-viscous", "0.01"], "--pivot-viscous"),
    (ARM2, ["--encoder-counts"], "--encoder-counts"),
])
def test_bad_sensor_and_friction_values_are_refused(build, robot, args, words):
    r = subprocess.run([str(build / "bin/rcs-sim"), "--robot", robot, "--wait-ready", "0"] + args,
                       capture_output=True, text=True, timeout=20)
    assert r.returncode == 2, (args, r.returncode, r.stderr)
    assert words in r.stderr and "rcs-sim:" in r.stderr, r.stderr


def test_help_lists_the_sensor_options(build):
    out = subprocess.run([str(build / "bin/rcs-sim"), "--help"], capture_output=True, text=True).stdout
    for opt in ("--encoder-counts", "--q-noise-rad", "--qd-noise-rad-s", "--tau-noise-nm", "--seed", "--viscous",
                "--coulomb", "--spring-stiffness", "--pivot-viscous", "per joint revolution"):
        assert opt in out, opt
