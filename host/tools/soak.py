#!/usr/bin/python3
"""Real-time soak (`make soak`): the 2-link arm's PI-sat run over LCM
with the firmware and the simulator both on their own 1 kHz clocks for
SOAK_SECONDS (default 600), the firmware asking for SCHED_FIFO 80 and mlockall
(--rt; --cpu N pins it) and the simulator started under SCHED_FIFO 70 where
allowed; what was granted is reported. Overruns are counted, not a fault
(--overrun-budget -1): the soak measures the distribution. Reports the distribution of the
period error (wake-up lateness against the absolute deadline) and of the
compute time per tick (p50, p99, p99.9, max), the overruns and the link
quality, as a text table, OUT/soak.json and OUT/soak_period_error.png.

    /usr/bin/python3 host/tools/soak.py --build build --seconds 600 --out out/soak

No lcm-logger: a 10-minute log would be gigabytes; the firmware writes its
histograms (1 us bins) at exit (rcs-fw --timing-out). Stdlib + matplotlib."""
import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import lcmnet  # noqa: E402
import scenario  # noqa: E402
import scenarios  # noqa: E402


SIM_RT_PRIORITY = 70          # below the firmware's 80
# The scenario of the soak, at the realtime clock (host/scenarios).
SCENARIO = "arm2_pi_sat"


def machine():
    cpu = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cpus": os.cpu_count(), "kernel": platform.release(),
            "preempt": _preempt(), "loadavg_start": list(os.getloadavg())}


def _preempt():
    try:
        v = subprocess.run(["uname", "-v"], capture_output=True, text=True).stdout
        return "PREEMPT_RT" if "PREEMPT_RT" in v else "PREEMPT" if "PREEMPT" in v else "none"
    except OSError:
        return "?"


def hist_quantile(bins, p):
    """Upper edge of the 1 us bin holding quantile p (as the firmware's fw_hist_quantile)."""
    total = sum(c for _, c in bins)
    acc = 0
    for b, c in bins:
        acc += c
        if acc >= p * total:
            return b + 1
    return bins[-1][0] + 1 if bins else 0


def plot(result, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for a, key, title in ((ax[0], "period_err_us", "period error (wake-up lateness)"),
                          (ax[1], "compute_us", "compute time per tick")):
        h = result[key]
        xs = [b for b, _ in h["bins"]]
        ys = [c for _, c in h["bins"]]
        a.bar(xs, ys, width=1.0, align="edge", color="tab:blue")
        a.set_yscale("log")
        a.set_xlabel("us (1 us bins; the last bin holds everything from 5000 us on)")
        a.set_ylabel("ticks")
        for q, style in (("p50", ":"), ("p99", "--"), ("p999", "-.")):
            a.axvline(h[q], color="tab:red", linestyle=style, label=f"{q} {h[q]:g} us")
        a.axvline(h["max"], color="k", linestyle="-", label=f"max {h['max']:.0f} us")
        a.set_title(title)
        a.legend(fontsize=8)
        hi = max(h["max"], h["p999"]) * 1.1 + 5
        a.set_xlim(0, min(hi, 5001))
    fig.suptitle(f"rcs-fw soak: {result['seconds']:g} s, {result['ticks']} ticks, {result['overruns']} overruns, "
                 f"rt: {result['rt']}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def table(r):
    fault = f" ({r['fault_reason']} at tick {r['fault_tick']})" if r["fault_reason"] else ""
    rows = [f"rcs-fw real-time soak, {r['seconds']:g} s ({r['ticks']} ticks at {r['period_us']} us), "
            f"{r['machine']['cpus']} CPUs {r['machine']['cpu']}, kernel {r['machine']['kernel']} "
            f"(preemption: {r['machine']['preempt']})",
            f"rt: firmware {r['rt']}; simulator {r['sim_rt']}",
            f"load average at start {r['machine']['loadavg_start'][0]:.2f}, at end {r['machine']['loadavg_end'][0]:.2f} "
            "(shared machine: other jobs ran meanwhile)",
            "",
            "| figure | p50 | p99 | p99.9 | max |",
            "|---|---|---|---|---|"]
    for key, name in (("period_err_us", "period error (us)"), ("compute_us", "compute time (us)")):
        h = r[key]
        rows.append(f"| {name} | {h['p50']:g} | {h['p99']:g} | {h['p999']:g} | {h['max']:.1f} |")
    rows += ["",
             f"overruns (a deadline missed by >= 1 period, skipped to the next): {r['overruns']} "
             f"({r['overruns'] / max(r['ticks'], 1) * 1e6:.1f} per million ticks)",
             f"link quality: {r['link_quality_run']:.5f} of the ticks had a fresh state (last 1000 ticks: "
             f"{r['link_quality_last_window']:.3f}); {r['bridged_ticks']} bridged",
             f"final state: {r['state']}{fault}; "
             f"simulator exit {r['sim_rc']}, firmware exit {r['fw_rc']}"]
    return "\n".join(rows)


def run(build, seconds, out, rt=True, cpu=None):
    build = Path(build) if Path(build).is_absolute() else scenario.ROOT / build
    out = Path(out) if Path(out).is_absolute() else scenario.ROOT / out
    out.mkdir(parents=True, exist_ok=True)
    timing = out / "fw_timing.json"
    if timing.exists():
        timing.unlink()
    url = scenario.lcm_url()
    scn = scenarios.load(SCENARIO)
    robot = scn.robot_file()
    info = machine()
    fw_cmd = [str(build / "bin/rcs-fw"), "--robot", robot, "--clock", "realtime", "--duration", str(seconds),
              "--lcm-url", url, "--timing-out", str(timing)] + scn.fw_args()
    # the soak measures the distribution: overruns are counted, not a fault
    fw_cmd += ["--overrun-budget", "-1"]
    if rt:
        fw_cmd.append("--rt")
    if cpu is not None:
        fw_cmd += ["--cpu", str(cpu)]
    sim_cmd = [str(build / "bin/rcs-sim"), "--robot", robot, "--clock", "realtime", "--duration", str(seconds),
               "--lcm-url", url] + scn.sim_args()
    listener = lcmnet.Peer(url)
    fw = subprocess.Popen(fw_cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    scenario.wait_announced(listener, fw)
    t0 = time.monotonic()
    sim_rt = {"asked": rt}

    def sim_fifo():                     # the plant must not starve either (child side)
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(SIM_RT_PRIORITY))
        except (OSError, AttributeError):
            pass
    sim = subprocess.Popen(sim_cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                           preexec_fn=sim_fifo if rt else None)
    try:
        sim_rt["granted"] = os.sched_getscheduler(sim.pid) == os.SCHED_FIFO
    except OSError:
        sim_rt["granted"] = False
    _, sim_err = sim.communicate(timeout=seconds + 120)
    _, fw_err = fw.communicate(timeout=60)
    wall = time.monotonic() - t0
    info["loadavg_end"] = list(os.getloadavg())
    if not timing.exists():
        raise SystemExit(f"soak: the firmware wrote no {timing} (exit {fw.returncode}):\n{fw_err}{sim_err}")
    r = json.loads(timing.read_text())
    r["sim_rt"] = (f"SCHED_FIFO {SIM_RT_PRIORITY} " + ("granted" if sim_rt.get("granted") else "denied")
                   if rt else "not requested")
    r.update(seconds=seconds, wall_s=wall, machine=info, fw_rc=fw.returncode, sim_rc=sim.returncode,
             fw_cmd=fw_cmd, sim_cmd=sim_cmd, fw_stderr=fw_err.strip().splitlines()[-3:])
    (out / "soak.json").write_text(json.dumps(r, indent=1) + "\n")
    text = table(r)
    (out / "soak.txt").write_text(text + "\n")
    try:
        plot(r, out / "soak_period_error.png")
    except ImportError as e:
        print(f"soak: no plot ({e})", file=sys.stderr)
    return r, text


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--seconds", type=float, default=600.0)
    ap.add_argument("--out", default="out/soak")
    ap.add_argument("--no-rt", action="store_true", help="do not ask for SCHED_FIFO/mlockall")
    ap.add_argument("--cpu", type=int, default=None, help="pin the firmware to this CPU")
    a = ap.parse_args(argv)
    r, text = run(a.build, a.seconds, a.out, rt=not a.no_rt, cpu=a.cpu)
    print(text)
    print(f"soak: {Path(a.out) / 'soak.json'}, {Path(a.out) / 'soak_period_error.png'}")
    return 0 if r["fw_rc"] == 0 and r["sim_rc"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
