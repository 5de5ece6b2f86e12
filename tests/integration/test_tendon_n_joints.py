"""The tendon paper's Section 6 in simulation: the X-joint robot with n = 3..6
joints (host/robots/xjointN.robot, which extend xjoint2.robot) over LCM in
lockstep, firmware and simulator as separate processes, each taking n from the
robot file. Computed torque control (eqs. 6-9) of tendon_ctc_alpha2's 20 deg
move, for each n:
- alpha_n and gamma track: bounded error, no fault, tensions in [f_min, f_max];
- alpha_1 diverges: the firmware faults (tensions pinned, or the error bound).
The error bound is 10 deg here, five times the worst tracking error: at the
scenario's 30 deg the n = 4 alpha_1 loop sits at about 22 deg of error with the
tension saturation on and off (3,343 of the 4,000 ticks of a 4 s run, never 50
in a row) and does not fault in 10 s (docs/tendon.md).
The verdict is cross-checked against the linearization of the host's model
(`rcs-tendon zeros`, eqs. 10-11), written apart from the firmware's model: the
output whose zeros have a positive real part is the one that diverges."""
import json
import subprocess
from concurrent.futures import ThreadPoolExecutor

import pytest

import analyze_run
import scenario

F_MIN, F_MAX = 10.0, 60.0
NS = (3, 4, 5, 6)
# Past the move (tf = 1 s) long enough to see it settle and, for alpha_1, the
# fault (measured: 0.07 s for n = 6 to 1.1 s for n = 3).
DURATION_S = 1.5
# Tracking bound: the worst n = 2 figure is 1.7 deg (test_tendon_closed_loop);
# alpha_6 reaches 2.0 deg mid-move (its zero dynamics, -0.05 +- 2.3i 1/s, barely damped).
MAX_E_DEG = 2.5
# Every run: 2 RK4 sub-steps (docs/integrator.md: 6e-7 rad against a 5 us
# reference for this robot, far below these bounds) and the 10 deg error bound.
SETS = ["plant.substeps=2", "firmware.e_max_deg=10"]


def zeros(build, n):
    """{output name: its row} of `rcs-tendon zeros` for xjointN.robot."""
    robot = scenario.ROOT / "host" / "robots" / f"xjoint{n}.robot"
    p = subprocess.run([str(build / "bin" / "rcs-tendon"), "zeros", "--robot", str(robot), "--json"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    rows = [r for r in json.loads(p.stdout)["rows"] if r["n"] == n]
    assert len(rows) == 1, rows
    return {o["output"]: o for o in rows[0]["outputs"]}


def right_half_plane(row):
    return [z for z in row["zeros_fL"] + row["zeros_fR"] if z[0] > 0]


@pytest.fixture(scope="module")
def runs(build, tmp_path_factory):
    d = tmp_path_factory.mktemp("tendon_n")
    cases = [(n, output) for n in NS for output in (f"alpha{n}", "gamma", "alpha1")]

    def one(case):
        n, output = case
        res = scenario.run_scenario(d / f"{n}_{output}.lcmlog", "tendon_ctc_alpha2", build,
                                    overrides=[f"robot=xjoint{n}", f"firmware.output={output}", *SETS],
                                    duration_s=DURATION_S)
        assert res["sim_rc"] == 0, res["sim_stderr"]
        assert res["fw_rc"] in (0, 3), res["fw_stderr"]
        r = analyze_run.analyze_tendon_log(res["log"])
        r["fw_rc"] = res["fw_rc"]
        return r

    with ThreadPoolExecutor(max_workers=2) as pool:   # two lockstep pairs at a time, each on its own LCM port
        return dict(zip(cases, pool.map(one, cases)))


@pytest.mark.parametrize("n", NS)
def test_zeros_say_alpha1_is_non_minimum_phase_and_alpha_n_gamma_are_not(build, n):
    z = zeros(build, n)
    assert right_half_plane(z["alpha_1"]) and z["alpha_1"]["computed_torque"] == "unstable"
    for name in (f"alpha_{n}", "gamma"):
        assert not right_half_plane(z[name]), (name, right_half_plane(z[name]))
        assert z[name]["computed_torque"] == "stable"


@pytest.mark.parametrize("n", NS)
@pytest.mark.parametrize("output", ["alpha_n", "gamma"])
def test_minimum_phase_outputs_track_with_tensions_inside_the_limits(runs, build, n, output):
    r = runs[n, f"alpha{n}" if output == "alpha_n" else output]
    assert r["num_joints"] == n and r["robot"] == f"xjoint{n}"
    assert r["output"] == (f"alpha_{n}" if output == "alpha_n" else "gamma")
    assert r["outcome"] == "tracking" and r["fw_rc"] == 0, r["outcome"]
    assert r["max_abs_e_deg"] < MAX_E_DEG, r["max_abs_e_deg"]
    assert F_MIN - 1e-9 <= r["min_tension_n"] and r["max_tension_n"] <= F_MAX + 1e-9
    assert r["t_first_pin_s"] is None, "no tension should pin at a limit"
    assert r["controller_status"]["tension_saturations"] == 0
    assert not right_half_plane(zeros(build, n)[r["output"]])


@pytest.mark.parametrize("n", NS)
def test_alpha1_diverges_to_a_fault(runs, build, n):
    r = runs[n, "alpha1"]
    assert r["num_joints"] == n and r["output"] == "alpha_1"
    assert r["outcome"] in ("fault:tension_limit", "fault:output_error"), r["outcome"]
    assert r["fw_rc"] == 3 and r["controller_status"]["state_name"] == "fault"
    assert r["t_first_pin_s"] is not None and r["t_fault_s"] is not None
    assert r["t_first_pin_s"] <= r["t_fault_s"]
    assert right_half_plane(zeros(build, n)["alpha_1"])


@pytest.mark.parametrize("program", ["rcs-fw", "rcs-sim"])
def test_a_robot_file_extending_a_missing_base_is_a_one_line_error(build, tmp_path, program):
    bad = tmp_path / "xjoint9.robot"
    bad.write_text("extends = nosuch\nrobot = xjoint9\nnum_joints = 3\n")
    p = subprocess.run([str(build / "bin" / program), "--robot", str(bad), "--clock", "lockstep",
                        "--lcm-url", "check-only://"], capture_output=True, text=True, timeout=30)
    assert p.returncode == 2, (p.returncode, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "nosuch.robot" in lines[0] and "cannot open" in lines[0], p.stderr
