#!/usr/bin/env python3
"""Puma 560 robustness from two campaign tables (rcs-campaign
puma560_robustness_smc and puma560_robustness_ctc): the distribution of max
abs e per law, the share of runs with a fault, and for the SMC-PI whether
every run stays inside the sliding layer (max |S_j| / Phi_j <= 1), which the
gain bound of eq. (13) claims over the payload box. Writes a PNG, a JSON
summary and a compact CSV of every run (law, case id, seed, draws, worst max
abs e, layer ratio, status); prints a Markdown table."""
import argparse
import csv
import json
import math
import sys
from pathlib import Path

E_COL = "max_abs_e_after_0_2s"


def read(folder):
    """Rows of FOLDER/campaign.csv: payload, friction scales, max abs e over the
    joints, layer ratio, status."""
    table = Path(folder) / "campaign.csv"
    if not table.exists():
        raise FileNotFoundError(f"{table}: no such file (run the campaign with --out {folder})")
    rows = []
    with open(table, newline="") as f:
        for r in csv.DictReader(f):
            o = json.loads(r["overrides"])
            e = [float(r[c]) for c in r if c.startswith(E_COL + ".") and r[c] not in ("", "nan")]
            lr = r.get("max_abs_s_over_phi", "")
            rows.append({"id": r["id"], "status": r["status"], "final_state": r.get("final_state", ""),
                         "fault_reason": r.get("fault_reason", ""), "payload_kg": float(o["plant.payload_mass"]),
                         "friction_scale": o.get("plant.friction_scale"), "seed": r.get("seed"),
                         "max_abs_e": max(e) if e else math.nan,
                         "layer_ratio": float(lr) if lr not in ("", "nan", "None") else math.nan})
    return rows


def pct(v, p):
    v = sorted(x for x in v if not math.isnan(x))
    if not v:
        return math.nan
    i = min(len(v) - 1, max(0, int(round(p / 100 * (len(v) - 1)))))
    return v[i]


def summarize(rows):
    ran = [r for r in rows if r["status"] in ("ok", "fault")]
    faults = [r for r in ran if r["status"] == "fault" or r["final_state"] == "fault"]
    e = [r["max_abs_e"] for r in ran]
    s = {"cases": len(rows), "ran": len(ran), "not_run": len(rows) - len(ran),
         "faults": len(faults), "fault_share": len(faults) / len(ran) if ran else math.nan,
         "fault_reasons": sorted({r["fault_reason"] for r in faults}),
         "max_abs_e_rad": {"median": pct(e, 50), "p90": pct(e, 90), "p99": pct(e, 99), "max": pct(e, 100)}}
    lr = [r for r in ran if not math.isnan(r["layer_ratio"])]
    if lr:
        out = [r for r in lr if r["layer_ratio"] > 1]
        s["layer"] = {"runs": len(lr), "inside": len(lr) - len(out), "max_ratio": max(r["layer_ratio"] for r in lr),
                      "outside": [{k: r[k] for k in ("id", "payload_kg", "friction_scale", "layer_ratio", "max_abs_e")}
                                  for r in sorted(out, key=lambda r: -r["layer_ratio"])[:20]]}
    return s


def plot(data, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for name, rows in data.items():
        e = np.array([r["max_abs_e"] for r in rows if not math.isnan(r["max_abs_e"])])
        if e.size:
            ax[0].hist(e, bins=np.geomspace(max(e.min(), 1e-6), e.max() * 1.01, 40), histtype="step", lw=1.5,
                       label=f"{name} ({e.size} runs)")
            ax[1].scatter([r["payload_kg"] for r in rows if not math.isnan(r["max_abs_e"])], e, s=6, label=name)
    ax[0].set_xscale("log")
    ax[0].set_xlabel("max abs e after 0.2 s (rad), worst joint")
    ax[0].set_ylabel("runs")
    ax[0].legend()
    ax[1].set_yscale("log")
    ax[1].set_xlabel("payload (kg), unknown to the firmware")
    ax[1].set_ylabel("max abs e (rad)")
    ax[1].legend()
    fig.suptitle("Puma 560 Monte Carlo: payload 0-2.5 kg, friction x0.7-1.3 per joint, encoder and torque noise")
    fig.tight_layout()
    fig.savefig(png, dpi=90)


def markdown(summary):
    lines = ["| law | runs | faults | max abs e median | p90 | p99 | max | inside the layer |",
             "|---|---|---|---|---|---|---|---|"]
    for name, s in summary.items():
        e = s["max_abs_e_rad"]
        layer = (f"{s['layer']['inside']} of {s['layer']['runs']} (max S/Phi {s['layer']['max_ratio']:.2f})"
                 if "layer" in s else "(no layer)")
        lines.append(f"| {name} | {s['ran']} | {s['faults']} ({s['fault_share']:.1%}) | {e['median']:.3g} | "
                     f"{e['p90']:.3g} | {e['p99']:.3g} | {e['max']:.3g} | {layer} |")
    return "\n".join(lines)


def write_runs(data, path):
    """One row per run of each law: what reproduces it and what it gave."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["law", "id", "seed", "payload_kg"] + [f"friction_scale_{j + 1}" for j in range(6)]
                   + ["max_abs_e_rad", "max_abs_s_over_phi", "status", "fault_reason"])
        for law, rows in data.items():
            for r in rows:
                fs = r["friction_scale"] or [math.nan] * 6
                w.writerow([law, r["id"], r["seed"], f"{r['payload_kg']:.6g}"] + [f"{x:.6g}" for x in fs]
                           + [f"{r['max_abs_e']:.6g}", f"{r['layer_ratio']:.4g}", r["status"], r["fault_reason"]])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--smc", help="output folder of rcs-campaign puma560_robustness_smc")
    ap.add_argument("--ctc", help="output folder of rcs-campaign puma560_robustness_ctc")
    ap.add_argument("--png", default="puma560_robustness.png", help="figure (default: %(default)s)")
    ap.add_argument("--json", default="puma560_robustness.json", help="summary (default: %(default)s)")
    ap.add_argument("--csv", default=None, help="every run, one row each (default: none)")
    a = ap.parse_args(argv)
    if not (a.smc or a.ctc):
        ap.error("give --smc FOLDER and/or --ctc FOLDER")
    try:
        data = {name: read(folder) for name, folder in (("SMC-PI", a.smc), ("computed torque", a.ctc)) if folder}
    except (FileNotFoundError, KeyError, ValueError, json.JSONDecodeError) as e:
        print(f"puma_robustness: {e}", file=sys.stderr)
        return 2
    summary = {k: summarize(v) for k, v in data.items()}
    Path(a.json).write_text(json.dumps(summary, indent=1))
    if a.csv:
        write_runs(data, a.csv)
    plot(data, a.png)
    print(markdown(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
