"""Excitation playback for identification: rcs-fw --trajectory
fourier --excitation FILE over LCM in lockstep against rcs-sim with the
identification sensors and friction on. Checks the setpoint against the series
evaluated here in Python (independent of the firmware's recurrence), the
closed-loop tracking error of the arm, the tendon robot's open-loop tensions
with their clipping count, and that bad excitation files are refused."""
import math
import subprocess

import numpy as np
import pytest

import lcmlog
import scenario
from conftest import heap_probe_env, read_heap_probe
from rcs import arm_setpoint_t, arm_state_t, controller_status_t, param_set_t, tendon_command_t

ROBOTS = scenario.ROOT / "host/robots"
ARM2_EXC = ROBOTS / "arm2_excitation.exc"
ARM2_IDENT_SIM = ["--viscous", "0.005,0.003", "--coulomb", "0.02,0.01", "--encoder-counts", "16384",
                  "--tau-noise-nm", "0.01"]
# Measured on this excitation with the sensors above: 4.5e-5 and 3.5e-4 rad
# (joint 2 about one encoder step, 3.8e-4 rad). The bound leaves a 4x margin.
ARM2_MAX_TRACKING_ERROR_RAD = 1.5e-3


def read_log(path):
    out = {"truth": {}, "sp": {}, "tendon": {}, "status": None, "ctrl_config": {}, "plant_config": {}}
    for ev in lcmlog.LogReader(path):
        if ev.channel == "ARM_TRUTH":
            m = arm_state_t.decode(ev.data)
            out["truth"][m.seq] = m
        elif ev.channel == "ARM_SETPOINT":
            m = arm_setpoint_t.decode(ev.data)
            out["sp"][m.state_seq] = m
        elif ev.channel == "TENDON_COMMAND":
            m = tendon_command_t.decode(ev.data)
            out["tendon"][m.state_seq] = m
        elif ev.channel == "CTRL_STATUS":
            out["status"] = controller_status_t.decode(ev.data)
        elif ev.channel in ("CTRL_CONFIG", "PLANT_CONFIG"):
            m = param_set_t.decode(ev.data)
            out["ctrl_config" if ev.channel == "CTRL_CONFIG" else "plant_config"] = dict(zip(m.names, m.values))
    return out


@pytest.fixture(scope="module")
def arm2_run(build, tmp_path_factory):
    log = tmp_path_factory.mktemp("exc") / "arm2_exc.lcmlog"
    res = scenario.run_excitation(log, ARM2_EXC, build=build, sim_extra=ARM2_IDENT_SIM)
    assert res["sim_rc"] == 0, res["sim_stderr"]
    assert res["fw_rc"] == 0, res["fw_stderr"]
    return res, read_log(log)


def test_arm2_excitation_is_tracked_without_fault(arm2_run):
    res, log = arm2_run
    st = log["status"]
    assert st.state_name == "running" and st.fault_reason == "", st.fault_reason
    assert st.torque_clamps == 0
    assert res["duration_s"] == pytest.approx(10.0)
    assert st.commands_sent == 10001          # the whole period, every state answered
    common = sorted(set(log["sp"]) & set(log["truth"]))
    assert len(common) >= 9000                 # lcm-logger may drop a few under load
    e = np.array([[log["sp"][k].q_rad[j] - log["truth"][k].q_rad[j] for j in range(2)] for k in common])
    emax = np.max(np.abs(e), axis=0)
    print(f"arm2 excitation max tracking error: {emax[0]:.3g}, {emax[1]:.3g} rad")
    assert np.all(emax < ARM2_MAX_TRACKING_ERROR_RAD), emax


def test_arm2_setpoint_is_the_series_and_the_run_starts_at_rest_at_q0(arm2_run):
    res, log = arm2_run
    exc = scenario.read_excitation(ARM2_EXC)
    worst = [0.0, 0.0, 0.0]
    for k, sp in log["sp"].items():
        q, qd, qdd = scenario.excitation_eval(exc, sp.t_us * 1e-6)
        for j in range(2):
            worst = [max(worst[0], abs(sp.q_rad[j] - q[j])), max(worst[1], abs(sp.qd_rad_s[j] - qd[j])),
                     max(worst[2], abs(sp.qdd_rad_s2[j] - qdd[j]))]
    assert max(worst) < 1e-9, worst
    q_start = scenario.excitation_start(ARM2_EXC)
    t0 = log["truth"][0]
    assert list(t0.q_rad[:2]) == pytest.approx(q_start, abs=1e-15) and list(t0.qd_rad_s[:2]) == [0.0, 0.0]
    # both configurations say how the log was made
    cc, pc = log["ctrl_config"], log["plant_config"]
    assert (cc["traj_fourier"], cc["exc_harmonics"], cc["exc_cycles"]) == (1, 5, 1)
    assert cc["exc_base_frequency_hz"] == pytest.approx(0.1)
    assert [cc["exc_start_1"], cc["exc_start_2"]] == pytest.approx(q_start, abs=1e-12)
    assert (pc["encoder_counts"], pc["tau_noise_nm_1"], pc["viscous_nm_s_rad_1"], pc["coulomb_nm_2"]) == \
        (16384, 0.01, 0.005, 0.01)


def test_tendon_tension_excitation_is_played_open_loop_and_clipped(build, tmp_path):
    exc_path = ROBOTS / "xjoint2_excitation.exc"
    exc = scenario.read_excitation(exc_path)
    f_max = 26.0     # below the series' peaks (29 N, 26 N): some ticks clip
    res = scenario.run_excitation(tmp_path / "tendon.lcmlog", exc_path, robot="host/robots/xjoint2.robot",
                                  build=build, duration_s=2.0, fw_extra=["--f-max", str(f_max)],
                                  sim_extra=["--q-noise-rad", "1e-4"])
    assert res["sim_rc"] == 0, res["sim_stderr"]
    assert res["fw_rc"] == 0, res["fw_stderr"]
    log = read_log(res["log"])
    assert log["status"].state_name == "running"
    clipped_here = 0
    for k, c in log["tendon"].items():
        f, _, _ = scenario.excitation_eval(exc, c.t_us * 1e-6)
        want = [min(max(x, 10.0), f_max) for x in f]
        assert list(c.tension_n[:2]) == pytest.approx(want, abs=1e-9), k
        clipped_here += any(x != w for x, w in zip(f, want))
    assert clipped_here > 0
    # every clipped tick is counted (the logger may have dropped a few commands)
    n_ticks = log["status"].ticks
    assert clipped_here <= log["status"].tension_saturations <= clipped_here + (n_ticks - len(log["tendon"]))


def test_puma_excitation_runs_without_fault(build, tmp_path):
    res = scenario.run_excitation(tmp_path / "puma.lcmlog", ROBOTS / "puma560_excitation.exc",
                                  robot="host/robots/puma560.robot", build=build, duration_s=3.0,
                                  sim_extra=["--friction", "toolbox", "--tau-noise-nm", "0.5"])
    assert res["sim_rc"] == 0 and res["fw_rc"] == 0, (res["sim_stderr"], res["fw_stderr"])
    log = read_log(res["log"])
    assert log["status"].state_name == "running" and log["status"].torque_clamps == 0
    common = sorted(set(log["sp"]) & set(log["truth"]))
    emax = max(abs(log["sp"][k].q_rad[j] - log["truth"][k].q_rad[j]) for k in common for j in range(6))
    assert emax < 5e-3, emax      # measured ~4e-4 rad with smc_pi_sat


def test_tendon_excitation_playback_makes_no_heap_call(build, tmp_path):
    """The tension series runs in the core's open-loop branch every tick: still allocation-free."""
    out = tmp_path / "probe.txt"
    res = scenario.run_excitation(tmp_path / "heap.lcmlog", ROBOTS / "xjoint2_excitation.exc",
                                  robot="host/robots/xjoint2.robot", build=build, duration_s=2.0,
                                  fw_env=heap_probe_env(build, out))
    assert res["fw_rc"] == 0 and res["sim_rc"] == 0, res["fw_stderr"] + res["sim_stderr"]
    r = read_heap_probe(out)
    assert r["ticks"] >= 1500 and r["calls"] == 0, r     # counted after the 200 warm-up ticks


GOOD = """kind = joint
robot = arm2
num_joints = 2
harmonics = 2
base_frequency_hz = 0.1
q0 = [0, 0.5]
fourier_a = [0.2, -0.2, 0.1, -0.1]
fourier_b = [0.2, -0.1, 0.1, -0.05]
"""


def fw(build, *args):
    return subprocess.run([str(build / "bin/rcs-fw"), "--robot", str(ROBOTS / "arm2.robot"), "--wait-state", "0.1",
                           "--quiet"] + list(args), capture_output=True, text=True, timeout=20)


@pytest.mark.parametrize("edit,words", [
    (("robot = arm2", "robot = puma560"), "not arm2"),
    (("num_joints = 2", "num_joints = 3"), "num_joints"),
    (("harmonics = 2", "harmonics = 17"), "harmonics"),
    (("harmonics = 2", "harmonics = 1.5"), "harmonics"),
    (("fourier_a = [0.2, -0.2, 0.1, -0.1]", "fourier_a = [0.2, -0.2, 0.1]"), "fourier_a"),
    (("fourier_a = [0.2, -0.2, 0.1, -0.1]", "fourier_a = [0.2, nan, 0.1, -0.1]"), "fourier_a"),
    (("q0 = [0, 0.5]", "q0 = [0, inf]"), "q0"),
    (("base_frequency_hz = 0.1", "base_frequency_hz = 0"), "base_frequency_hz"),
    (("q0 = [0, 0.5]", "q0 = [0, 3.0]"), "outside"),                          # q reaches past q_max
    (("fourier_a = [0.2, -0.2, 0.1, -0.1]", "fourier_a = [0.2, -0.1, 0.1, -0.1]"), "rest"),   # qd(0) != 0
    (("fourier_b = [0.2, -0.1, 0.1, -0.05]", "fourier_b = [0.2, -0.2, 0.1, -0.05]"), "rest"),  # qdd(0) != 0
    ((("fourier_a = [0.2, -0.2, 0.1, -0.1]", "fourier_a = [30, -30, 0.1, -0.1]"),       # fast, small
      ("base_frequency_hz = 0.1", "base_frequency_hz = 5")), "qd_max"),
    (("kind = joint", "kind = tension"), "tension"),
    (("kind = joint", "kind = torque"), "kind"),
    (("q0 = [0, 0.5]", "q0 = [0, 0.5]\nperiod_s = 10"), "unknown key"),
])
def test_bad_excitation_files_are_refused(build, tmp_path, edit, words):
    path = tmp_path / "bad.exc"
    text = GOOD
    for old, new in (edit if isinstance(edit[0], tuple) else (edit,)):
        assert old in text
        text = text.replace(old, new)
    path.write_text(text)
    r = fw(build, "--trajectory", "fourier", "--excitation", str(path))
    assert r.returncode == 2, (edit, r.returncode, r.stderr)
    assert words in r.stderr and "rcs-fw:" in r.stderr, r.stderr


def test_the_good_file_of_the_refusal_test_is_accepted(build, tmp_path):
    # the same run that refuses the edited files gets past the file here (then
    # finds no plant: exit 3 after --wait-state)
    path = tmp_path / "good.exc"
    path.write_text(GOOD)
    r = fw(build, "--trajectory", "fourier", "--excitation", str(path))
    assert r.returncode == 3, r.stderr


@pytest.mark.parametrize("args,words", [
    (["--trajectory", "fourier"], "--excitation"),
    (["--excitation", str(ARM2_EXC)], "--trajectory fourier"),
    (["--trajectory", "fourier", "--excitation", str(ARM2_EXC), "--cycles", "0"], "cycles"),
    (["--trajectory", "fourier", "--excitation", str(ARM2_EXC), "--cycles", "1.5"], "cycles"),
    (["--trajectory", "sine"], "trajectory"),
    (["--trajectory", "fourier", "--excitation", str(ROBOTS / "missing.exc")], "missing.exc"),
])
def test_bad_excitation_options_are_refused(build, args, words):
    r = fw(build, *args)
    assert r.returncode == 2, (args, r.stderr)
    assert words in r.stderr, r.stderr


def test_tension_excitation_needs_the_open_loop_mode(build):
    r = subprocess.run([str(build / "bin/rcs-fw"), "--robot", str(ROBOTS / "xjoint2.robot"), "--controller",
                        "tendon_ctc", "--from-q", "0", "--to-q", "0", "--trajectory", "fourier", "--excitation",
                        str(ROBOTS / "xjoint2_excitation.exc"), "--quiet"], capture_output=True, text=True, timeout=20)
    assert r.returncode == 2 and "tendon_open_loop" in r.stderr, r.stderr
