"""Stribeck friction from joint-by-joint constant-velocity sweeps, through the
real binaries: rcs-ident excite --sweep designs the sweeps (12 speeds from
0.02 to 5 rad/s per joint of arm2), rcs-fw plays them (--trajectory fourier
--excitation FILE, kind = sweep) in lockstep against rcs-sim with Stribeck
friction (static F_s, Coulomb F_c, viscous f_v, Stribeck velocity v_str per
joint) and the sensor noise of `make ident-record` (2^14 counts, 0.01 N m
torque noise: scenario.ARM2_IDENT_SIM), then rcs-ident identify --friction
stribeck recovers every parameter within 5 % and writes the per-joint plot.
About 30 s (120 s of plant time)."""
import json
import re
import subprocess

import scenario

ROOT = scenario.ROOT
TRUTH = [{"fv": 0.005, "fc": 0.02, "fs": 0.04, "vstr": 0.1},
         {"fv": 0.003, "fc": 0.01, "fs": 0.025, "vstr": 0.15}]


def test_stribeck_parameters_from_sweeps(build, tmp_path):
    exe = str(build / "bin" / "rcs-ident")
    robot = str(ROOT / "host/robots/arm2.robot")
    exc = tmp_path / "sweep.exc"
    p = subprocess.run([exe, "excite", "--sweep", "--robot", robot, "--levels", "12", "--v-min", "0.02", "--v-max", "5",
                        "--cruise-max", "2", "--out", str(exc)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    duration = float(re.search(r"([0-9.]+) s$", p.stdout.strip()).group(1))
    q0 = re.search(r"^q0 = \[(.*)\]$", exc.read_text(), re.M).group(1).replace(" ", "")
    # ARM2_IDENT_SIM: f_v and F_c of TRUTH, the sensors; F_s and v_str added.
    sim = ["--q0", q0] + scenario.ARM2_IDENT_SIM + ["--stribeck", "0.04,0.025", "--stribeck-vel", "0.1,0.15", "--seed", "1"]
    fw = scenario.EXCITATION_FW["arm2"] + ["--trajectory", "fourier", "--excitation", str(exc)]
    r = scenario.run(tmp_path / "sweep.lcmlog", fw, sim, build=str(build), duration_s=duration + 0.5, timeout_s=600)
    assert r["fw_rc"] == 0 and r["sim_rc"] == 0, r["fw_stderr"] + r["sim_stderr"]
    p = subprocess.run([exe, "identify", "--robot", robot, "--log", r["log"], "--friction", "stribeck",
                        "--sweep", str(exc), "--report", str(tmp_path / "str")], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stderr
    print(p.stdout)
    rep = json.loads((tmp_path / "str.json").read_text())
    for j, truth in enumerate(TRUTH):
        got = rep["joints"][j]
        for k, t in truth.items():
            assert abs(got[k] - t) < 0.05 * t, (j + 1, k, got[k], t)
    p = subprocess.run(["/usr/bin/python3", str(ROOT / "identification/plot_stribeck.py"), str(tmp_path / "str.json"),
                        str(tmp_path / "str.png")], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and (tmp_path / "str.png").stat().st_size > 10000, p.stderr
