"""host/tools/gain_map.py on a table of known cases: the sampled-data margin
Ts K lambda_max / Phi, the side of the line each case falls on, the cases off
it listed, and bad input refused with one line."""
import csv
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host" / "tools"))
import gain_map  # noqa: E402


def write_table(d, rows):
    cols = ["id", "status", "overrides", "final_state", "fault_reason", "hf_power_ratio_all_joints",
            "max_abs_e_after_0_5s.0", "max_abs_e_after_0_5s.1"]
    with open(d / "campaign.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for i, (ctl, k, phi, hf, state) in enumerate(rows):
            o = {"firmware.controller": ctl, "firmware.gain": k, "firmware.phi": [phi, phi]}
            reason = state.split(":")[1] if ":" in state else ""
            state = state.split(":")[0]
            w.writerow([f"c{i}", "fault" if state == "fault" else "ok", json.dumps(o), state, reason, hf, 0.01, 0.02])


def test_margin_is_the_layers_sampled_loop_gain():
    # K = 500, Phi = 0.5 at 1 kHz: the 1 kHz-feasible gain, half the limit
    assert abs(gain_map.margin(500, 0.5) - 1.0) < 1e-12
    assert gain_map.margin(2005, 0.5) > 2 > gain_map.margin(999, 0.5)


def test_sides_counted_and_off_side_cases_listed(tmp_path):
    write_table(tmp_path, [
        ("smc_sat", 500, 0.5, 1e-10, "running"),      # inside, smooth: predicted
        ("smc_sat", 2000, 0.5, 0.999, "running"),     # beyond, chatters: predicted
        ("smc_sat", 1100, 0.5, 1e-10, "running"),     # beyond (2.2), smooth: off side
        ("smc_sat", 100, 0.5, 1e-9, "fault:joint_limit"),   # inside, smooth, faulted (K too small)
        ("smc_sat", 4000, 0.5, 0.0, "fault:torque_limit"),  # beyond: chattered past the limit
        ("smc_pi_sat", 300, 0.5, 0.9, "running"),     # inside, chatters: off side
    ])
    p = subprocess.run([sys.executable, str(ROOT / "host/tools/gain_map.py"), str(tmp_path)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    s = json.loads((tmp_path / "gain_map.json").read_text())["controllers"]
    assert (s["smc_sat"]["judged"], s["smc_sat"]["on_predicted_side"], s["smc_sat"]["chatters"]) == (5, 4, 2)
    assert (s["smc_sat"]["faults"], s["smc_sat"]["faults_inside_line"]) == (2, 1)
    assert [o["K"] for o in s["smc_sat"]["off_side"]] == [1100]
    assert s["smc_pi_sat"]["on_predicted_side"] == 0 and s["smc_pi_sat"]["off_side"][0]["K"] == 300
    assert (tmp_path / "gain_map.png").stat().st_size > 10000
    assert "80.0%" in p.stdout


def test_bad_input_is_one_line(tmp_path):
    p = subprocess.run([sys.executable, str(ROOT / "host/tools/gain_map.py"), str(tmp_path)],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr
    (tmp_path / "campaign.csv").write_text("id,status\nx,ok\n")
    p = subprocess.run([sys.executable, str(ROOT / "host/tools/gain_map.py"), str(tmp_path)],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr
