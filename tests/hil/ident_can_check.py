"""Identification from the CAN bus (`make ident-can`, about 6 min: not in
`make test`): the arm2 training excitation with the payload and friction of
`make ident-record` runs in the HIL VM with firmware and simulator over vcan0
(CAN FD frames of rcs.dbc; `rcs-run --vm ident_arm2_can`); rcs-ident
identifies the payload and friction from the `candump -L` of the bus
(--candump --dbc: q at 1e-5 rad, the commanded torque at 0.01 N m, i.e. a
uniform rounding of 0.0029 N m RMS) and from the same run's LCM log (ARM_TRUTH:
exact q and applied torque). The two must agree within 3 combined standard
deviations per parameter (the DBC's rounding enters as noise, not as bias),
and the payload mass within 1 % of the simulator's."""
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests/hil"))
from test_vm_smoke import BUILD, ENV  # noqa: E402


def identify(args, out):
    p = subprocess.run([str(BUILD / "bin/rcs-ident"), "identify", "--robot", str(ROOT / "host/robots/arm2.robot"),
                        "--mode", "payload", "--quiet", "--report", str(out), *args],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    return {q["name"]: q for q in json.loads(Path(str(out) + ".json").read_text())["parameters"]}


def test_payload_from_the_bus_matches_the_lcm_log(tmp_path):
    out = tmp_path / "run"
    p = subprocess.run([str(BUILD / "bin/rcs-run"), "ident_arm2_can", "--vm", "--no-plots", "--out", str(out)],
                       capture_output=True, text=True, env=ENV, timeout=900)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    for name in ("run.lcmlog", "candump.log"):
        assert (out / name).exists(), f"no {name} came back from the VM"
        (tmp_path / name).write_bytes((out / name).read_bytes())
    can = identify(["--candump", str(tmp_path / "can.log"), "--dbc", str(ROOT / "firmware/can/rcs.dbc")], tmp_path / "can")
    lcm = identify(["--log", str(tmp_path / "run.lcmlog"), "--state-channel", "ARM_TRUTH"], tmp_path / "lcm")
    for k in ("m_t", "J_t", "fv1", "fc1", "fv2", "fc2"):
        c, l = can[k], lcm[k]
        tol = 3 * (c["std"] ** 2 + l["std"] ** 2) ** 0.5
        print(f"{k}: CAN {c['estimate']:.6g} +- {c['std']:.2g}, LCM {l['estimate']:.6g} +- {l['std']:.2g}")
        assert abs(c["estimate"] - l["estimate"]) < tol, (k, c, l)
    assert abs(can["m_t"]["estimate"] - 0.147) < 0.01 * 0.147
