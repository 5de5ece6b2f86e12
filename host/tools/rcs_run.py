#!/usr/bin/env python3
"""rcs-run SCENARIO: a scenario file (host/scenarios/NAME.toml) run end to end:
logger, firmware and simulator started and stopped together, analysed.

Over LCM (the default) or SocketCAN on a Linux host's interface
(--transport can --iface vcan0); where the kernel has no CAN, --vm runs the
same scenario over vcan0 in the qemu VM harness (tests/hil/vm.sh) and brings
the log back. --transport batch runs the firmware's tick and the plant's in
one process (rcs-batch; lockstep, no faults), the same log written. The output folder (--out, printed) gets the log run.lcmlog, the
programs' stderr, summary.json (the analysis) and plots/.

Exit status: 0 the run completed without fault, 2 bad input (scenario file,
key, value, option, missing interface; nothing was started), 3 the controller
ended in a fault, 4 a program or the VM failed, 130 interrupted."""
import base64
import datetime
import gzip
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scenario  # noqa: E402
import scenarios  # noqa: E402

ROOT = scenarios.ROOT
DBC = ROOT / "firmware/can/rcs.dbc"
VM = ROOT / "tests/hil/vm.sh"
VM_PAYLOAD = ROOT / "tests/hil/scenario_payload.sh"
VM_IFACE = "vcan0"
EXIT_OK, EXIT_BAD_INPUT, EXIT_FAULT, EXIT_FAILED, EXIT_INTERRUPTED = 0, 2, 3, 4, 130

# The options: (flag, metavar or None for a switch, default, choices, help).
# They drive parsing, the defaults and --help.
OPTIONS = [
    ("--transport", "lcm|can|batch", "lcm", ("lcm", "can", "batch"),
     "state and commands over LCM, SocketCAN, or in one process\n(batch: rcs-batch, lockstep only; default lcm)"),
    ("--iface", "NAME", "vcan0", None, "CAN interface of --transport can (default vcan0; --vm: vcan0 in the VM)"),
    ("--can", "fd|classic", "fd", ("fd", "classic"), "CAN frame set of firmware/can/rcs.dbc (default fd)"),
    ("--clock", "lockstep|realtime", None, ("lockstep", "realtime"), "override the scenario's clock"),
    ("--vm", None, False, None, "run over vcan0 inside the qemu VM harness (implies --transport can)"),
    ("--set", "KEY=VALUE", [], None, "override a scenario key, repeatable: section.key=value\n"
                                      "(firmware.gain=paper, faults.inject_drop=0.05) or duration_s=S"),
    ("--out", "DIR", None, None, "output folder (default out/runs/SCENARIO-YYYYmmdd-HHMMSS)"),
    ("--build", "DIR", str(ROOT / "build"), None, "build folder with bin/rcs-fw, rcs-sim, rcs-logger (default build/)"),
    ("--no-plots", None, False, None, "no plots (faster)"),
    ("--help", None, False, None, "this text"),
]


class BadInput(Exception):
    pass


def usage():
    lines = ["usage: rcs-run SCENARIO [options]", "", __doc__.split("\n\n", 1)[0], "",
             "  SCENARIO                a name of host/scenarios/ (arm2_pi_sat) or a .toml file"]
    for flag, meta, _default, _choices, text in OPTIONS:
        head = f"  {flag}" + (f" {meta}" if meta else "")
        text = text.replace("\n", "\n" + " " * 26)
        lines.append(f"{head:<26}{text}" if len(head) < 26 else f"{head}\n{'':<26}{text}")
    lines += ["", *__doc__.split("\n\n", 1)[1].split("\n")]
    return "\n".join(lines)


def parse(argv):
    """{option name: value} and the scenario from argv, by the OPTIONS table."""
    table = {flag: (meta, default, choices) for flag, meta, default, choices, _ in OPTIONS}
    opts = {flag[2:].replace("-", "_"): (list(d) if isinstance(d, list) else d) for flag, (_, d, _c) in table.items()}
    positional = []
    it = iter(argv)
    for arg in it:
        flag, eq, inline = arg.partition("=") if arg.startswith("--") else (arg, "", "")
        if not arg.startswith("--") or arg == "--":
            positional.append(arg)
            continue
        if flag not in table:
            raise BadInput(f"unknown option {flag} (see --help)")
        meta, default, choices = table[flag]
        key = flag[2:].replace("-", "_")
        if meta is None:
            if eq:
                raise BadInput(f"{flag} takes no value")
            opts[key] = True
            continue
        value = inline if eq else next(it, None)
        if value is None:
            raise BadInput(f"{flag} needs a value ({meta})")
        if choices and value not in choices:
            raise BadInput(f"bad value '{value}' for {flag}: expected {' or '.join(choices)}")
        if isinstance(default, list):
            opts[key].append(value)
        else:
            opts[key] = value
    if opts["help"]:
        return opts, None
    if len(positional) != 1:
        raise BadInput("give one scenario (see --help)" if not positional else
                       f"one scenario only, got {' '.join(positional)}")
    return opts, positional[0]


def check_transport(opts, explicit, scn=None):
    """Transport options that cannot work are refused before anything starts."""
    if opts["transport"] == "batch":
        if opts["vm"]:
            raise BadInput("--vm runs over CAN: drop --transport batch")
        if scn is not None and scn.clock != "lockstep":
            raise BadInput(f"--transport batch runs the lockstep clock only ({scn.name} is {scn.clock})")
        if scn is not None and scn.section("faults"):
            raise BadInput(f"--transport batch injects no faults ({scn.name} has a [faults] section)")
        return
    if opts["vm"]:
        if "transport" in explicit and opts["transport"] != "can":
            raise BadInput("--vm runs over CAN (vcan0 in the VM): drop --transport lcm")
        if opts["iface"] != VM_IFACE:
            raise BadInput(f"--vm: the VM's interface is {VM_IFACE}, not {opts['iface']}")
        opts["transport"] = "can"
        if not VM.exists() or not shutil.which("qemu-system-x86_64"):
            raise BadInput("--vm needs tests/hil/vm.sh and qemu-system-x86_64 (make deps)")
        return
    if opts["transport"] == "can":
        iface = opts["iface"]
        if not re.fullmatch(r"[A-Za-z0-9_.:-]{1,15}", iface) or not Path(f"/sys/class/net/{iface}").exists():
            hint = ("this kernel has no CAN: use --vm" if not Path("/proc/net/can").exists() else
                    "make a vcan0: sudo modprobe vcan; sudo ip link add dev vcan0 type vcan; sudo ip link set up vcan0")
            raise BadInput(f"no CAN interface {iface} (/sys/class/net/{iface}); {hint}")


def transport_args(opts):
    """(rcs-fw, rcs-sim) options of the transport; the DBC under root for the simulator."""
    if opts["transport"] != "can":
        return [], []
    fw = ["--transport", "can", "--iface", opts["iface"], "--can", opts["can"]]
    return fw, fw + ["--dbc", str(DBC)]


def default_out(scn):
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%d-%H%M%S")
    return ROOT / "out" / "runs" / f"{scn.name}-{stamp}"


# ---------------------------------------------------------------- the run

def run_here(scn, opts, out, timeout_s=None):
    """The run on this host (LCM, the named CAN interface, or one process): scenario.run."""
    timeout_s = timeout_s or 120 + 10 * (scn.duration_s or 4.0)
    if opts["transport"] == "batch":
        return scenario.run_scenario_batch(out / "run.lcmlog", scn, opts["build"], timeout_s=timeout_s)
    fw_x, sim_x = transport_args(opts)
    warn = scenario.check_rmem_max()
    if warn:
        print(f"rcs-run: note: {warn}", file=sys.stderr)
    res = scenario.run_scenario(out / "run.lcmlog", scn, opts["build"], fw_extra=fw_x, sim_extra=sim_x,
                                timeout_s=timeout_s)
    return res


def vm_script(scn, can="fd"):
    """/hil/scenario.sh of a scenario: the shell functions fw and sim that a
    payload in the VM calls, rcs-fw and rcs-sim over vcan0 with everything the
    scenario says (tests/hil/scenario_payload.sh, can_faults_payload.sh)."""
    link = ["--transport", "can", "--iface", VM_IFACE, "--can", can]
    # Under TCG on a busy host the plant can stall for seconds of wall time; a
    # lockstep run ends on the plant's time, so a long timeout only waits it out.
    fw_x = link + (["--lockstep-timeout", "30"] if scn.clock != "realtime" else [])
    return "\n".join(scn.shell_lines(root="/hil", bindir="bin", fw_extra=fw_x,
                                     sim_extra=link + ["--dbc", "/hil/rcs.dbc"])) + "\n"


def vm_files(scn, opts, out):
    """/hil/scenario.sh (the shell functions fw and sim of the scenario over
    vcan0) and vm.sh's command that runs it with tests/hil/scenario_payload.sh."""
    script = out / "scenario.sh"
    script.write_text(vm_script(scn, opts["can"]))
    build = Path(opts["build"])
    # generous: under TCG on a loaded machine a lockstep second takes up to ~50 s
    timeout = int(120 + 80 * (scn.duration_s or 4.0))
    cmd = [str(VM), "run", "--payload", str(VM_PAYLOAD)]
    for prog in ("rcs-fw", "rcs-sim", "rcs-logger"):
        cmd += ["--bin", str(build / "bin" / prog)]
    if shutil.which("candump"):
        cmd += ["--bin", shutil.which("candump")]
    cmd += ["--file", f"{ROOT / 'host/robots'}:/hil/host/robots", "--file", f"{DBC}:/hil/rcs.dbc",
            "--file", f"{script}:/hil/scenario.sh", "--timeout", str(timeout)]
    return cmd, timeout


def _block(text, name):
    m = re.search(name + r"-BEGIN\n(.*?)\n?" + name + "-END", text, re.S)
    return gzip.decompress(base64.b64decode(m.group(1))) if m and m.group(1).strip() else None


def run_vm(scn, opts, out):
    """The run inside the VM (its own process group, stopped with rcs-run);
    the log, candump and stderr come back into out."""
    cmd, timeout = vm_files(scn, opts, out)
    env = dict(os.environ, HIL_CACHE=os.environ.get("HIL_CACHE", str(Path(opts["build"]) / "hil")))
    vm = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                          start_new_session=True)
    try:
        stdout, stderr = vm.communicate(timeout=timeout + 120)
    finally:
        if vm.poll() is None:
            os.killpg(vm.pid, signal.SIGTERM)
            try:
                vm.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(vm.pid, signal.SIGKILL)
                vm.wait()
    (out / "vm.txt").write_text(stdout + stderr)
    log = _block(stdout, "LOG")
    if vm.returncode != 0 or log is None:
        raise scenario.RunError(f"the VM run failed (vm.sh exit {vm.returncode}); its output: {out / 'vm.txt'}")
    (out / "run.lcmlog").write_bytes(log)
    dump = _block(stdout, "CANDUMP")
    if dump is not None:
        (out / "candump.log").write_bytes(dump)
    rc = {k: int(v) for k, v in re.findall(r"^(fw|sim)_rc=(\d+)$", stdout, re.M)}
    fw_err, sim_err = ((_block(stdout, n) or b"").decode(errors="replace") for n in ("FW", "SIM"))
    return {"log": str(out / "run.lcmlog"), "fw_rc": rc.get("fw"), "sim_rc": rc.get("sim"),
            "fw_stderr": fw_err, "sim_stderr": sim_err, "vm_cmd": cmd}


# ---------------------------------------------------------------- analysis

def analyse(scn, log, out, plots=True):
    """(summary dict, printable text) of the run's log; plots into out/plots."""
    import analyze_run
    if scn.robot.startswith("xjoint"):   # xjoint2 and the xjointN files that extend it
        r = analyze_run.analyze_tendon_log(str(log), keep_series=plots)
        text = (f"{scn.name}: {r['controller']} of {r.get('output') or '-'}: {r['outcome']}, max abs e "
                f"{r['max_abs_e_deg']:.3g} deg, tensions {r['min_tension_n']:.1f} .. {r['max_tension_n']:.1f} N, "
                f"final alpha {', '.join(f'{a:.2f}' for a in r['final_alpha_deg'])} deg")
        if plots:
            tendon_plot(r, out / "plots" / f"{scn.name}.png")
    else:
        r = analyze_run.analyze_log(str(log), keep_series=plots, settle_s=scn.settle_s)
        text = analyze_run.format_table([r])
        if plots:
            analyze_run.write_plots([r], str(out / "plots"))
    r.pop("series", None)
    return analyze_run.json_safe(r), text


def tendon_plot(r, path):
    """alpha_1, alpha_2, the output error and the tensions of a tendon run."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    s = r["series"]
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for j in range(s["alpha"].shape[1]):
        ax[0].plot(s["t"], np.degrees(s["alpha"][:, j]), label=f"alpha_{j + 1}")
    if "e" in s:
        ax[0].plot(s["t"], np.degrees(s["e"]), ":", label="output error")
    ax[1].plot(s["t"], s["f"][:, 0], label="f_L")
    ax[1].plot(s["t"], s["f"][:, 1], label="f_R")
    ax[0].set(ylabel="deg", title=f"{r['controller']}: {r['outcome']}")
    ax[1].set(xlabel="t [s]", ylabel="tension [N]")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


# ---------------------------------------------------------------- main

def _interrupt(signum, frame):
    raise KeyboardInterrupt


def main(argv=None, timeout_s=None):
    """rcs-run; timeout_s: the run's (default 120 s + 10 s per plant second)."""
    argv = sys.argv[1:] if argv is None else argv
    try:
        opts, name = parse(argv)
        if opts["help"]:
            print(usage())
            return EXIT_OK
        explicit = {a[2:].split("=")[0].replace("-", "_") for a in argv if a.startswith("--")}
        sets = list(opts["set"]) + ([f"clock={opts['clock']}"] if opts["clock"] else [])
        scn = scenarios.load(name, sets)
        check_transport(opts, explicit, scn)
        for prog in ("rcs-fw", "rcs-sim", "rcs-logger") + (("rcs-batch",) if opts["transport"] == "batch" else ()):
            if not (Path(opts["build"]) / "bin" / prog).exists():
                raise BadInput(f"{Path(opts['build']) / 'bin' / prog} is missing: run `make all`")
        scenarios.check(scn, opts["build"])
    except (BadInput, scenarios.ScenarioError) as e:
        print(f"rcs-run: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = Path(opts["out"]) if opts["out"] else default_out(scn)
    out = out if out.is_absolute() else Path.cwd() / out
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        print(f"rcs-run: cannot make the output folder: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    where = {"lcm": "LCM", "batch": "batch (one process)"}.get(opts["transport"]) or \
        f"CAN {opts['can']} on " + ("the VM's vcan0" if opts["vm"] else opts["iface"])
    print(f"rcs-run: {scn.name} ({scn.robot}, {scn.clock}) over {where}; output in {out}", flush=True)
    # Ctrl-C and SIGTERM stop the run, also where SIGINT came in ignored (a
    # background job of a script): the programs of the run handle it anyway.
    if threading.current_thread() is threading.main_thread():   # not in a campaign's worker thread
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, _interrupt)
    try:
        res = run_vm(scn, opts, out) if opts["vm"] else run_here(scn, opts, out, timeout_s)
    except KeyboardInterrupt:
        print("rcs-run: interrupted; the run's programs are stopped", file=sys.stderr)
        return EXIT_INTERRUPTED
    except scenario.RunError as e:
        print(f"rcs-run: {e}", file=sys.stderr)
        return EXIT_FAILED
    (out / "fw_stderr.txt").write_text(res["fw_stderr"] or "")
    (out / "sim_stderr.txt").write_text(res["sim_stderr"] or "")
    if res["sim_rc"] != 0 or res["fw_rc"] not in (0, 3):
        tail = (res["fw_stderr"] or "").strip().splitlines()[-1:] + (res["sim_stderr"] or "").strip().splitlines()[-1:]
        print(f"rcs-run: the run failed: rcs-fw exit {res['fw_rc']}, rcs-sim exit {res['sim_rc']}"
              + "".join(f"\n  {t}" for t in tail), file=sys.stderr)
        return EXIT_FAILED
    try:
        summary, text = analyse(scn, out / "run.lcmlog", out, plots=not opts["no_plots"])
    except Exception as e:   # noqa: BLE001 (the analysis' own errors, one line)
        print(f"rcs-run: the analysis of {out / 'run.lcmlog'} failed: {e}", file=sys.stderr)
        return EXIT_FAILED
    summary = {"scenario": scn.name, "file": str(scn.path), "sets": opts["set"], "transport": opts["transport"],
               "iface": opts["iface"] if opts["transport"] == "can" else None, "vm": opts["vm"],
               "can": opts["can"] if opts["transport"] == "can" else None,
               "fw_rc": res["fw_rc"], "sim_rc": res["sim_rc"],
               "fw_cmd": res.get("fw_cmd"), "sim_cmd": res.get("sim_cmd"), "analysis": summary}
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(text)
    print(f"rcs-run: wrote {out / 'run.lcmlog'}, {out / 'summary.json'}"
          + ("" if opts["no_plots"] else f", plots in {out / 'plots'}"))
    return EXIT_FAULT if res["fw_rc"] == 3 else EXIT_OK


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:          # before the run started (the run handles its own)
        print("rcs-run: interrupted", file=sys.stderr)
        sys.exit(EXIT_INTERRUPTED)
