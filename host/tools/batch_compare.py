#!/usr/bin/env python3
"""batch_compare SCENARIO...: each scenario run twice, over LCM (rcs-fw and
rcs-sim, lockstep) and in one process (rcs-batch), and the two logs compared:
the per-tick messages byte for byte (ARM_STATE, ARM_TRUTH, the commands and
setpoints, in order), and the figures of host/tools/analyze_run.py.

What may differ, and why: the figures of wall time (CTRL_STATUS wall_us,
compute_* and period_*, analyze_run's timing), and how often rcs-fw announced
itself before its first state (CTRL_CONFIG, CTRL_STATUS every 100 ms of wall
time while it waits; their seq follows) and, with lcm-logger, rcs-run's LOGGER_PROBE: the log's
event counts (log_info).

Exit: 0 all equal, 1 a scenario differs or a run failed, 2 bad input."""
import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python" / "rcs"))
import scenario  # noqa: E402
import scenarios  # noqa: E402
from lcmlog import LogReader  # noqa: E402

TICK_CHANNELS = ("ARM_STATE", "ARM_TRUTH", "ARM_COMMAND", "ARM_SETPOINT", "TENDON_COMMAND", "TENDON_SETPOINT")
# Figures of wall time or of the start-up handshake (see the module's text).
WALL_KEYS = {"log", "log_info", "timing"}
WALL_STATUS_KEYS = ("seq", "wall_us", "compute_", "period_err_")


def tick_messages(log):
    """{channel: [payload bytes, ..]} of the per-tick channels, in log order."""
    out = {ch: [] for ch in TICK_CHANNELS}
    for ev in LogReader(str(log)):
        if ev.channel in out:
            out[ev.channel].append(bytes(ev.data))
    return out


def figures(scn, log):
    """analyze_run's figures of a log, without those of wall time."""
    import analyze_run
    r = (analyze_run.analyze_tendon_log(str(log)) if scn.robot == "xjoint2" else
         analyze_run.analyze_log(str(log), settle_s=scn.settle_s))
    r = analyze_run.json_safe({k: v for k, v in r.items() if k not in WALL_KEYS and k != "series"})
    if isinstance(r.get("controller_status"), dict):
        r["controller_status"] = {k: v for k, v in r["controller_status"].items()
                                  if not k.startswith(WALL_STATUS_KEYS)}
    return r


def differences(a, b, path=""):
    """The paths where two JSON-like values differ (NaN equals NaN)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return [d for k in sorted(set(a) | set(b)) for d in differences(a.get(k), b.get(k), f"{path}.{k}")]
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, f"{path}[{i}]")]
    same = a == b or (isinstance(a, float) and isinstance(b, float) and a != a and b != b)
    return [] if same else [f"{path.lstrip('.')}: {a!r} vs {b!r}"]


def compare(name, build, work, overrides=()):
    """One scenario over LCM and in batch: {"scenario", "ticks", "equal", "diffs", "lcm_s", "batch_s"}."""
    scn = scenarios.load(name, overrides)
    logs, wall = {}, {}
    for how, runner in (("lcm", scenario.run_scenario), ("batch", scenario.run_scenario_batch)):
        logs[how] = Path(work) / f"{scn.name}_{how}.lcmlog"
        t0 = time.monotonic()
        res = runner(logs[how], scn, build)
        wall[how] = time.monotonic() - t0
        if res["sim_rc"] != 0 or res["fw_rc"] not in (0, 3):
            raise scenario.RunError(f"{name} over {how}: rcs-fw exit {res['fw_rc']}, rcs-sim exit {res['sim_rc']}: "
                                    f"{(res['fw_stderr'] + res['sim_stderr']).strip().splitlines()[-1:]}")
    m = {how: tick_messages(log) for how, log in logs.items()}
    diffs = [f"{ch}: {len(m['lcm'][ch])} vs {len(m['batch'][ch])} messages, "
             f"{sum(x != y for x, y in zip(m['lcm'][ch], m['batch'][ch]))} differ"
             for ch in TICK_CHANNELS if m["lcm"][ch] != m["batch"][ch]]
    diffs += differences(figures(scn, logs["lcm"]), figures(scn, logs["batch"]))
    return {"scenario": scn.name, "ticks": len(m["lcm"]["ARM_STATE"]), "equal": not diffs, "diffs": diffs,
            "lcm_s": wall["lcm"], "batch_s": wall["batch"]}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="batch_compare", description=__doc__.split("\n\n")[0],
                                 epilog=__doc__.split("\n\n", 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenarios", nargs="+", metavar="SCENARIO", help="names of host/scenarios/ or .toml files")
    ap.add_argument("--build", default=str(scenario.ROOT / "build"), help="build folder (default build/)")
    ap.add_argument("--keep", metavar="DIR", help="keep the logs in DIR (default: a temporary folder)")
    a = ap.parse_args(argv)
    for exe in ("rcs-fw", "rcs-sim", "rcs-batch", "rcs-logger"):
        if not (Path(a.build) / "bin" / exe).exists():
            print(f"batch_compare: {Path(a.build) / 'bin' / exe} is missing: run `make all`", file=sys.stderr)
            return 2
    try:
        scns = [scenarios.load(s) for s in a.scenarios]
    except scenarios.ScenarioError as e:
        print(f"batch_compare: {e}", file=sys.stderr)
        return 2
    bad = [s.name for s in scns if s.clock != "lockstep" or s.section("faults")]
    if bad:
        print(f"batch_compare: batch runs lockstep scenarios without faults, not {', '.join(bad)}", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(a.keep or tmp)
        work.mkdir(parents=True, exist_ok=True)
        ok = True
        for s in a.scenarios:
            try:
                r = compare(s, a.build, work)
            except scenario.RunError as e:
                print(f"batch_compare: {e}", file=sys.stderr)
                ok = False
                continue
            ok &= r["equal"]
            print(f"{r['scenario']:<24} {r['ticks']:>6} ticks  {'equal' if r['equal'] else 'DIFFERENT'}  "
                  f"(LCM {r['lcm_s']:.2f} s, batch {r['batch_s']:.2f} s)", flush=True)
            for d in r["diffs"][:10]:
                print(f"    {d}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
