#!/usr/bin/env python3
"""The plant's integrator, chosen with numbers: each scenario of `make run` in lockstep with
rcs-sim's RK4 at N sub-steps per 1 ms tick, against a reference run at a fine step.

For each robot and N it reports the largest deviation of the closed-loop tracking error from the
reference's over the whole run (max over t and joints of |e_N(t) - e_ref(t)|, which is the
deviation of the true q since the setpoint is the same), the change of the make-run figure
(e at 2 s for the arm2, max |e| after the settle time for the Puma, max |e| for the tendon robot),
and the plant's accel calls per tick (4 N). Writes docs/integrator.md and a JSON file.
"""
import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import analyze_run  # noqa: E402
import scenario     # noqa: E402

ROOT = HERE.parents[1]
REF_SUBSTEPS = 200

# name, runner, figure read from the analysis
CASES = [
    ("arm2 smc_pi_sat (K 500)", lambda log, b, s: scenario.run_arm2_paper(log, "smc_pi_sat", "feasible", build=b,
                                                                          sim_extra=s), "arm"),
    ("arm2 smc_sat (K 500)", lambda log, b, s: scenario.run_arm2_paper(log, "smc_sat", "feasible", build=b,
                                                                      sim_extra=s), "arm"),
    ("arm2 smc_sgn (K 500)", lambda log, b, s: scenario.run_arm2_paper(log, "smc_sgn", "feasible", build=b,
                                                                      sim_extra=s), "arm"),
    ("puma560 smc_pi_sat", lambda log, b, s: scenario.run_puma(log, "smc_pi_sat", build=b, sim_extra=s), "arm"),
    ("puma560 ctc", lambda log, b, s: scenario.run_puma(log, "ctc", build=b, sim_extra=s), "arm"),
    ("xjoint2 tendon_ctc alpha2", lambda log, b, s: scenario.run_tendon(log, "alpha2", build=b, sim_extra=s), "tendon"),
    ("xjoint2 tendon_ctc gamma", lambda log, b, s: scenario.run_tendon(log, "gamma", build=b, sim_extra=s), "tendon"),
]


def run_case(runner, kind, substeps, build, work, settle_s):
    log = work / f"run_{substeps}.lcmlog"
    t0 = time.monotonic()
    res = runner(log, build, ["--substeps", str(substeps)])
    wall = time.monotonic() - t0
    if res["fw_rc"] != 0 or res["sim_rc"] != 0:
        raise RuntimeError(f"run failed at {substeps} sub-steps: {res['fw_stderr'][-400:]}{res['sim_stderr'][-400:]}")
    if kind == "arm":
        r = analyze_run.analyze_log(str(log), keep_series=True, settle_s=settle_s)
        fig = {"e_at_2s": r["e_at_2s"], "max_abs_e_after_settle": r["max_abs_e_after_0_5s"]}
        e = r["series"]["e"]
    else:
        r = analyze_run.analyze_tendon_log(str(log), keep_series=True)
        fig = {"max_abs_e_deg": r["max_abs_e_deg"]}
        e = r["series"]["e"]
    return {"t": r["series"]["t"], "e": np.asarray(e, float), "figures": fig, "wall_s": wall}


def fig_delta(a, b):
    out = 0.0
    for k in a:
        x, y = np.atleast_1d(np.asarray(a[k], float)), np.atleast_1d(np.asarray(b[k], float))
        out = max(out, float(np.nanmax(np.abs(x - y))))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--out", default="out", help="folder for the JSON and the scratch logs (default out/)")
    ap.add_argument("--substeps", default="1,2,5,10", help="sub-step counts to compare (default 1,2,5,10)")
    ap.add_argument("--doc", default=str(ROOT / "docs/integrator.md"), help="Markdown page to write ('' for none)")
    a = ap.parse_args(argv)
    try:
        counts = [int(x) for x in a.substeps.split(",")]
        if not counts or min(counts) < 1:
            raise ValueError
    except ValueError:
        ap.error(f"--substeps: a comma list of whole numbers >= 1, not {a.substeps!r}")
    out = Path(a.out) / "integrator"
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for i, (name, runner, kind) in enumerate(CASES, 1):
        print(f"[integrator {i}/{len(CASES)}] {name}: reference at {REF_SUBSTEPS} sub-steps", flush=True)
        work = out / name.split()[0]
        work.mkdir(exist_ok=True)
        settle_s = 0.2 if name.startswith("puma") else None
        ref = run_case(runner, kind, REF_SUBSTEPS, a.build, work, settle_s)
        for n in counts:
            r = run_case(runner, kind, n, a.build, work, settle_s)
            common, ia, ib = np.intersect1d(np.round(r["t"] * 1e6), np.round(ref["t"] * 1e6), return_indices=True)
            if len(common) < 0.9 * len(ref["t"]):
                raise RuntimeError(f"{name}: {len(common)} ticks in common with the reference of {len(ref['t'])}")
            dev = float(np.nanmax(np.abs(r["e"][ia] - ref["e"][ib])))
            rows.append({"case": name, "substeps": n, "accel_calls_per_tick": 4 * n, "max_dev_e": dev,
                         "figure_change": fig_delta(r["figures"], ref["figures"]), "figures": r["figures"],
                         "wall_s": r["wall_s"]})
            print(f"  {n:4d} sub-steps: max |e - e_ref| {dev:.2e} rad, figure change {rows[-1]['figure_change']:.2e}, "
                  f"{r['wall_s']:.1f} s", flush=True)
    (out / "integrator.json").write_text(json.dumps(rows, indent=1, default=float) + "\n")
    if a.doc:
        write_doc(Path(a.doc), rows, counts)
        print(f"wrote {a.doc}")
    return 0


def write_doc(path, rows, counts):
    cases = list(dict.fromkeys(r["case"] for r in rows))
    head = "| scenario | " + " | ".join(f"{n} sub-step{'s' if n > 1 else ''}" for n in counts) + " | cheapest N within 1e-9 rad |"
    lines = [head, "|---" * (len(counts) + 2) + "|"]
    for c in cases:
        cells = []
        for n in counts:
            r = next(x for x in rows if x["case"] == c and x["substeps"] == n)
            cells.append(f"{r['max_dev_e']:.1e} / {r['figure_change']:.1e}")
        ok = [x["substeps"] for x in rows if x["case"] == c and x["max_dev_e"] <= 1e-9]
        lines.append(f"| {c} | " + " | ".join(cells) + f" | {min(ok) if ok else 'none of these'} |")
    text = f"""# The plant's integrator

Regenerate (about 3 minutes on 2 cores):

```sh
make all && /usr/bin/python3 host/tools/integrator_study.py
```

`rcs-sim` integrates the plant with classic RK4 at `--substeps` N steps per 1 ms tick (the held
torque is constant over the tick; the arm2's disturbance is evaluated at every stage time). Each
scenario of `make run` runs in lockstep at N sub-steps and at a reference of {REF_SUBSTEPS}
(5 us steps). A cell gives the largest deviation of the tracking error from the reference's
over the whole run, max over t and joints of |e_N(t) - e_ref(t)| in rad, and after the slash the largest change of the figure
`make run` reports (arm2: e at 2 s and max |e| after 0.5 s; Puma: max |e| after 0.2 s; tendon:
max |e| in deg). The plant costs 4 N accel calls per tick.

{chr(10).join(lines)}

What follows from it (the figures above are this run's; the reasoning holds while they do):

- RK4's error falls as N^-4 where the loop is smooth (the tendon robot: 18x from 1 to 2
  sub-steps, about 40x from 2 to 5). The arm2 needs a single step per tick to stay within 1e-9
  rad, the Puma 560 two (five leave a margin of 50x), the tendon robot, whose springs and light
  bars make it the stiffest, ten: `rcs-sim`'s default of 10 is kept for every robot, and
  `--substeps` states the cheaper choice per robot (1 for the arm2, 2 to 5 for the Puma).
- The sgn law is a sampled relay: its limit cycle amplifies any difference, so its figures move
  by about 5e-7 rad even between 10 and {REF_SUBSTEPS} sub-steps. No step count makes it
  reproducible to 1e-9; its figures in docs/smc-paper.md are quoted to three digits.
- A lockstep run over LCM takes the same wall time at every N here (the column `wall_s` of
  `out/integrator/integrator.json`): the loop is bound by the message round trip, not by the
  plant. The step count matters where the plant is the cost, in-process.
"""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


if __name__ == "__main__":
    sys.exit(main())
