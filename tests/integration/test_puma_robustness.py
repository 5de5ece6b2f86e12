"""host/tools/puma_robustness.py on tables of known runs: percentiles of max
abs e, the fault share, the runs that left the sliding layer; one-line errors."""
import csv
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TOOL = ROOT / "host/tools/puma_robustness.py"


def table(d, rows):
    d.mkdir()
    with open(d / "campaign.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["id", "status", "overrides", "final_state", "fault_reason", "max_abs_s_over_phi",
                    "max_abs_e_after_0_2s.0", "max_abs_e_after_0_2s.1"])
        for i, (kg, e, layer, state) in enumerate(rows):
            o = {"plant.payload_mass": kg, "plant.friction_scale": [1.0] * 6}
            w.writerow([f"r{i}", "fault" if state == "fault" else "ok", json.dumps(o), state,
                        "torque_limit" if state == "fault" else "", layer, e / 2, e])


def test_summary_of_known_runs(tmp_path):
    table(tmp_path / "smc", [(0.5, 1e-4, 0.2, "running"), (1.0, 2e-4, 0.4, "running"),
                             (2.0, 3e-4, 1.5, "running"), (2.5, 9e-3, 3.0, "fault")])
    table(tmp_path / "ctc", [(0.5, 1e-3, "", "running"), (2.5, 4e-3, "", "running")])
    p = subprocess.run([sys.executable, str(TOOL), "--smc", str(tmp_path / "smc"), "--ctc", str(tmp_path / "ctc"),
                        "--png", str(tmp_path / "f.png"), "--json", str(tmp_path / "s.json"),
                        "--csv", str(tmp_path / "runs.csv")],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    s = json.loads((tmp_path / "s.json").read_text())
    smc, ctc = s["SMC-PI"], s["computed torque"]
    assert (smc["ran"], smc["faults"], smc["fault_share"]) == (4, 1, 0.25)
    assert smc["max_abs_e_rad"]["max"] == 9e-3 and smc["max_abs_e_rad"]["median"] in (2e-4, 3e-4)
    assert (smc["layer"]["inside"], smc["layer"]["max_ratio"]) == (2, 3.0)
    assert [o["payload_kg"] for o in smc["layer"]["outside"]] == [2.5, 2.0]
    assert "layer" not in ctc and ctc["faults"] == 0
    assert (tmp_path / "f.png").stat().st_size > 10000
    with open(tmp_path / "runs.csv", newline="") as f:
        runs = list(csv.DictReader(f))
    assert [(r["law"], float(r["payload_kg"]), float(r["max_abs_e_rad"])) for r in runs] == \
        [("SMC-PI", 0.5, 1e-4), ("SMC-PI", 1.0, 2e-4), ("SMC-PI", 2.0, 3e-4), ("SMC-PI", 2.5, 9e-3),
         ("computed torque", 0.5, 1e-3), ("computed torque", 2.5, 4e-3)]


def test_bad_input_is_one_line(tmp_path):
    for args in (["--smc", str(tmp_path / "none")], []):
        p = subprocess.run([sys.executable, str(TOOL), *args], capture_output=True, text=True, timeout=60)
        assert p.returncode == 2 and p.stderr.strip(), p.stderr
        assert len(p.stderr.strip().splitlines()) <= 3   # argparse: usage + one error line
