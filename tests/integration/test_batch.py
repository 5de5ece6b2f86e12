"""rcs-batch (host/batch): the firmware's tick and the plant's tick in one
process give the LCM lockstep run's log. For a scenario of each robot kind
the per-tick messages (ARM_STATE, ARM_TRUTH, commands, setpoints) are byte
for byte those that rcs-fw and rcs-sim exchange over LCM, and the figures of
analyze_run are equal (host/tools/batch_compare.py, which `make run`'s other
scenarios pass too). The comparison sees a change in the 7th digit of the
payload; bad input is a one-line error with exit code 2."""
import json
import subprocess

import pytest

import batch_compare
import scenario
import scenarios


@pytest.fixture(scope="module")
def batch_exe(build):
    exe = build / "bin/rcs-batch"
    if not exe.exists():
        pytest.fail(f"{exe} is missing: run `make all` first")
    return exe


@pytest.mark.parametrize("name", ["arm2_pi_sat", "puma560_pi_sat", "tendon_ctc_alpha2"])
def test_batch_equals_lcm_lockstep(build, batch_exe, tmp_path, name):
    r = batch_compare.compare(name, build, tmp_path)
    assert r["ticks"] > 1000
    assert r["equal"], "\n".join(r["diffs"])


def test_comparison_sees_a_small_change(build, batch_exe, tmp_path):
    scn = scenarios.load("arm2_pi_sat", ["duration_s=0.5"])
    moved = scenarios.load("arm2_pi_sat", ["duration_s=0.5", "plant.payload_mass=0.1470001"])
    logs = []
    for i, s in enumerate((scn, moved)):
        logs.append(tmp_path / f"run{i}.lcmlog")
        res = scenario.run_scenario_batch(logs[-1], s, build)
        assert (res["fw_rc"], res["sim_rc"]) == (0, 0), res["sim_stderr"]
    a, b = (batch_compare.tick_messages(p) for p in logs)
    assert len(a["ARM_STATE"]) == len(b["ARM_STATE"]) == 501
    assert a["ARM_STATE"][0] == b["ARM_STATE"][0]          # the same start
    assert a["ARM_TRUTH"] != b["ARM_TRUTH"]                # a heavier payload moves the arm
    assert batch_compare.differences(batch_compare.figures(scn, logs[0]), batch_compare.figures(scn, logs[1]))


@pytest.mark.parametrize("args,needle", [
    ([], "give the firmware's options after --fw"),
    (["--bogus"], "unknown option '--bogus'"),
    (["--log"], "--log needs a FILE"),
    (["--fw", "--robot", "host/robots/arm2.robot", "--gain", "nope", "--sim", "--robot", "host/robots/arm2.robot"],
     "rcs-batch: firmware:"),
    (["--fw", "--robot", "host/robots/arm2.robot", "--sim", "--robot", "host/robots/arm2.robot", "--clock", "realtime"],
     "lockstep clock only"),
    (["--fw", "--robot", "host/robots/arm2.robot", "--sim", "--robot", "host/robots/puma560.robot",
      "--start-pose", "qz"], "joints"),
])
def test_bad_input_is_one_line_exit_2(batch_exe, args, needle):
    p = subprocess.run([str(batch_exe), *args], capture_output=True, text=True, cwd=scenario.ROOT, timeout=30)
    assert p.returncode == 2, p.stderr
    lines = [x for x in p.stderr.splitlines() if not x.startswith("rcs-fw: ")]   # the firmware's setup summary
    assert len(lines) == 1 and needle in lines[0], p.stderr


def test_help(batch_exe):
    p = subprocess.run([str(batch_exe), "--help"], capture_output=True, text=True, timeout=30)
    assert p.returncode == 0 and "usage: rcs-batch" in p.stdout and "Exit:" in p.stdout


def rcs_run(build, *args):
    return subprocess.run([str(build / "bin/rcs-run"), *args], capture_output=True, text=True, timeout=120)


def test_rcs_run_transport_batch(build, batch_exe, tmp_path):
    p = rcs_run(build, "arm2_pi_sat", "--transport", "batch", "--set", "duration_s=1", "--no-plots",
                "--out", str(tmp_path))
    assert p.returncode == 0, p.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["transport"] == "batch" and summary["analysis"]["num_states"] == 1001


@pytest.mark.parametrize("sets,needle", [
    (["faults.inject_drop=0.05"], "injects no faults"),
    (["clock=realtime"], "lockstep clock only"),
])
def test_rcs_run_batch_refuses_what_it_cannot_run(build, batch_exe, tmp_path, sets, needle):
    p = rcs_run(build, "arm2_pi_sat", "--transport", "batch", *[x for s in sets for x in ("--set", s)],
                "--out", str(tmp_path))
    assert p.returncode == 2 and needle in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
