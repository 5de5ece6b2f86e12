"""rcs-ident validate (output error) on the arm2 payload case, through rcs-fw +
rcs-sim: the firmware plays a training excitation against the simulator with
the paper's payload and friction (host/tools/scenario.py ARM2_IDENT_SIM,
ARM2_PAYLOAD_SIM), rcs-ident identifies the payload and friction, then a
held-out run (another excitation; encoder noise of 2e-5 rad in the loop, seed
2) is replayed in lockstep against the true file (the simulator's options
written into arm2.robot), the identified file and the payload-less nominal
file, each with another noise seed (3). The identified file's q RMS error must
be at most half of the nominal's and within 2 times the true file's (the
noise floor), on each joint. About 15 s."""
import json
import re
import subprocess

import scenario

ROOT = scenario.ROOT
TRUE_KEYS = {"payload_mass_kg": "0.147", "payload_inertia_kgm2": "0.0005",
             "viscous_nm_s_rad": "[0.005, 0.003]", "coulomb_nm": "[0.02, 0.01]"}
Q_NOISE = ["--q-noise-rad", "2e-5"]


def true_file(path):
    text = (ROOT / "host/robots/arm2.robot").read_text()
    for k, v in TRUE_KEYS.items():
        text, n = re.subn(rf"^{k} = .*$", f"{k} = {v}", text, flags=re.M)
        assert n == 1, k
    path.write_text(text)
    return path


def test_identified_file_reproduces_the_held_out_run(build, tmp_path):
    exe = str(build / "bin" / "rcs-ident")
    sim = scenario.ARM2_IDENT_SIM + scenario.ARM2_PAYLOAD_SIM
    train = scenario.run_excitation(tmp_path / "train.lcmlog", "host/robots/arm2_excitation.exc", cycles=1,
                                    build=str(build), sim_extra=sim + ["--seed", "1"])
    assert train["fw_rc"] == 0 and train["sim_rc"] == 0, train["fw_stderr"] + train["sim_stderr"]
    val = scenario.run_excitation(tmp_path / "val.lcmlog", "host/robots/arm2_excitation_val.exc", cycles=1,
                                  duration_s=5.0, build=str(build), sim_extra=sim + Q_NOISE + ["--seed", "2"])
    assert val["fw_rc"] == 0 and val["sim_rc"] == 0, val["fw_stderr"] + val["sim_stderr"]
    ident = tmp_path / "identified.robot"
    p = subprocess.run([exe, "identify", "--robot", str(ROOT / "host/robots/arm2.robot"), "--log", train["log"],
                        "--mode", "payload", "--quiet", "--out-robot", str(ident), "--report", str(tmp_path / "id")],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    # The held-out run's firmware options after the ones validate sets itself.
    fw_args = val["fw_cmd"][val["fw_cmd"].index("--lcm-url") + 2:]
    sensors = ["--q0", ",".join(repr(x) for x in val["q_start"]), "--encoder-counts", "16384",
               "--tau-noise-nm", "0.01"] + Q_NOISE + ["--seed", "3"]
    plants = {"true": true_file(tmp_path / "true.robot"), "identified": ident,
              "nominal": ROOT / "host/robots/arm2.robot"}
    p = subprocess.run([exe, "validate", "--quiet", "--log", val["log"], "--robot", str(ROOT / "host/robots/arm2.robot"),
                        "--plants", ",".join(f"{k}={v}" for k, v in plants.items()), "--duration", "5",
                        "--fw-args", " ".join(fw_args), "--sim-args", " ".join(sensors),
                        "--keep-logs", str(tmp_path), "--report", str(tmp_path / "val")],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    print(p.stdout)
    rep = {pl["name"]: pl for pl in json.loads((tmp_path / "val.json").read_text())["plants"]}
    for j in range(2):
        q_true, q_id, q_nom = (rep[k]["q_rms_rad"][j] for k in ("true", "identified", "nominal"))
        assert q_id <= 0.5 * q_nom, (j, q_id, q_nom)
        assert q_id <= 2 * q_true, (j, q_id, q_true)
        assert rep["identified"]["matched"] > 4000


def test_validate_refuses_bad_input(build, tmp_path):
    exe = str(build / "bin" / "rcs-ident")
    p = subprocess.run([exe, "validate", "--log", "x.lcmlog", "--robot", str(ROOT / "host/robots/arm2.robot"),
                        "--plants", "nofile", "--duration", "1"], capture_output=True, text=True, timeout=30)
    assert p.returncode == 2 and "is not NAME=FILE" in p.stderr, p.stderr
    p = subprocess.run([exe, "validate", "--log", "x.lcmlog", "--robot", str(ROOT / "host/robots/arm2.robot"),
                        "--plants", f"a={tmp_path}/missing.robot", "--duration", "1"],
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == 1 and "missing.robot" in p.stderr and p.stderr.count("\n") == 1, p.stderr
