"""The scenario files (host/scenarios/*.toml): every one is accepted by the
programs it configures (rcs-fw and rcs-sim parse and range-check its options
themselves), and the two readers of a file, the LCM runner
(host/tools/scenario.py) and the shell functions a HIL payload sources in the
VM (tests/hil/scenario_payload.sh), start rcs-fw and rcs-sim with the same
arguments."""
import subprocess
import sys
from pathlib import Path

import pytest

import scenario
import scenarios

FILES = sorted(scenarios.SCENARIO_DIR.glob("*.toml"))


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_the_programs_accept_every_scenario(build, path):
    scenarios.check(scenarios.load(path), build)


def shell_argv(scn, tmp_path):
    """argv of rcs-fw and rcs-sim as the payload's `fw` and `sim` start them:
    the functions of shell_lines() sourced by sh, with programs that print
    their arguments NUL-separated."""
    bindir = tmp_path / "bin"
    bindir.mkdir(exist_ok=True)
    for prog in ("rcs-fw", "rcs-sim"):
        stub = bindir / prog
        stub.write_text("#!/bin/sh\nprintf '%s\\0' \"$0\" \"$@\"\n")
        stub.chmod(0o755)
    script = tmp_path / "scenario.sh"
    script.write_text("\n".join(scn.shell_lines(root=scenarios.ROOT, bindir=bindir)) + "\n")
    out = {}
    for fn in ("fw", "sim"):
        p = subprocess.run(["sh", "-c", f". {script}; {fn}"], capture_output=True, check=True, timeout=10)
        out[fn] = p.stdout.decode().split("\0")[:-1]
    return out


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_lcm_runner_and_hil_payload_read_a_file_alike(build, path, tmp_path):
    scn = scenarios.load(path)
    kw = scn.run_kwargs()
    url = "udpm://239.255.76.67:7667?ttl=0"
    fw, sim = scenario.commands(scn.fw_args(), scn.sim_args(), tmp_path, kw.get("duration_s", 4.0), kw["clock"],
                                scn.robot_file(), url)
    drop_url = lambda cmd: [a for i, a in enumerate(cmd) if a != "--lcm-url" and (i == 0 or cmd[i - 1] != "--lcm-url")]  # noqa: E731
    if scn.duration_s is None:
        drop_dur = lambda cmd: [a for i, a in enumerate(cmd) if a != "--duration" and cmd[i - 1] != "--duration"]  # noqa: E731
        fw, sim = drop_dur(fw), drop_dur(sim)
    sh = shell_argv(scn, tmp_path)
    assert sh["fw"] == drop_url(fw)
    assert sh["sim"] == drop_url(sim)


def test_overrides_and_inheritance(tmp_path):
    """--set replaces a key in place, adds a new one at the end; extends keeps the base's order."""
    base = scenarios.load("arm2_pi_sat")
    sat = scenarios.load("arm2_sat")
    assert sat.section("firmware")["controller"] == "smc_sat"
    assert list(sat.section("firmware")) == list(base.section("firmware"))
    s = scenarios.load("arm2_pi_sat", ["firmware.gain=paper", "faults.inject_drop=0.05", "duration_s=2"])
    assert s.fw_args()[-2:] == ["--gain", "paper"] and s.duration_s == 2
    assert s.sim_args()[-2:] == ["--inject-drop", "0.05"]
    ctc = scenarios.load("puma560_ctc")
    assert not {"C", "phi", "ki"} & set(ctc.section("firmware"))


def test_no_gains_in_the_runners():
    """The controller gains live in the scenario files only: no runner in Python
    or shell spells a gain option with a value."""
    root = scenarios.ROOT
    runners = [*root.glob("host/tools/*.py"), root / "tests/integration/fault_cells.py", *root.glob("tests/hil/*.sh"),
               *root.glob("tests/hil/test_*.py")]
    gains = ("C", "phi", "ki", "kp", "kd", "alpha", "ki-out", "gain")
    bad = []
    for f in runners:
        text = f.read_text()
        for g in gains:
            for pat in (f'"--{g}", "', f"--{g} "):
                i = text.find(pat)
                if i >= 0 and (text[i + len(pat):i + len(pat) + 1].isdigit() or g == "gain"):
                    bad.append(f"{f.relative_to(root)}: {text[i:i + 30]!r}")
    assert not bad, bad




def matrix_cells():
    sys.path.insert(0, str(scenarios.ROOT / "tests/integration"))
    import fault_cells as fc
    return fc, [(r, f, t) for r in fc.ROBOTS for f in ("clean", *fc.FAULTS) for t in ("lcm",)] + \
        [(r, f, "can") for r in fc.ROBOTS for f in fc.CAN_FAULTS]


@pytest.mark.parametrize("robot,fault,transport", matrix_cells()[1], ids=lambda x: str(x))
def test_the_programs_accept_every_fault_matrix_cell(build, robot, fault, transport):
    """host/scenarios/campaigns/fault_matrix.toml: each cell's injection, set on
    its robot's scenario as [faults] keys, is accepted by rcs-sim (the check
    starts it over LCM, where it refuses only a CAN-only injection, as such)."""
    fc = matrix_cells()[0]
    sim = fc.spec(robot, fault, transport)["sim"]
    sets = [f"faults.{sim[i][2:].replace('-', '_')}={sim[i + 1]}" for i in range(0, len(sim), 2)]
    try:
        scenarios.check(scenarios.load(fc.SCENARIO[robot], sets), build)
    except scenarios.ScenarioError as e:
        assert transport == "can" and "is CAN only (--transport can)" in str(e), e
