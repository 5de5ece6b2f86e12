#!/usr/bin/env python3
"""The SMC gain map from a campaign table (rcs-campaign smc_gain_map): each
case's HF power share of u and max abs e over (K, Phi), the sampled-data line
Ts K lambda_max / Phi = 2 (and 1 with one tick of delay), and the share of
cases on the side the line predicts: chattering beyond it, smooth inside
(faults counted beside). Writes a PNG and a JSON summary; prints a Markdown table."""
import argparse
import csv
import json
import math
import sys
from pathlib import Path

TS_S = 1e-3            # the firmware's tick
LAMBDA_MAX = 1.0       # lambda_max(H^-1 H^) over the payload box, at m_t = 0 (docs/smc-paper.md)
CHATTER_SHARE = 0.5    # HF power share of u (> 50 Hz) above which a run chatters
CONTROLLERS = {"smc_sat": "sat", "smc_pi_sat": "PI-sat"}


def margin(k, phi, lam=LAMBDA_MAX, ts=TS_S):
    """Ts K lambda_max / Phi: < 2 keeps the layer's sampled loop stable."""
    return ts * k * lam / phi


def fault_reason(row, folder):
    """The row's fault reason: its column, or the case's summary.json."""
    if row.get("fault_reason"):
        return row["fault_reason"]
    f = Path(folder) / "cases" / row["id"] / "summary.json"
    if f.exists():
        return (json.loads(f.read_text()).get("analysis") or {}).get("fault_reason") or ""
    return ""


def read_cases(table):
    """The rows of campaign.csv as dicts with K, Phi, controller and the figures."""
    cases = []
    with open(table, newline="") as f:
        for row in csv.DictReader(f):
            o = json.loads(row["overrides"])
            phi = o["firmware.phi"]
            phi = float(phi[0] if isinstance(phi, list) else phi)
            e = [float(row[c]) for c in sorted(row) if c.startswith("max_abs_e_after_0_5s.") and row[c] != ""]
            hf = row.get("hf_power_ratio_all_joints", "")
            cases.append({"id": row["id"], "status": row["status"], "controller": o["firmware.controller"],
                          "K": float(o["firmware.gain"]), "Phi": phi, "final_state": row.get("final_state", ""),
                          "fault_reason": fault_reason(row, Path(table).parent) if row["status"] == "fault" else "",
                          "hf_share": float(hf) if hf not in ("", "nan") else math.nan,
                          "max_abs_e": max(e) if e else math.nan})
    return cases


def classify(c):
    """'chatters' or 'smooth' by the HF power share of u, None when the case
    did not run. A torque_limit fault is the chattering u growing past the
    drive's limit (its u after the fault is the safe ramp, no HF): chatters.
    Other faults are reported beside: a K too small for the disturbance lets
    e drift smoothly to a joint limit, which is not the sampled-data
    instability the line predicts."""
    if c["status"] not in ("ok", "fault"):
        return None
    if faulted(c) and c["fault_reason"] == "torque_limit":
        return "chatters"
    if math.isnan(c["hf_share"]):
        return None
    return "chatters" if c["hf_share"] > CHATTER_SHARE else "smooth"


def faulted(c):
    return c["status"] == "fault" or c["final_state"] == "fault"


def summarize(cases):
    out = {"lambda_max": LAMBDA_MAX, "ts_s": TS_S, "chatter_share": CHATTER_SHARE, "controllers": {}}
    for ctl in CONTROLLERS:
        rows = [c for c in cases if c["controller"] == ctl]
        judged = [(c, classify(c)) for c in rows]
        judged = [(c, k) for c, k in judged if k is not None]
        wrong = [c for c, k in judged if (k == "chatters") != (margin(c["K"], c["Phi"]) > 2)]
        out["controllers"][ctl] = {
            "cases": len(rows), "judged": len(judged), "not_run": len(rows) - len(judged),
            "on_predicted_side": len(judged) - len(wrong),
            "share_on_predicted_side": (len(judged) - len(wrong)) / len(judged) if judged else math.nan,
            "chatters": sum(k == "chatters" for _, k in judged),
            "faults": sum(faulted(c) for c in rows),
            "faults_inside_line": sum(faulted(c) and margin(c["K"], c["Phi"]) <= 2 for c in rows),
            "off_side": [{"K": c["K"], "Phi": c["Phi"], "margin": margin(c["K"], c["Phi"]),
                          "hf_share": c["hf_share"], "max_abs_e": c["max_abs_e"], "fault": faulted(c)}
                         for c in sorted(wrong, key=lambda c: (c["Phi"], c["K"]))]}
    return out


def plot(cases, summary, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    fig, axes = plt.subplots(2, 2, figsize=(11, 8), sharex=True, sharey=True)
    ks = np.geomspace(min(c["K"] for c in cases), max(c["K"] for c in cases), 200)
    for j, ctl in enumerate(CONTROLLERS):
        rows = [c for c in cases if c["controller"] == ctl]
        s = summary["controllers"][ctl]
        for i, (what, label, norm) in enumerate((
                ("hf_share", "HF power share of u (> 50 Hz)", matplotlib.colors.Normalize(0, 1)),
                ("max_abs_e", "max abs e after 0.5 s (rad)", matplotlib.colors.LogNorm(1e-3, 10)))):
            ax = axes[i, j]
            v = np.array([c[what] for c in rows])
            fault = np.array([faulted(c) for c in rows])
            sc = ax.scatter([c["K"] for c in rows], [c["Phi"] for c in rows], c=np.clip(v, 1e-3, None) if i else v,
                            norm=norm, cmap="viridis", s=38, edgecolors=np.where(fault, "red", "none"))
            ax.plot(ks, TS_S * ks * LAMBDA_MAX / 2, "k-", lw=1.5, label="Ts K lambda_max / Phi = 2")
            ax.plot(ks, TS_S * ks * LAMBDA_MAX / 1, "k--", lw=1, label="= 1 (one tick of delay, realtime)")
            ax.set_xscale("log")
            ax.set_ylim(0, 1.05)
            ax.set_title(f"{CONTROLLERS[ctl]}: {s['share_on_predicted_side']:.1%} of {s['judged']} "
                         f"on the predicted side" if i == 0 else f"{CONTROLLERS[ctl]}", fontsize=10)
            if i == 1:
                ax.set_xlabel("K (rad/s^2)")
            if j == 0:
                ax.set_ylabel("Phi")
            fig.colorbar(sc, ax=ax, label=label)
            if i == 0 and j == 0:
                ax.legend(loc="upper left", fontsize=8)
    fig.suptitle("arm2 at 1 kHz: chattering beyond the sampled-data line (red edge: fault)")
    fig.tight_layout()
    fig.savefig(png, dpi=90)


def markdown(summary):
    lines = ["| law | cases | on the predicted side | chatter | faults (inside the line) | off the predicted side |",
             "|---|---|---|---|---|---|"]
    for ctl, s in summary["controllers"].items():
        off = "; ".join(f"K {o['K']:.0f}, Phi {o['Phi']:.3g} (margin {o['margin']:.2f}, HF {o['hf_share']:.2f})"
                        for o in s["off_side"][:12]) or "none"
        if len(s["off_side"]) > 12:
            off += f"; and {len(s['off_side']) - 12} more"
        lines.append(f"| {CONTROLLERS[ctl]} | {s['judged']} | {s['on_predicted_side']} "
                     f"({s['share_on_predicted_side']:.1%}) | {s['chatters']} | {s['faults']} "
                     f"({s['faults_inside_line']}) | {off} |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("campaign", help="the campaign's output folder (with campaign.csv)")
    ap.add_argument("--png", default=None, help="figure (default: CAMPAIGN/gain_map.png)")
    ap.add_argument("--json", default=None, help="summary (default: CAMPAIGN/gain_map.json)")
    a = ap.parse_args(argv)
    table = Path(a.campaign) / "campaign.csv"
    if not table.exists():
        print(f"gain_map: {table}: no such file (run rcs-campaign smc_gain_map --out {a.campaign})", file=sys.stderr)
        return 2
    try:
        cases = read_cases(table)
    except (KeyError, ValueError, json.JSONDecodeError) as e:
        print(f"gain_map: {table}: not a gain-map table ({e})", file=sys.stderr)
        return 2
    if not cases:
        print(f"gain_map: {table}: no cases", file=sys.stderr)
        return 2
    summary = summarize(cases)
    Path(a.json or Path(a.campaign) / "gain_map.json").write_text(json.dumps(summary, indent=1))
    plot(cases, summary, a.png or Path(a.campaign) / "gain_map.png")
    print(markdown(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
