#!/usr/bin/env python3
"""The paper tables of the main job (`make run`): the scenarios' runs are
`rcs-run NAME --out OUT/runs/NAME` (host/scenarios/NAME.toml: firmware and
simulator over LCM, logged; the Makefile lists them), whose logs this reads
and analyses (analyze_run.py) into:
- the SMC paper's Section 4 scenario on the 2-link arm for the three switching
  functions (sgn, sat, PI-sat) at the 1 kHz-feasible gain and at the paper's
  bound of eq. (13): out/arm2/summary.json, table.md, plots/;
- the Puma 560 tracking jtraj(qz, qr) with an unknown 2 kg payload under the
  n-joint SMC-PI law and computed torque: out/puma560/summary.json, table.md, plots/;
- the tendon-driven X-joint robot: the paper's open-loop step for r = 0 and the
  fitted pulley radius, and computed torque control of alpha_2, gamma and
  alpha_1: out/tendon/summary.json, table.md, plots/."""
import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import analyze_run  # noqa: E402
import scenarios  # noqa: E402

CONTROLLERS = [("sgn", "smc_sgn"), ("sat", "smc_sat"), ("pi_sat", "smc_pi_sat")]
GAINS = [("feasible", "1 kHz-feasible K"), ("paper", "paper's K, bound (13)")]
# The paper's printed errors (Figs. 4.3-4.5); the sat figure is printed at t = 2.2 s.
PAPER = {"sgn": ([3e-5, 4.8e-4], "2 s"), "sat": ([8.33e-3, 2.22e-2], "2.2 s"),
         "pi_sat": ([9.8e-5, 2.9e-4], "2 s")}


def fmt(v):
    return "-" if v is None else f"{v:.2e}"


def table(runs):
    rows = ["| controller | gain K (rad/s^2) | e1, e2 at 2 s (rad) | paper's e1, e2 | max abs e after 0.5 s | "
            "RMS e | HF power share of u (>50 Hz) | du sign changes/s | outcome |",
            "|---|---|---|---|---|---|---|---|---|"]
    for key, label, r in runs:
        pe, pt = PAPER[key]
        j = lambda name: ", ".join(fmt(x) for x in r[name])  # noqa: E731
        outcome = r.get("final_state") or "?"
        if r.get("fault_reason"):
            outcome += f" ({r['fault_reason']})"
        rows.append(f"| {key} | {r['K']:.0f} ({label}) | {j('e_at_2s')} | {fmt(pe[0])}, {fmt(pe[1])} at {pt} | "
                    f"{j('max_abs_e_after_0_5s')} | {j('rms_e')} | "
                    f"{', '.join(f'{x:.3f}' for x in r['hf_power_ratio'])} | "
                    f"{', '.join(f'{x:.0f}' for x in r['du_sign_changes_per_s'])} | {outcome} |")
    return "\n".join(rows)


def run_log(out, name):
    """The log of rcs-run NAME --out OUT/runs/NAME."""
    log = Path(out) / "runs" / name / "run.lcmlog"
    if not log.exists():
        raise SystemExit(f"run_main: no {log}: run `build/bin/rcs-run {name} --out {log.parent}` first (make run)")
    return log


def run_arm2(out):
    out_dir = Path(out) / "arm2"
    out_dir.mkdir(parents=True, exist_ok=True)
    logs = []
    for gain, gain_label in GAINS:
        for key, kind in CONTROLLERS:
            name = f"arm2_{key}" + ("_paper_gain" if gain == "paper" else "")
            logs.append((key, gain, gain_label, run_log(out, name)))
    runs = []
    for key, gain, gain_label, log in logs:
        r = analyze_run.analyze_log(str(log), keep_series=True)
        runs.append((key, gain, gain_label, r))
    summary = analyze_run.summarize_arm2([r for _, _, _, r in runs])
    (out_dir / "summary.json").write_text(json.dumps(analyze_run.json_safe(summary), indent=2) + "\n")
    (out_dir / "runs.json").write_text(json.dumps({"runs": analyze_run.json_safe([r for *_, r in runs])}, indent=2) + "\n")
    analyze_run.write_plots([r for *_, r in runs if r["gain_mode"] == 1], str(out_dir / "plots" / "feasible"))
    analyze_run.write_plots([r for *_, r in runs if r["gain_mode"] == 0], str(out_dir / "plots" / "paper_gain"))
    md = ["## 2-link arm, SMC paper Section 4 (lockstep over LCM)", ""]
    for gain, gain_label in GAINS:
        md += [f"### {gain_label}", "", table([(k, gl, r) for k, g, gl, r in runs if g == gain]), ""]
    first = runs[0][3]["params"]
    md += [f"K bound (13) = {first.get('K_bound_eq13', float('nan')):.1f} rad/s^2, "
           f"beta = {first.get('beta', float('nan')):.2f}, lambda_max(H^-1 H^) = {first.get('lambda_max', float('nan')):.3f}; "
           f"the boundary layer is sampled-stable for K < {first.get('K_sampled_max', float('nan')):.0f} rad/s^2.", ""]
    (out_dir / "table.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))
    print(f"[arm2] wrote {out_dir / 'summary.json'}, {out_dir / 'table.md'}, plots in {out_dir / 'plots'}")


def run_puma560(out):
    out_dir = Path(out) / "puma560"
    out_dir.mkdir(parents=True, exist_ok=True)
    runs = []
    for name in ("puma560_pi_sat", "puma560_ctc"):
        runs.append(analyze_run.analyze_log(str(run_log(out, name)), keep_series=True,
                                            settle_s=scenarios.load(name).settle_s))
    summary = analyze_run.summarize_puma560(runs)
    (out_dir / "summary.json").write_text(json.dumps(analyze_run.json_safe(summary), indent=2) + "\n")
    analyze_run.write_plots(runs, str(out_dir / "plots"))
    rows = ["## Puma 560: jtraj(qz, qr) in 2 s, unknown 2 kg payload at the flange (lockstep over LCM)", "",
            "| controller | max abs e after 0.2 s (rad), joints 1-6 | RMS e (rad) | HF power share of u (t >= 0.2 s) | max abs u (N m) |",
            "|---|---|---|---|---|"]
    for key, r in summary.items():
        f = lambda v, spec: ", ".join(format(x, spec) for x in v)  # noqa: E731
        rows.append(f"| {key} | {f(r['max_abs_e_after_0_2s'], '.1e')} | {f(r['rms_e'], '.1e')} | "
                    f"{f(r['hf_power_ratio'], '.2e')} | {f(r['max_abs_u'], '.1f')} |")
    (out_dir / "table.md").write_text("\n".join(rows) + "\n")
    print("\n".join(rows))
    print(f"[puma560] wrote {out_dir / 'summary.json'}, {out_dir / 'table.md'}, plots in {out_dir / 'plots'}")


def tendon_plots(open_runs, ctc_runs, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    out_dir.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    for r_m, r in open_runs:
        s = r["series"]
        for j, style in ((0, "-"), (1, "--")):
            lab = f"alpha_{j + 1}, r = {r_m * 1000:.1f} mm"
            ax[0].plot(s["t"], np.degrees(s["alpha"][:, j]), style, label=lab)
            first = s["t"] <= 0.05
            ax[1].plot(s["t"][first] * 1000, np.degrees(s["alpha"][first, j]), style, label=lab)
    ax[0].set(xlabel="t [s]", ylabel="alpha [deg]", title="open-loop step [10, 10] -> [20, 10] N (paper Fig. 2)")
    ax[1].set(xlabel="t [ms]", ylabel="alpha [deg]", title="the first 50 ms: alpha_1 starts the opposite way")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_dir / "open_loop.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(2, len(ctc_runs), figsize=(5 * len(ctc_runs), 7), squeeze=False)
    for c, (name, r) in enumerate(ctc_runs):
        s = r["series"]
        for j in range(s["alpha"].shape[1]):
            ax[0, c].plot(s["t"], np.degrees(s["alpha"][:, j]), label=f"alpha_{j + 1}")
        ax[0, c].plot(s["t"], np.degrees(s["e"]), ":", label="output error")
        ax[0, c].set(title=f"CTC of {r['output']}: {r['outcome']}", ylabel="deg")
        ax[1, c].plot(s["t"], s["f"][:, 0], label="f_L")
        ax[1, c].plot(s["t"], s["f"][:, 1], label="f_R")
        ax[1, c].set(xlabel="t [s]", ylabel="tension [N]")
        for a in ax[:, c]:
            a.grid(True, alpha=0.3)
            a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_dir / "ctc.png", dpi=110)
    plt.close(fig)


def run_tendon(out):
    out_dir = Path(out) / "tendon"
    out_dir.mkdir(parents=True, exist_ok=True)
    summary = {"open_loop": [], "ctc": {}}
    open_runs, ctc_runs = [], []
    fitted = None
    for r_m in (0.0, None):
        log = run_log(out, "tendon_open_loop_r0" if r_m == 0.0 else "tendon_open_loop")
        r = analyze_run.analyze_tendon_log(str(log), keep_series=True)
        s = r["series"]
        radius = r_m if r_m is not None else next(
            v for k, v in analyze_run.analyze_log(str(log))["plant"].items() if k == "pulley_radius_m")
        first = s["t"] <= 0.05
        import numpy as np
        summary["open_loop"].append({"r_m": radius, "steady_state_deg": r["final_alpha_deg"],
                                     "alpha1_min_deg_first_50ms": float(np.degrees(s["alpha"][first, 0].min())),
                                     "log": str(log)})
        open_runs.append((radius, r))
    for key, output in (("alpha_2", "alpha2"), ("gamma", "gamma"), ("alpha_1", "alpha1")):
        log = run_log(out, f"tendon_ctc_{output}")
        r = analyze_run.analyze_tendon_log(str(log), keep_series=True)
        summary["ctc"][key] = {k: r[k] for k in ("max_abs_e_deg", "min_tension_n", "max_tension_n", "outcome",
                                                 "t_first_pin_s", "t_fault_s", "max_abs_alpha1_before_fault_deg")}
        summary["ctc"][key]["log"] = str(log)
        ctc_runs.append((key, r))
    (out_dir / "summary.json").write_text(json.dumps(analyze_run.json_safe(summary), indent=2) + "\n")
    tendon_plots(open_runs, ctc_runs, out_dir / "plots")
    rows = ["## Tendon-driven 2-X-joint robot (lockstep over LCM)", "",
            "| open-loop step [10,10] -> [20,10] N | steady state alpha_1, alpha_2 (deg) | min alpha_1 in the first 50 ms (deg) |",
            "|---|---|---|"]
    for o in summary["open_loop"]:
        rows.append(f"| r = {o['r_m'] * 1000:.1f} mm | {o['steady_state_deg'][0]:.2f}, {o['steady_state_deg'][1]:.2f} "
                    f"| {o['alpha1_min_deg_first_50ms']:.3f} |")
    rows += ["", "| CTC of | outcome | max abs e (deg) | tensions (N) | first pin -> fault (s) |", "|---|---|---|---|---|"]
    for k, v in summary["ctc"].items():
        pin = "-" if v["t_first_pin_s"] is None else f"{v['t_first_pin_s']:.3f} -> {v['t_fault_s']:.3f}"
        rows.append(f"| {k} | {v['outcome']} | {v['max_abs_e_deg']:.2f} | {v['min_tension_n']:.1f} .. "
                    f"{v['max_tension_n']:.1f} | {pin} |")
    (out_dir / "table.md").write_text("\n".join(rows) + "\n")
    print("\n".join(rows))
    print(f"[tendon] wrote {out_dir / 'summary.json'}, {out_dir / 'table.md'}, plots in {out_dir / 'plots'}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out", help="output folder with the runs in runs/NAME/ (default out/)")
    ap.add_argument("--only", choices=["arm2", "puma560", "tendon"], help="run one robot's scenarios")
    a = ap.parse_args(argv)
    if a.only in (None, "arm2"):
        run_arm2(a.out)
    if a.only in (None, "puma560"):
        run_puma560(a.out)
    if a.only in (None, "tendon"):
        run_tendon(a.out)


if __name__ == "__main__":
    main()
