"""The firmware image on QEMU's Cortex-M7 board (mps2-an500) as the controller
of rcs-sim, lockstep, through rcs-mcu: the three robots' scenarios of
host/tools/scenario.py give rcs-fw's figures; the image's commands equal a
native copy of the core's for the same states (or differ in the last bits
where libm does); two fault cells; the heap trap; the budgets against
tests/mcu/budgets.json and the static stack bound."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("RCS_BUILD", ROOT / "build"))
sys.path.insert(0, str(ROOT / "host" / "tools"))
sys.path.insert(0, str(BUILD / "gen" / "py"))
sys.path.insert(0, str(ROOT / "tests" / "integration"))
import analyze_run  # noqa: E402
import fault_cells  # noqa: E402
import mcu_budget  # noqa: E402
import scenario  # noqa: E402

BUDGETS = json.loads((ROOT / "tests/mcu/budgets.json").read_text())
# The libm of newlib and of glibc differ in the last bits of sin, cos, atan2, ..:
# the image's commands against the native core's, relative to the command's size.
LIBM_REL = 1e-12
ROBOTS = ("arm2", "puma560", "xjoint2")


@pytest.fixture(scope="module")
def build():
    for exe in ("bin/rcs-fw", "bin/rcs-sim", "bin/rcs-mcu", "mcu/m7/rcs-fw-mcu.elf", "mcu/m7/heap-probe.elf",
                "mcu/m7/rcs-fw-mcu-uart.elf", "mcu/m7/rcs-fw-mcu-eth.elf"):
        if not (BUILD / exe).exists():
            pytest.fail(f"{BUILD / exe} is missing: run `make all tests` first")
    return BUILD


def mcu(build, report, link="can", image="m7/rcs-fw-mcu.elf", machine="mps2-an500"):
    return [str(build / "bin/rcs-mcu"), "--image", str(build / "mcu" / image), "--machine", machine,
            "--link", link, "--mcu-report", str(report)]


def run_robot(robot, log, build, prefix=None):
    """The robot's scenario (the same definitions as the closed-loop tests) and its figure."""
    if robot == "arm2":
        res = scenario.run_arm2_paper(log, "smc_pi_sat", "feasible", build=build, fw_cmd_prefix=prefix)
    elif robot == "puma560":
        res = scenario.run_puma(log, "smc_pi_sat", build=build, fw_cmd_prefix=prefix)
    else:
        res = scenario.run_tendon(log, "alpha2", build=build, fw_cmd_prefix=prefix)
    assert res["sim_rc"] == 0, res["sim_stderr"]
    assert res["fw_rc"] == 0, res["fw_stderr"]
    if robot == "arm2":
        r = analyze_run.analyze_log(res["log"])
        return r, r["e_at_2s"]
    if robot == "puma560":
        r = analyze_run.analyze_log(res["log"], settle_s=0.2)
        return r, r["max_abs_e_after_0_2s"]
    r = analyze_run.analyze_tendon_log(res["log"])
    return r, [r["max_abs_e_deg"]]


@pytest.fixture(scope="module")
def runs(build, tmp_path_factory):
    """rcs-fw over LCM, and the image with full-precision states (link double)
    and with the DBC's CAN FD frames (link can), for each robot."""
    d = tmp_path_factory.mktemp("mcu")
    out = {}
    for robot in ROBOTS:
        row = {}
        for kind in ("fw", "double", "can"):
            rep = d / f"{robot}_{kind}.json"
            prefix = None if kind == "fw" else mcu(build, rep, link=kind)
            row[kind] = {"analysis": None, "figure": None}
            row[kind]["analysis"], row[kind]["figure"] = run_robot(robot, d / f"{robot}_{kind}.lcmlog", build, prefix)
            if kind != "fw":
                row[kind]["report"] = json.loads(rep.read_text())
        out[robot] = row
    return out


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_image_gives_rcs_fw_figures(runs, robot):
    fw, im = runs[robot]["fw"], runs[robot]["double"]
    assert im["analysis"]["final_state"] if robot != "xjoint2" else im["analysis"]["outcome"] == "tracking"
    for a, b in zip(fw["figure"], im["figure"]):
        assert b == pytest.approx(a, rel=1e-9, abs=1e-15), (fw["figure"], im["figure"])
    st = im["analysis"]["controller_status"]
    assert st["ticks"] == fw["analysis"]["controller_status"]["ticks"]
    assert st["commands_sent"] == fw["analysis"]["controller_status"]["commands_sent"]


@pytest.mark.parametrize("robot", ROBOTS)
def test_commands_equal_the_native_cores_for_the_same_states(runs, robot):
    for link in ("double", "can"):
        rep = runs[robot][link]["report"]
        assert rep["commands_compared"] == rep["ticks"], rep
        assert rep["max_rel_diff"] <= LIBM_REL, rep
        # most ticks are bit for bit: libm differs in the last bit of a few values
        assert rep["commands_bit_equal"] >= 0.5 * rep["commands_compared"], rep


def test_over_can_the_scenarios_still_meet_their_targets(runs):
    # the CAN resolution (1e-5 rad, 1e-4 rad/s, 0.01 N m) moves the figures a little;
    # the closed-loop tests' targets still hold
    arm2 = runs["arm2"]["can"]["figure"]
    assert all(abs(e) < 10 * p for e, p in zip(arm2, [9.8e-5, 2.9e-4])), arm2
    assert max(runs["puma560"]["can"]["figure"]) < 1e-3, runs["puma560"]["can"]["figure"]
    assert runs["xjoint2"]["can"]["figure"][0] < 2.0, runs["xjoint2"]["can"]["figure"]
    for robot in ROBOTS:
        assert runs[robot]["can"]["report"]["final_state"] == "running"


def test_the_log_holds_the_images_status_and_configuration(runs):
    a = runs["puma560"]["can"]["analysis"]
    assert a["robot"] == "puma560" and a["controller"] == "smc_pi_sat"
    assert a["controller_status"]["commands_sent"] == 3001
    assert runs["puma560"]["can"]["report"]["params_differ"] == 0


@pytest.mark.parametrize("robot", ROBOTS)
def test_budgets(build, runs, robot):
    """Instructions per tick (law + codec) within tolerance of the baseline, the
    painted stack within the static bound, flash and RAM within the baseline."""
    rep = runs[robot]["can"]["report"]
    fig = mcu_budget.tick_figures(rep)
    base = BUDGETS["tick_instructions"][robot]
    assert fig["tick_instructions"] <= (1 + BUDGETS["tolerance"]) * base, (fig, base)
    bound = static_tick_bound(build)
    assert 0 < fig["stack_used_bytes"] <= bound, (fig, bound)
    s = mcu_budget.sections(build / "mcu/m7/rcs-fw-mcu.elf")
    assert s["flash_bytes"] <= BUDGETS["flash_bytes"] and s["ram_bytes"] <= BUDGETS["ram_bytes"], s


def static_tick_bound(build):
    """The tick loop's stack: reset's and main's frames plus the worst path from the loop."""
    obj = build / "mcu/m7/obj"
    frames, _ = mcu_budget.call_graph(obj)
    loop, _, _ = mcu_budget.stack_bound(obj, "firmware/mcu/main.c:run", BUDGETS["external_call_stack_bytes"])
    return loop + frames["firmware/mcu/startup.c:start"] + frames["fw_mcu_main"]


def test_no_heap_in_the_image_and_the_trap_fires(build):
    assert mcu_budget.heap_symbols(build / "mcu/m7/rcs-fw-mcu.elf") == []
    assert mcu_budget.heap_symbols(build / "mcu/m4/rcs-fw-mcu.elf") == []
    # positive control: the same image with a malloc call links the trap, which ends the run
    probe = build / "mcu/m7/heap-probe.elf"
    assert "malloc" in mcu_budget.heap_symbols(probe)
    r = subprocess.run(["qemu-system-arm", "-M", "mps2-an500", "-nographic", "-monitor", "none", "-serial", "none",
                        "-semihosting-config", "enable=on,target=native,arg=probe,arg=in,arg=out", "-kernel", str(probe)],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 69, (r.returncode, r.stdout, r.stderr)
    assert "heap call trapped: malloc" in r.stdout + r.stderr


def fault_run(build, tmp_path, fault, sim_extra):
    path, fw, sim = fault_cells.robot_args("arm2")
    rep = tmp_path / f"{fault}.json"
    res = scenario.run(tmp_path / f"{fault}.lcmlog", fw, sim + sim_extra, build=build, robot=path,
                       duration_s=fault_cells.RUN_S["arm2"], fw_cmd_prefix=mcu(build, rep))
    assert res["sim_rc"] == 0, res["sim_stderr"]
    assert res["fw_rc"] == 3, res["fw_stderr"]           # ended in a fault
    msgs = fault_cells.read_log(res["log"])
    return msgs, json.loads(rep.read_text())


def assert_safe_ramp(msgs, tau_max):
    """After the first safe command every command is safe, and its torque ramps
    down to the damping term (fw_limits.h: 100 ticks)."""
    cmds = msgs["ARM_COMMAND"]
    first = next(i for i, c in enumerate(cmds) if c.mode != 0)
    assert all(c.mode != 0 for c in cmds[first:])
    last_torque = max(abs(x) for x in cmds[first - 1].tau_nm[:2])
    assert max(abs(x) for x in cmds[first].tau_nm[:2]) <= last_torque + 0.05 * tau_max
    if len(cmds) > first + 120:
        assert max(abs(x) for x in cmds[first + 120].tau_nm[:2]) < 0.5 * last_torque + 1e-3


def test_frozen_encoder_faults_frozen_state_in_the_image(build, tmp_path):
    s = fault_cells.spec("arm2", "freeze")
    msgs, rep = fault_run(build, tmp_path, "freeze", s["sim"])
    assert rep["fault_reason"] == "frozen_state", rep
    st = msgs["CTRL_STATUS"][-1]
    assert st.state_name == "fault" and st.fault_reason == "frozen_state"
    freeze_tick = int(round(fault_cells.T_FAULT_S["arm2"] * 1000))
    first_safe = next(c for c in msgs["ARM_COMMAND"] if c.mode != 0)
    assert 0 < first_safe.state_seq - freeze_tick <= fault_cells.FROZEN_TICKS + 5
    assert_safe_ramp(msgs, 20.0)


def test_states_lost_beyond_the_freshness_limit_fault_stale_state_in_the_image(build, tmp_path):
    # lockstep: the plant skips the silenced states; the image's timer ticks on
    # without them (rcs-mcu gives it one tick per missing state)
    at, ms = fault_cells.SILENCE["at"], fault_cells.SILENCE["ms"]
    msgs, rep = fault_run(build, tmp_path, "silence", ["--inject-silence-at", str(at), "--inject-silence-ms", str(ms)])
    assert rep["fault_reason"] == "stale_state", rep
    st = msgs["CTRL_STATUS"][-1]
    assert st.state_name == "fault" and st.fault_reason == "stale_state"
    assert st.fault_tick > 0
    faulted = next(s for s in msgs["CTRL_STATUS"] if s.state_name == "fault")
    # the fault latched on the (stale limit + 1)-th tick without a state
    assert faulted.bridged_ticks == fault_cells.STALE_TICKS + 1 or faulted.ticks - faulted.fresh_ticks >= fault_cells.STALE_TICKS + 1
    assert_safe_ramp(msgs, 20.0)


def test_uart_smoke_run_closes_the_loop(build, tmp_path):
    """The board's UART as the link (a real peripheral; about 100 ticks/s, so
    a short run): the same frames, the same commands."""
    rep = tmp_path / "uart.json"
    prefix = [str(build / "bin/rcs-mcu"), "--port", "uart", "--image", str(build / "mcu/m7/rcs-fw-mcu-uart.elf"),
              "--mcu-report", str(rep)]
    res = scenario.run_arm2_paper(tmp_path / "uart.lcmlog", "smc_pi_sat", "feasible", build=build, duration_s=0.3,
                                  fw_cmd_prefix=prefix)
    assert res["fw_rc"] == 0 and res["sim_rc"] == 0, res["fw_stderr"] + res["sim_stderr"]
    r = json.loads(rep.read_text())
    assert r["ticks"] == 301 and r["final_state"] == "running", r
    assert r["commands_compared"] == 301 and r["max_rel_diff"] <= LIBM_REL, r


def test_ethernet_smoke_run_closes_the_loop(build, tmp_path):
    """The board's LAN9118 Ethernet as the link (QEMU's UDP socket netdev, one
    frame per tick each way): the Puma scenario, the same commands."""
    rep = tmp_path / "eth.json"
    prefix = [str(build / "bin/rcs-mcu"), "--port", "eth", "--image", str(build / "mcu/m7/rcs-fw-mcu-eth.elf"),
              "--mcu-report", str(rep)]
    res = scenario.run_puma(tmp_path / "eth.lcmlog", "smc_pi_sat", build=build, duration_s=0.5, fw_cmd_prefix=prefix)
    assert res["fw_rc"] == 0 and res["sim_rc"] == 0, res["fw_stderr"] + res["sim_stderr"]
    r = json.loads(rep.read_text())
    assert r["ticks"] == 501 and r["final_state"] == "running", r
    assert r["commands_compared"] == 501 and r["max_rel_diff"] <= LIBM_REL, r
    assert r["stack_used_bytes"] > 0, r          # the closing message came back
