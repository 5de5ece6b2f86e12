#!/usr/bin/env python3
"""The table and figure of the tendon paper's Section 6 in simulation: the
table of `rcs-campaign tendon_section6` (campaign.csv) against the zeros of
`rcs-tendon zeros` for n = 2..6. Prints one markdown table per error bound
(docs/tendon.md) and, with --png, draws them as a grid (green: tracks, red: a
fault, orange: no fault but not tracking; the zeros' verdict in each cell).

usage: tendon_section6.py CAMPAIGN_CSV [--png FILE] [--build DIR]
Exit status: 0, 2 bad input (a missing or malformed table), 4 rcs-tendon failed."""
import argparse
import csv
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
NS = range(2, 7)
OUTPUTS = ["alpha1", "alpha2", "alpha3", "alpha4", "alpha5", "alpha6", "gamma"]


def zeros(build, n):
    """{output: True if minimum phase} of rcs-tendon zeros for xjointN.robot."""
    cmd = [str(build / "bin" / "rcs-tendon"), "zeros", "--robot", str(ROOT / f"host/robots/xjoint{n}.robot"),
           "--n", str(n), "--json"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(print(f"tendon_section6: rcs-tendon zeros --n {n} failed: {p.stderr.strip()}", file=sys.stderr) or 4)
    return {o["output"].replace("_", ""): all(z[0] < 0 for z in o["zeros_fL"] + o["zeros_fR"])
            for o in json.loads(p.stdout)["rows"][0]["outputs"]}


def cells(path):
    """{(n, output, e_max_deg): (verdict, text)}; verdict tracks | fault | stuck."""
    out = {}
    try:
        rows = list(csv.DictReader(open(path)))
        for r in rows:
            ov = json.loads(r["overrides"])
            if r["status"] not in ("ok", "fault"):
                continue
            key = (int(ov["robot"].removeprefix("xjoint")), ov["firmware.output"], ov.get("firmware.e_max_deg", 30))
            e, pin, tf = float(r["max_abs_e_deg"]), r["t_first_pin_s"], r["t_fault_s"]
            if r["outcome"].startswith("fault:"):
                out[key] = ("fault", f"{r['outcome'][6:]} at {float(tf):.3f} s")
            elif pin:
                out[key] = ("stuck", f"no fault, e {e:.1f}, pinned from {float(pin):.3f} s")
            else:
                out[key] = ("tracks", f"tracks, e {e:.2f}")
    except (OSError, KeyError, ValueError) as e:
        sys.exit(print(f"tendon_section6: {path}: {e}", file=sys.stderr) or 2)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("csv")
    ap.add_argument("--png")
    ap.add_argument("--build", default=str(ROOT / "build"))
    a = ap.parse_args()
    c = cells(a.csv)
    mp = {n: zeros(Path(a.build), n) for n in NS}
    bounds = sorted({k[2] for k in c}, reverse=True)
    agree = total = 0
    for em in bounds:
        print(f"\nerror bound {em:g} deg:\n")
        print("| n | " + " | ".join(o.replace("alpha", "alpha_") for o in OUTPUTS) + " |")
        print("|---" * (len(OUTPUTS) + 1) + "|")
        for n in NS:
            row = []
            for o in OUTPUTS:
                if o not in mp[n] or (n, o, em) not in c:
                    row.append("-")
                    continue
                verdict, text = c[n, o, em]
                total += 1
                agree += (verdict == "tracks") == mp[n][o]
                row.append(f"{'**MP**' if mp[n][o] else 'NMP'}: {text}")
            print(f"| {n} | " + " | ".join(row) + " |")
    print(f"\n{agree} of {total} runs: tracking if and only if minimum phase")
    if a.png:
        draw(a.png, c, mp, bounds)


def draw(png, c, mp, bounds):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    colour = {"tracks": "#7fc97f", "fault": "#f0027f", "stuck": "#fdc086"}
    fig, axes = plt.subplots(1, len(bounds), figsize=(6 * len(bounds), 4.2), squeeze=False)
    for ax, em in zip(axes[0], bounds):
        for i, n in enumerate(NS):
            for j, o in enumerate(OUTPUTS):
                if (n, o, em) not in c:
                    continue
                verdict, _ = c[n, o, em]
                ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, color=colour[verdict]))
                ax.text(j, i, "MP" if mp[n][o] else "NMP", ha="center", va="center", fontsize=8)
        ax.set_xlim(-0.5, len(OUTPUTS) - 0.5)
        ax.set_ylim(len(NS) - 0.5, -0.5)
        ax.set_xticks(range(len(OUTPUTS)), [o.replace("alpha", "α") if o != "gamma" else "γ" for o in OUTPUTS])
        ax.set_yticks(range(len(NS)), [f"n = {n}" for n in NS])
        ax.set_title(f"error bound {em:g} deg: green tracks, pink fault,\norange no fault but not tracking")
    fig.suptitle("Computed torque control of one output (tendon_ctc_alpha2), zeros' verdict in each cell")
    fig.tight_layout()
    fig.savefig(png, dpi=90)


if __name__ == "__main__":
    main()
