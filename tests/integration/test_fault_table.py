"""host/tools/fault_table.py: the README's fault-matrix table from
fault_matrix.json rows (hand-written rows here), and clear errors on bad input."""
import json
import subprocess
import sys

from fault_cells import ROOT

TOOL = [sys.executable, str(ROOT / "host/tools/fault_table.py")]


def row(robot, fault, transport, outcome, figure, ratio=None, ticks=None, expect="tracking", rejected=None):
    return {"robot": robot, "fault": fault, "transport": transport, "outcome": outcome, "figure": figure,
            "ratio_to_clean": ratio, "ticks_to_fault": ticks, "expect": expect, "states_rejected": rejected}


def test_rows_become_the_table(tmp_path):
    rows = [row("arm2", "clean", "lcm", "tracking", 8.29e-4, 1.0),
            row("arm2", "clean", "can", "tracking", 7.14e-4, 1.0),
            row("arm2", "duplicate5", "can", "tracking", 7.14e-4, 1.0, rejected=44),
            row("arm2", "delay3", "lcm", "tracking", 0.246, 296.5, expect="degrades"),
            row("arm2", "bus_off", "can", "fault:bus_off", None, None, 1, expect="fault:bus_off"),
            row("xjoint2", "clean", "lcm", "tracking", 1.3213, 1.0)]
    f = tmp_path / "m.json"
    f.write_text(json.dumps(rows))
    p = subprocess.run(TOOL + [str(f)], capture_output=True, text=True, timeout=30)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0] == ("| fault | arm2 smc_pi_sat, LCM | arm2 smc_pi_sat, CAN FD (VM) | tendon_ctc alpha_2, LCM |")
    assert "| clean | 8.29e-04 | 7.14e-04 | 1.32 deg |" in lines
    assert "| duplicate 5 % | - | tracking (1.00x), 44 rejected | - |" in lines
    assert "| delay 3 ticks | degrades (296.50x) | - | - |" in lines
    assert "| bus-off, 100 ms | - | bus_off, 1 ticks | - |" in lines
    assert len(lines) == 2 + 4                 # header, rule, the four faults present


def test_bad_input_is_refused_with_a_reason(tmp_path):
    cases = {"missing.json": None, "text.json": "not json", "object.json": "{}", "numbers.json": "[1, 2]"}
    for name, text in cases.items():
        f = tmp_path / name
        if text is not None:
            f.write_text(text)
        p = subprocess.run(TOOL + [str(f)], capture_output=True, text=True, timeout=30)
        assert p.returncode == 1 and "fault_table:" in p.stderr and "Traceback" not in p.stderr, (name, p.stderr)
    h = subprocess.run(TOOL + ["--help"], capture_output=True, text=True, timeout=30)
    assert h.returncode == 0 and "fault_matrix.json" in h.stdout
