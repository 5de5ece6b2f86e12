"""The 2-link seed scenario (arm2_pi_sat) over a real vcan interface, inside
the HIL VM (`rcs-run --vm`), matches its LCM run (|e| at t = 2 s within 2x per
joint, the same fault-free outcome); the Puma tracking run over vcan
(puma560_pi_sat) fits the bus budget rcs-busload reports for its frame set
and passes."""
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host" / "tools"))
import analyze_run  # noqa: E402
import scenario  # noqa: E402

from test_vm_smoke import BUILD, ENV  # noqa: E402

sys.path.insert(0, str(ROOT / "tests" / "integration"))
from fault_cells import CAN_SUBSTEPS  # noqa: E402  (the plant's sub-steps under TCG)


def run_in_vm(tmp_path, name, robot):
    """`rcs-run --vm NAME`: the scenario over CAN FD on the VM's vcan0, the
    plant at the VM's sub-steps; its output folder."""
    out = tmp_path / name
    p = subprocess.run([str(BUILD / "bin/rcs-run"), name, "--vm", "--no-plots", "--out", str(out),
                        "--set", f"plant.substeps={CAN_SUBSTEPS[robot]}"],
                       capture_output=True, text=True, env=ENV, timeout=900)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    assert (out / "run.lcmlog").exists(), "no log came back from the VM:\n" + p.stdout[-2000:]
    return out


def candump_frames(dump, out):
    """The state and command frames of a candump, in bus order, decoded with the
    DBC by `rcs-log candump` (cantools; the rcs package in build/venv, make py)."""
    import csv
    rcs_log = BUILD / "venv/bin/rcs-log"
    if not rcs_log.exists():
        p = subprocess.run(["make", "--no-print-directory", "-C", str(ROOT), f"BUILD={BUILD}", "py"],
                           capture_output=True, text=True, timeout=1800)
        assert p.returncode == 0, "make py: " + p.stdout[-2000:] + p.stderr[-2000:]
    r = subprocess.run([str(rcs_log), "candump", str(dump), "--dbc", str(ROOT / "firmware/can/rcs.dbc"),
                        "--to", "csv", "-o", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = {"state": [], "command": []}
    for table in sorted(out.glob("*.csv")):
        with open(table) as f:
            for row in csv.DictReader(f):
                v = {k: float(x) for k, x in row.items() if k not in ("time_s", "interface")}
                rows["command" if "CMD" in table.stem else "state"].append(v)
    return {k: sorted(v, key=lambda r: r["frame"]) for k, v in rows.items()}


def test_pi_sat_over_vcan_matches_its_lcm_run(tmp_path):
    import json
    out = run_in_vm(tmp_path, "arm2_pi_sat", "arm2")
    log = out / "run.lcmlog"
    can = analyze_run.analyze_log(str(log))
    res = scenario.run_arm2_paper(tmp_path / "lcm.lcmlog", "smc_pi_sat", "feasible", build=BUILD)
    assert res["fw_rc"] == 0 and res["sim_rc"] == 0, res["fw_stderr"] + res["sim_stderr"]
    lcm = analyze_run.analyze_log(res["log"])
    assert can["final_state"] == lcm["final_state"] == "running", (can["fault_reason"], lcm["fault_reason"])
    assert can["num_states"] >= 3960
    assert can["controller_status"]["states_received"] >= 3960     # states came over CAN
    assert can["controller_status"]["states_malformed"] == 0
    for i in range(2):
        a, b = abs(can["e_at_2s"][i]), abs(lcm["e_at_2s"][i])
        assert b / 2 <= a <= 2 * b, (i, can["e_at_2s"], lcm["e_at_2s"])
    # The candump log of the bus, decoded with the DBC by cantools,
    # gives the values the simulator logged on LCM (ARM_TRUTH), to the DBC's
    # resolution: the i-th state frame is state i, the j-th command answers state j
    # and is the torque ARM_TRUTH j+1 says was applied.
    dump = out / "candump.log"
    assert dump.exists(), "no candump log came back from the VM"
    frames = candump_frames(dump, tmp_path / "candump_csv")
    sys.path.insert(0, str(BUILD / "gen/py"))
    import lcmlog
    from rcs import arm_state_t
    truth = {}
    for ev in lcmlog.LogReader(str(log)):
        if ev.channel == "ARM_TRUTH":
            m = arm_state_t.decode(ev.data)
            truth[m.seq] = m
    # A lockstep state not answered within 200 ms of wall time is sent again
    # (rcs-sim counts it as late): the same frame, counter and all, twice on the bus.
    states, resent = [], 0
    for v in frames["state"]:
        if states and v["COUNTER"] == states[-1]["COUNTER"]:
            assert all(v[k] == states[-1][k] for k in v if k != "frame"), ("a resend differs", v, states[-1])
            resent += 1
        else:
            states.append(v)
    late = re.search(r"late=(\d+)", (out / "sim_stderr.txt").read_text())
    assert late and resent == int(late.group(1)), (resent, late and late.group(0))
    assert len(states) >= 4000 and len(frames["command"]) >= 3990
    for i, v in enumerate(states[:4001]):
        t = truth[i]
        assert v["COUNTER"] == i % 65536          # STATE_FD: a 16-bit counter
        for j in range(2):
            assert abs(v[f"Q_{j + 1}"] - t.q_rad[j]) <= 0.5e-5 + 1e-9, (i, j)
            assert abs(v[f"QD_{j + 1}"] - t.qd_rad_s[j]) <= 0.5e-4 + 1e-9, (i, j)
    for k, v in enumerate(frames["command"][:4000]):
        assert v["STATE_ECHO"] == k % 16
        for j in range(2):
            assert abs(v[f"TAU_{j + 1}"] - truth[k + 1].tau_applied_nm[j]) <= 0.5e-2 + 1e-9, (k, j)


def test_puma_over_vcan_fits_its_bus_budget_and_tracks(tmp_path):
    budget = subprocess.run([str(BUILD / "bin/rcs-busload"), "--robot", "puma560", "--variant", "fd"],
                            capture_output=True, text=True, timeout=10)
    assert budget.returncode == 0, budget.stdout + budget.stderr     # not refused
    load = float(re.search(r"([0-9.]+) %", budget.stdout).group(1))
    assert load <= 70.0, budget.stdout                                  # not even warned
    r = analyze_run.analyze_log(str(run_in_vm(tmp_path, "puma560_pi_sat", "puma560") / "run.lcmlog"), settle_s=0.2)
    assert r["final_state"] == "running", r["fault_reason"]
    assert r["controller_status"]["states_received"] >= 2970
    assert max(r["max_abs_e_after_0_2s"]) < 1e-3, r["max_abs_e_after_0_2s"]
