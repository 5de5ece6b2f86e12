#!/usr/bin/env python3
"""Budgets of the firmware image on QEMU's MPS2 boards (make mcu-budgets): each
robot's scenario (host/tools/scenario.py) with rcs-mcu over the DBC's CAN FD
frames, lockstep, under -icount shift=0 on the Cortex-M7 (mps2-an500) and the
Cortex-M4F (mps2-an386, doubles in software); instructions per tick of the law
and of the codec, the stack high-water by painting against the static bound,
flash and RAM. Prints the Markdown table of docs/mcu.md and writes the figures
as JSON (--json)."""
import argparse
import json
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host" / "tools"))
import mcu_budget  # noqa: E402
import scenario  # noqa: E402

MACHINES = {"m7": ("mps2-an500", "Cortex-M7, FPv5 double"), "m4": ("mps2-an386", "Cortex-M4F, FPv4 single (doubles in software)")}
RUNS = {"arm2": lambda log, b, p: scenario.run_arm2_paper(log, "smc_pi_sat", "feasible", build=b, fw_cmd_prefix=p, timeout_s=900),
        "puma560": lambda log, b, p: scenario.run_puma(log, "smc_pi_sat", build=b, fw_cmd_prefix=p, timeout_s=900),
        "xjoint2": lambda log, b, p: scenario.run_tendon(log, "alpha2", build=b, fw_cmd_prefix=p, timeout_s=900)}
BUDGETS = json.loads((ROOT / "tests/mcu/budgets.json").read_text())


def measure(build, variant, robot, tmp):
    machine = MACHINES[variant][0]
    scenario.ANNOUNCE_TIMEOUT_S = 600.0      # the M4F's boot: the gain design in software doubles
    rep = Path(tmp) / f"{variant}_{robot}.json"
    prefix = [str(build / "bin/rcs-mcu"), "--image", str(build / "mcu" / variant / "rcs-fw-mcu.elf"),
              "--machine", machine, "--mcu-report", str(rep), "--quiet"]
    res = RUNS[robot](Path(tmp) / f"{variant}_{robot}.lcmlog", build, prefix)
    if res["fw_rc"] != 0 or res["sim_rc"] != 0:
        raise SystemExit(f"mcu-budgets: {variant} {robot} failed: {res['fw_stderr'][-500:]} {res['sim_stderr'][-300:]}")
    r = json.loads(rep.read_text())
    return dict(mcu_budget.tick_figures(r), ticks=r["ticks"], max_rel_diff=r["max_rel_diff"],
                bit_equal=r["commands_bit_equal"], compared=r["commands_compared"],
                ticks_per_wall_s=r["ticks_per_wall_s"])


def static_bound(build, variant):
    obj = build / "mcu" / variant / "obj"
    frames, _ = mcu_budget.call_graph(obj)
    loop, path, ext = mcu_budget.stack_bound(obj, "firmware/mcu/main.c:run", BUDGETS["external_call_stack_bytes"])
    return loop + frames["firmware/mcu/startup.c:start"] + frames["fw_mcu_main"], path, ext


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=str(ROOT / "build"))
    ap.add_argument("--variants", default="m7,m4", help="m7, m4 or both (default m7,m4)")
    ap.add_argument("--json", default=None, help="write the figures here")
    a = ap.parse_args()
    build = Path(a.build).resolve()
    rows, out = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for variant in a.variants.split(","):
            if variant not in MACHINES:
                ap.error(f"unknown variant {variant} (m7 or m4)")
            bound, path, ext = static_bound(build, variant)
            sec = mcu_budget.sections(build / "mcu" / variant / "rcs-fw-mcu.elf")
            out[variant] = {"static_stack_bound_bytes": bound, "stack_path": path, "external_calls": ext, **sec, "robots": {}}
            for robot in RUNS:
                m = measure(build, variant, robot, tmp)
                out[variant]["robots"][robot] = m
                rows.append((variant, robot, m, bound, sec))
    print("| board | robot | law instr/tick | codec instr/tick | total | max | % of 1 ms at 400 MHz (M7) / 168 MHz (M4) "
          "| stack painted / static bound (B) | flash / RAM (B) | commands bit-equal to x86, max rel diff | lockstep ticks/s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for variant, robot, m, bound, sec in rows:
        mhz = 400 if variant == "m7" else 168
        pct = 100.0 * m["tick_instructions"] / (mhz * 1000.0)
        print(f"| {MACHINES[variant][0]} | {robot} | {m['law_instructions']:.0f} | {m['codec_instructions']:.0f} | "
              f"{m['tick_instructions']:.0f} | {m['tick_instructions_max']:.0f} | {pct:.1f} % | {m['stack_used_bytes']} / {bound} | "
              f"{sec['flash_bytes']} / {sec['ram_bytes']} | {m['bit_equal']} of {m['compared']}, {m['max_rel_diff']:.1e} | "
              f"{m['ticks_per_wall_s']:.0f} |")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
