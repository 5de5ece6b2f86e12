"""End to end: the firmware plays the excitations of
identification/excitations/ (rcs-fw --trajectory fourier) against rcs-sim with
friction, quantization and noise, lcm-logger records, rcs-ident identifies;
the identified robot file is then run by rcs-sim and rcs-fw (the format both
load). Truth: the simulator's options (host/tools/scenario.py ARM2_IDENT_SIM,
the payload of the paper's scenario, the tendon robot's robot file)."""
import json
import subprocess

import pytest

import scenario

ROOT = scenario.ROOT


@pytest.fixture(scope="module")
def ident(build):
    exe = build / "bin" / "rcs-ident"
    if not exe.exists():
        pytest.fail(f"{exe} is missing: run `make all` first")
    return exe


def identify(ident, robot, log, out, *extra):
    cmd = [str(ident), "identify", "--robot", str(ROOT / robot), "--log", str(log), "--quiet",
           "--report", str(out), "--out-robot", str(out) + ".robot", *extra]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    rep = json.loads((out.parent / (out.name + ".json")).read_text())
    return {q["name"]: q for q in rep["parameters"]}, rep


def test_arm2_payload_and_friction_through_the_simulator(build, ident, tmp_path):
    log = tmp_path / "arm2.lcmlog"
    sim = scenario.ARM2_IDENT_SIM + scenario.ARM2_PAYLOAD_SIM + ["--seed", "1"]
    r = scenario.run_excitation(log, "identification/excitations/arm2.exc", robot="host/robots/arm2.robot",
                                cycles=2, build=str(build), sim_extra=sim)
    assert r["fw_rc"] == 0 and r["sim_rc"] == 0, r["fw_stderr"] + r["sim_stderr"]
    par, rep = identify(ident, "host/robots/arm2.robot", log, tmp_path / "arm2", "--mode", "payload")
    truth = {"m_t": 0.147, "J_t": 0.0005, "fv1": 0.005, "fv2": 0.003, "fc1": 0.02, "fc2": 0.01}
    for name, t in truth.items():
        assert abs(par[name]["estimate"] - t) < 0.06 * t, (name, par[name])
    # The identified file drives the simulator and the firmware (a short cubic move).
    robot = tmp_path / "arm2.robot"
    res = scenario.run(tmp_path / "check.lcmlog", ["--controller", "smc_sat", "--gain", "500", "--from-xy", "0,0.3",
                                                   "--to-xy", "0.3554,0", "--tf", "0.5"],
                       ["--start-xy", "0,0.3"], build=str(build), duration_s=0.6, robot=str(robot))
    assert res["fw_rc"] == 0 and res["sim_rc"] == 0, res["fw_stderr"] + res["sim_stderr"]


def test_tendon_stiffness_and_friction_through_the_simulator(build, ident, tmp_path):
    log = tmp_path / "xjoint2.lcmlog"
    r = scenario.run_excitation(log, "identification/excitations/xjoint2.exc", robot="host/robots/xjoint2.robot",
                                cycles=2, build=str(build), sim_extra=scenario.TENDON_IDENT_SIM + ["--seed", "1"])
    assert r["fw_rc"] == 0 and r["sim_rc"] == 0, r["fw_stderr"] + r["sim_stderr"]
    par, _ = identify(ident, "host/robots/xjoint2.robot", log, tmp_path / "x")
    assert abs(par["k"]["estimate"] - 600) < 0.02 * 600, par["k"]
    assert abs(par["fv"]["estimate"] - 0.02) < 0.02 * 0.02, par["fv"]


def test_identified_payload_in_the_nominal_model_lowers_the_smc_tracking_error(build, ident, tmp_path):
    """The loop closed. Identify the payload from an
    excitation run of the plant that carries the paper's payload, then run the
    paper's Section 4 scenario (same plant, payload and disturbance) twice with
    the same gain: the firmware's nominal model from arm2.robot (no payload)
    and from the identified file (payload included)."""
    import analyze_run
    log = tmp_path / "exc.lcmlog"
    r = scenario.run_excitation(log, "identification/excitations/arm2.exc", robot="host/robots/arm2.robot",
                                cycles=2, build=str(build),
                                sim_extra=scenario.ARM2_IDENT_SIM + scenario.ARM2_PAYLOAD_SIM + ["--seed", "3"])
    assert r["fw_rc"] == 0 and r["sim_rc"] == 0, r["fw_stderr"] + r["sim_stderr"]
    par, _ = identify(ident, "host/robots/arm2.robot", log, tmp_path / "id", "--mode", "payload")
    assert abs(par["m_t"]["estimate"] - 0.147) < 0.03 * 0.147, par["m_t"]
    identified = tmp_path / "id.robot"
    figures = {}
    for name, robot in (("nominal", ROOT / "host/robots/arm2.robot"), ("identified", identified)):
        # the simulator runs the true robot (arm2.robot + the paper's payload
        # options); only the firmware's --robot differs (the last one wins)
        res = scenario.run_scenario(tmp_path / f"{name}.lcmlog", "arm2_pi_sat", str(build), fw_extra=["--robot", str(robot)],
                                    overrides=["firmware.gain=500"], duration_s=4.0)
        assert res["fw_rc"] == 0 and res["sim_rc"] == 0, res["fw_stderr"] + res["sim_stderr"]
        a = analyze_run.analyze_log(res["log"])
        assert a["final_state"] == "running", a["fault_reason"]
        figures[name] = a["rms_e"]
    (build / "ident_closed_loop.json").write_text(json.dumps(figures, indent=1))
    # measured: rms e (3.8e-5, 5.4e-4) rad -> (7.0e-6, 7.3e-6) rad
    for j in range(2):
        assert figures["identified"][j] < 0.5 * figures["nominal"][j], figures
