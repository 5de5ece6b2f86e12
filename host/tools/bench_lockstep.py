#!/usr/bin/env python3
"""bench_lockstep: the lockstep closed loop's ratio to real time, over LCM
(rcs-fw, rcs-sim and rcs-logger, three processes) and in batch (rcs-batch,
one process, the same log written), for the arm2 and the Puma 560 scenarios
of `make run`; medians of a few repeats, with the per-tick cost breakdown.
The arm2 has a second row at one RK4 sub-step (plant.substeps=1), which
keeps arm2_pi_sat's figures within 9e-12 rad of the robot file's ten.

The ratio is plant time over the loop's wall time: over LCM from the
logger's receive stamps of the first and the last ARM_STATE, in batch from
rcs-batch --time (its loop, set-up excluded, no clock reads inside it; 3 runs
per repeat, each takes tens of ms). The breakdown is rcs-batch --profile's,
whose clock reads make its ticks about 0.3 us longer
(the firmware's tick with its messages, the plant's step, the state out
and the command in, both encoded, logged and decoded; "(log)" is the part of
them spent writing the log); over LCM the rest of a
tick, LCM's per-tick time less the batch's, is the transport (syscalls,
LCM's receive thread, the logger, the scheduler). "batch w/o plant" is the
ratio the batch would give if the plant step cost nothing: the ceiling of
the transport and the firmware. "(CPU)" is the batch's
ratio on its CPU time (what a core of its own would give; the wall-time
ratio also counts the time the process waited for a shared core). The
process's whole wall time, start-up included, is given too. Figures on a shared machine are
noisy: reported, never asserted. Writes OUT/bench/lockstep.json.

Exit: 0, 1 a run failed, 2 bad input."""
import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python" / "rcs"))
import scenario  # noqa: E402
import scenarios  # noqa: E402
from lcmlog import LogReader  # noqa: E402

SCENARIOS = {"arm2": "arm2_pi_sat", "puma560": "puma560_pi_sat"}
# Further rows per robot: (label, overrides). arm2_pi_sat at one RK4 sub-step
# stays within 9e-12 rad of its figures at the robot file's ten
# (docs/integrator.md); the robot file keeps ten for the chattering scenarios.
EXTRA_CASES = {"arm2": [("arm2_pi_sat rk4x1", ("plant.substeps=1",))]}
PARTS = ("fw_tick", "plant_step", "state_out", "command_in")


def lcm_run(scn, build, log, spin_us=0):
    """One LCM lockstep run: {ticks, loop_s, ratio, process_s}; spin_us: both
    programs' --spin-us (busy polling before each wait)."""
    spin = ["--spin-us", str(spin_us)] if spin_us else []
    t0 = time.monotonic()
    res = scenario.run_scenario(log, scn, build, fw_extra=spin, sim_extra=spin)
    process_s = time.monotonic() - t0
    if res["sim_rc"] != 0 or res["fw_rc"] != 0:
        raise RuntimeError(f"{scn.name} over LCM failed: rcs-fw {res['fw_rc']}, rcs-sim {res['sim_rc']}")
    stamps = [ev.timestamp_us for ev in LogReader(str(log)) if ev.channel == "ARM_STATE"]
    loop_s = (stamps[-1] - stamps[0]) * 1e-6
    ticks = len(stamps) - 1
    plant_s = ticks * 1e-3
    return {"ticks": ticks, "loop_s": loop_s, "ratio": plant_s / loop_s, "process_s": process_s,
            "per_tick_us": loop_s / ticks * 1e6}


def batch_once(scn, build, log, flag):
    """One rcs-batch run with --time or --profile: (its JSON line, the process's wall time)."""
    kw = scn.run_kwargs()
    cmd = scenario.batch_command(log, scn.fw_args(), scn.sim_args(), build, kw.get("duration_s", 4.0), kw["clock"],
                                 kw["robot"])
    cmd.insert(1, flag)
    t0 = time.monotonic()
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    process_s = time.monotonic() - t0
    if p.returncode != 0:
        raise RuntimeError(f"{scn.name} in batch failed (exit {p.returncode}): {p.stderr.strip().splitlines()[-1:]}")
    return json.loads(p.stdout.strip().splitlines()[-1]), process_s


def batch_run(scn, build, log, timed=3):
    """The median of `timed` rcs-batch --time runs (ratio, loop) and one --profile run (breakdown)."""
    runs = [batch_once(scn, build, log, "--time") for _ in range(timed)]
    prof, _ = batch_once(scn, build, log, "--profile")
    med = lambda f: statistics.median(f(r, t) for r, t in runs)  # noqa: E731
    return {"ticks": runs[0][0]["ticks"], "loop_s": med(lambda r, t: r["wall_s"]),
            "ratio": med(lambda r, t: r["ratio_real_time"]), "process_s": med(lambda r, t: t),
            "ratio_cpu": med(lambda r, t: r["ratio_real_time_cpu"]),
            "per_tick_us": med(lambda r, t: r["per_tick_us"]["total"]),
            "parts_us": {k: prof["per_tick_us"][k] for k in PARTS + ("log_write", "total")}}


def median_of(runs, key):
    return statistics.median(r[key] for r in runs)


def bench(build, out, repeats=3, robots=("arm2", "puma560"), sets=(), progress=print, json_path=None, spin_us=200):
    """{robot: {"lcm": {..}, "lcm_spin": {..}, "batch": {..}}} of medians;
    written to out/bench/lockstep.json. lcm_spin: over LCM with --spin-us
    spin_us on both programs (0: not run)."""
    result = {}
    cases = []
    for robot in robots:
        cases.append((robot, SCENARIOS[robot], tuple(sets)))
        if not sets:  # the extra rows only beside the scenarios as they are
            cases += [(label, SCENARIOS[robot], extra) for label, extra in EXTRA_CASES.get(robot, [])]
    with tempfile.TemporaryDirectory() as tmp:
        for key, name, case_sets in cases:
            robot = key.replace(" ", "_")
            scn = scenarios.load(name, case_sets)
            label = key if " " in key else scn.name
            progress(f"[bench] lockstep {label}: {repeats} runs over LCM"
                     + (f", {repeats} over LCM with --spin-us {spin_us}" if spin_us else "") + f", {repeats} in batch ...")
            lcm = [lcm_run(scn, build, Path(tmp) / f"{robot}_lcm{i}.lcmlog") for i in range(repeats)]
            spun = [lcm_run(scn, build, Path(tmp) / f"{robot}_spin{i}.lcmlog", spin_us)
                    for i in range(repeats if spin_us else 0)]
            bat = [batch_run(scn, build, Path(tmp) / f"{robot}_batch{i}.lcmlog") for i in range(repeats)]
            parts = {k: statistics.median(r["parts_us"][k] for r in bat) for k in PARTS + ("log_write", "total")}
            b = {k: median_of(bat, k) for k in ("ratio", "ratio_cpu", "per_tick_us", "loop_s", "process_s")}
            # what the batch allows beside the plant: the ratio if the plant step cost nothing
            b["ratio_without_plant"] = 1e3 / (parts["total"] - parts["plant_step"])
            m = {k: median_of(lcm, k) for k in ("ratio", "per_tick_us", "loop_s", "process_s")}
            m["transport_us"] = m["per_tick_us"] - b["per_tick_us"]
            sp = {k: median_of(spun, k) for k in ("ratio", "per_tick_us", "loop_s", "process_s")} if spun else None
            result[key] = {"scenario": label, "sets": list(case_sets), "ticks": lcm[0]["ticks"], "repeats": repeats,
                             "lcm": m, "lcm_spin": sp and dict(sp, spin_us=spin_us), "batch": dict(b, parts_us=parts),
                             "runs": {"lcm": lcm, "lcm_spin": spun, "batch": bat}}
    path = Path(json_path) if json_path else Path(out) / "bench" / "lockstep.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=1) + "\n")
    progress(table(result))
    progress(f"[bench] wrote {path}")
    return result


def table(result):
    lines = ["lockstep ratio to real time (median of repeats; per tick in us; LCM spin: both programs with "
             "--spin-us, busy polling):",
             f"  {'scenario':<20}{'LCM':>8}{'LCM spin':>10}{'batch':>8}{'(CPU)':>9}   {'plant step':>10}{'fw tick':>9}"
             f"{'state out':>10}{'cmd in':>8}{'(log)':>7}{'batch':>8}{'LCM':>8}{'transport':>10}{'batch w/o plant':>17}"]
    for r in result.values():
        p = r["batch"]["parts_us"]
        spin = f"{r['lcm_spin']['ratio']:>9.1f}x" if r.get("lcm_spin") else f"{'-':>10}"
        lines.append(f"  {r['scenario']:<20}{r['lcm']['ratio']:>7.1f}x{spin}{r['batch']['ratio']:>7.1f}x"
                     f"{r['batch']['ratio_cpu']:>8.1f}x   "
                     f"{p['plant_step']:>10.2f}{p['fw_tick']:>9.2f}{p['state_out']:>10.2f}{p['command_in']:>8.2f}{p['log_write']:>7.2f}"
                     f"{r['batch']['per_tick_us']:>8.2f}{r['lcm']['per_tick_us']:>8.2f}{r['lcm']['transport_us']:>10.2f}"
                     f"{r['batch']['ratio_without_plant']:>16.1f}x")
    lines.append("  (transport: LCM's per-tick time less the batch's; process wall time with start-up: "
                 + ", ".join(f"{r['scenario']} LCM {r['lcm']['process_s']:.2f} s, batch {r['batch']['process_s']:.2f} s"
                             for r in result.values()) + ")")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="bench_lockstep", description=__doc__.split("\n\n")[0],
                                 epilog=__doc__.split("\n\n", 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=str(scenario.ROOT / "build"), help="build folder (default build/)")
    ap.add_argument("--out", default=str(scenario.ROOT / "out"), help="output folder (default out/)")
    ap.add_argument("--repeats", type=int, default=3, help="runs per robot and transport (default 3)")
    ap.add_argument("--robot", choices=sorted(SCENARIOS), action="append", help="one robot only (repeatable)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a scenario key for both transports (rcs-run --set), e.g. plant.substeps=2")
    ap.add_argument("--json", metavar="FILE", help="write the figures here (default OUT/bench/lockstep.json)")
    ap.add_argument("--spin-us", type=int, default=200, metavar="US",
                    help="the LCM spin column: rcs-fw and rcs-sim with --spin-us US (default 200; 0: not run)")
    a = ap.parse_args(argv)
    if a.repeats < 1:
        ap.error("--repeats must be at least 1")
    if not 0 <= a.spin_us <= 1000000:
        ap.error("--spin-us must be in [0, 1000000]")
    for exe in ("rcs-fw", "rcs-sim", "rcs-logger", "rcs-batch"):
        if not (Path(a.build) / "bin" / exe).exists():
            print(f"bench_lockstep: {Path(a.build) / 'bin' / exe} is missing: run `make all`", file=sys.stderr)
            return 2
    try:
        bench(a.build, a.out, a.repeats, tuple(a.robot or SCENARIOS), a.set, json_path=a.json, spin_us=a.spin_us)
    except scenarios.ScenarioError as e:
        print(f"bench_lockstep: {e}", file=sys.stderr)
        return 2
    except (RuntimeError, scenario.RunError) as e:
        print(f"bench_lockstep: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
