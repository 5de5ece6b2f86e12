"""rcs-run (host/tools/rcs_run.py, build/bin/rcs-run): bad input is a one-line
error with exit code 2 before anything starts; a Ctrl-C stops the run's
programs with it; the arm2 PI-sat scenario over LCM gives the figures of the
scenario runner the closed-loop tests use (tests/integration/test_arm2_closed_loop.py).
Each rcs-run here is started in a session of its own, and afterwards no
process of that session is left. (The --vm run over CAN FD is
tests/hil/test_hil_closed_loop.py.)"""
import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

import analyze_run
import scenario

ROOT = Path(__file__).resolve().parents[2]


def rcs_run(build, *args, timeout=120):
    exe = build / "bin/rcs-run"
    if not exe.exists():
        pytest.fail(f"{exe} is missing: run `make all` first")
    p = subprocess.Popen([str(exe), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    out, err = p.communicate(timeout=timeout)
    assert left_running(p.pid) == [], "processes of the run are left"
    return p.returncode, out, err


def left_running(sid):
    """Processes of the session sid (rcs-run's and its children's)."""
    r = subprocess.run(["pgrep", "-s", str(sid), "-l"], capture_output=True, text=True)
    return r.stdout.split("\n")[:-1]


def bad(build, *args, needle):
    rc, out, err = rcs_run(build, *args, timeout=60)
    lines = err.strip().splitlines()
    assert rc == 2, (rc, out, err)
    assert len(lines) == 1 and lines[0].startswith("rcs-run: "), err
    assert needle in lines[0], lines[0]
    assert "output in" not in out                  # nothing was started
    return lines[0]


def test_unknown_key_in_a_scenario_file(build, tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text('extends = "arm2_pi_sat"\n[firmware]\nslope = [5, 5]\n')
    line = bad(build, str(f), needle="firmware.slope")
    assert str(f) in line and "unknown option --slope" in line


def test_unknown_section_and_top_level_key(build, tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text('robot = "arm2"\nduration = 4\n')
    bad(build, str(f), needle="duration: unknown key")
    f.write_text('robot = "arm2"\n[controller]\nC = 5\n')
    bad(build, str(f), needle="controller: unknown section")


def test_set_of_an_unknown_key(build):
    bad(build, "arm2_pi_sat", "--set", "plant.payload_kg=0.2", needle="plant.payload_kg")
    bad(build, "arm2_pi_sat", "--set", "speed=2", needle="--set speed: unknown key")


def test_values_out_of_range(build):
    """The range is the programs' own check (rcs-sim: a probability in [0, 1); rcs-fw: C > 0)."""
    bad(build, "arm2_pi_sat", "--set", "faults.inject_drop=1.5", needle="faults.inject_drop: rcs-sim:")
    bad(build, "arm2_pi_sat", "--set", "firmware.C=-5,5", needle="firmware.C: rcs-fw:")
    bad(build, "arm2_pi_sat", "--set", "duration_s=-1", needle="duration_s: expected a number > 0")


def test_missing_scenario_file(build):
    bad(build, "no_such_scenario", needle="no_such_scenario.toml: no such scenario file")


def test_missing_can_interface(build):
    bad(build, "arm2_pi_sat", "--transport", "can", "--iface", "nocan7", needle="no CAN interface nocan7")


@pytest.mark.skipif(Path("/sys/class/net/vcan0").exists(), reason="this host has a vcan0")
def test_can_without_vm_where_the_kernel_has_no_vcan0(build):
    bad(build, "arm2_pi_sat", "--transport", "can", needle="no CAN interface vcan0")


def test_bad_options(build):
    bad(build, "arm2_pi_sat", "--transport", "udp", needle="bad value 'udp' for --transport")
    bad(build, "arm2_pi_sat", "--speed", "2", needle="unknown option --speed")
    bad(build, needle="give one scenario")
    bad(build, "arm2_pi_sat", "--vm", "--iface", "can0", needle="--vm: the VM's interface is vcan0")


def test_help(build):
    rc, out, _ = rcs_run(build, "--help", timeout=30)
    assert rc == 0
    for opt in ("--transport", "--iface", "--can", "--clock", "--vm", "--set", "--out"):
        assert f"  {opt}" in out, opt


def test_ctrl_c_stops_every_program_of_the_run(build, tmp_path):
    """SIGINT to the run's process group (what a terminal's Ctrl-C sends) while
    the logger, firmware and simulator run: rcs-run exits 130, none is left."""
    exe = build / "bin/rcs-run"
    p = subprocess.Popen([str(exe), "arm2_pi_sat", "--clock", "realtime", "--set", "duration_s=30",
                          "--no-plots", "--out", str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, start_new_session=True)
    t_end = time.monotonic() + 30
    while time.monotonic() < t_end and not any("rcs-sim" in x for x in left_running(p.pid)):
        time.sleep(0.1)
    assert any("rcs-sim" in x for x in left_running(p.pid)), "the run did not start"
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=30)
    assert p.returncode == 130, err
    assert left_running(p.pid) == []


def test_arm2_pi_sat_over_lcm_gives_the_scenario_runners_figures(build, tmp_path):
    rc, out, err = rcs_run(build, "arm2_pi_sat", "--out", str(tmp_path / "run"))
    assert rc == 0, err
    assert f"output in {tmp_path / 'run'}" in out
    for f in ("run.lcmlog", "summary.json", "plots/run.png"):
        assert (tmp_path / "run" / f).exists(), f
    got = json.loads((tmp_path / "run/summary.json").read_text())["analysis"]
    res = scenario.run_arm2_paper(tmp_path / "ref.lcmlog", "smc_pi_sat", "feasible", build=build)
    assert res["fw_rc"] == 0 and res["sim_rc"] == 0, res["fw_stderr"] + res["sim_stderr"]
    ref = analyze_run.analyze_log(res["log"])
    assert got["final_state"] == ref["final_state"] == "running"
    for fig in ("e_at_2s", "max_abs_e_after_0_5s", "rms_e"):
        for a, b in zip(got[fig], ref[fig]):
            assert abs(a - b) <= 1e-6, (fig, got[fig], ref[fig])
