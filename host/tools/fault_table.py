#!/usr/bin/env python3
"""Prints the fault matrix ($RCS_BUILD/fault_matrix.json, written by
tests/integration/test_fault_matrix.py over LCM and
tests/hil/test_hil_fault_matrix.py over CAN in the VM) as a Markdown table:
one row per fault, one column per robot and transport.

    /usr/bin/python3 host/tools/fault_table.py [build/fault_matrix.json]
"""
import argparse
import json
import math
import sys
from pathlib import Path

ROBOTS = (("arm2", "arm2 smc_pi_sat"), ("puma560", "Puma 560 smc_pi_sat"), ("xjoint2", "tendon_ctc alpha_2"))
FAULTS = (("clean", "clean"), ("drop5", "drop 5 %"), ("duplicate5", "duplicate 5 %"), ("reorder5", "reorder 5 %"),
          ("delay1", "delay 1 tick"), ("delay3", "delay 3 ticks"), ("freeze", "frozen encoder"),
          ("nan", "NaN burst (5)"), ("payload_step", "payload step"), ("silence", "silence 100 ms"),
          ("bus_off", "bus-off, 100 ms"))


def fig(r):
    v = r["figure"]
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.2f} deg" if r["robot"].startswith("xjoint") else f"{v:.2e}"


def cell(r):
    if r is None:
        return "-"
    if r["fault"] == "clean":
        return fig(r)
    out = r["outcome"]
    if out.startswith("fault:"):
        t = r["ticks_to_fault"]
        return f"{out[6:]}, {t} ticks" if t is not None else out[6:]
    ratio = r["ratio_to_clean"]
    s = f"tracking ({ratio:.2f}x)" if ratio is not None else "tracking"
    if r["fault"] in ("duplicate5", "reorder5") and r.get("states_rejected"):
        s += f", {r['states_rejected']} rejected"
    if r["expect"] == "degrades":
        s = s.replace("tracking", "degrades")
    return s


def table(rows):
    by = {(r["robot"], r["fault"], r["transport"]): r for r in rows}
    cols = [(robot, t) for robot, _ in ROBOTS for t in ("lcm", "can")
            if any(k[0] == robot and k[2] == t for k in by)]
    names = dict(ROBOTS)
    lines = ["| fault | " + " | ".join(f"{names[r]}, {'LCM' if t == 'lcm' else 'CAN FD (VM)'}" for r, t in cols) + " |",
             "|---|" + "---|" * len(cols)]
    for f, label in FAULTS:
        if not any(k[1] == f for k in by):
            continue
        lines.append(f"| {label} | " + " | ".join(cell(by.get((r, f, t))) for r, t in cols) + " |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("json", nargs="?", default="build/fault_matrix.json", help="fault_matrix.json (default: %(default)s)")
    a = ap.parse_args(argv)
    p = Path(a.json)
    if not p.exists():
        print(f"fault_table: {p} not found (run tests/integration/test_fault_matrix.py first)", file=sys.stderr)
        return 1
    try:
        rows = json.loads(p.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        print(f"fault_table: {p}: not a fault matrix: {e}", file=sys.stderr)
        return 1
    need = {"robot", "fault", "transport", "outcome", "figure", "ratio_to_clean", "ticks_to_fault", "expect"}
    if not isinstance(rows, list) or not all(isinstance(r, dict) and need <= r.keys() for r in rows):
        print(f"fault_table: {p}: not a fault matrix (a list of rows with {', '.join(sorted(need))})", file=sys.stderr)
        return 1
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
