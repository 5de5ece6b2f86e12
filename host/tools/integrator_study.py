#!/usr/bin/env python3
"""integrator_study [SCENARIO...]: the plant's integrator, chosen with numbers. Each scenario of
`make run` (default: the Makefile's RUN_SCENARIOS) runs in batch (rcs-batch, the figures of the
LCM lockstep run) with rcs-sim's RK4 at N sub-steps per 1 ms tick, with Tsitouras's fifth-order
rule (tsit5) at N sub-steps, and with RK4 at a fine reference.

Per scenario and rule it reports the largest deviation of the closed-loop trajectory from the
reference's (max over t and joints of |e_N(t) - e_ref(t)|, and of alpha for the tendon robot),
the largest change of the tracking figures against the reference's and against those of RK4 at
10 sub-steps, and per robot the rule with the fewest accel calls per tick (4 N for RK4, 6 N for
tsit5) whose figures stay within 1e-9 rad of RK4 at 10 in every one of its scenarios that does
not state plant.substeps itself. Writes docs/integrator.md and out/integrator/integrator.json.

The tracking figures, all in rad (the tendon robot's degrees converted): max |e| per joint over
the run, e at the last tick, analyze_run's e at 2 s, max |e| after the settle times and RMS e;
the tendon robot's max |e| of the output, final alpha, max |alpha_1| before a fault. Discrete
figures (final state, fault reason, the tick of a fault or of the first pinned tension, du sign
changes) must be equal.

Exit: 0 done, 1 a run failed, 2 bad input."""
import argparse
import json
import re
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import analyze_run  # noqa: E402
import scenario     # noqa: E402
import scenarios    # noqa: E402

ROOT = HERE.parents[1]
DEFAULT_SUBSTEPS = 10      # rcs-sim's default where a robot file states no sim_substeps
REF_SUBSTEPS = 100         # 10 us RK4 steps
TOL_RAD = 1e-9
COUNTS = (1, 2, 3, 5, 10)
TSIT5_COUNTS = (1, 2)
CALLS = {"rk4": 4, "tsit5": 6}  # accel calls per sub-step
DISCRETE = ("final_state", "fault_reason", "safe_mode_commands", "du_sign_changes_per_s", "outcome",
            "t_first_pin_s", "t_fault_s")


def make_run_scenarios(makefile=ROOT / "Makefile"):
    """The Makefile's RUN_SCENARIOS (its `:=` line and continuations)."""
    text = Path(makefile).read_text().replace("\\\n", " ")
    m = re.search(r"^RUN_SCENARIOS\s*:?=(.*)$", text, re.M)
    if not m:
        raise ValueError(f"{makefile}: no RUN_SCENARIOS")
    return m.group(1).split()


def stated_substeps(scn):
    """plant.substeps of the scenario file itself (after extends), else None: the robot's default."""
    return scn.section("plant").get("substeps")


def figures(scn, log):
    """(tracking figures {name: array in rad}, discrete figures {name: value}, trajectories {name: array})."""
    if scn.robot.startswith("xjoint"):
        r = analyze_run.analyze_tendon_log(str(log), keep_series=True)
        s = r["series"]
        rad = {"max_abs_e": np.radians(r["max_abs_e_deg"]) if r["max_abs_e_deg"] is not None else np.nan,
               "final_alpha": np.radians(r["final_alpha_deg"]),
               "max_abs_alpha1_before_fault": np.radians(r["max_abs_alpha1_before_fault_deg"]),
               "final_e": s["e"][-1]}
        traj = {"e": s["e"], "alpha": s["alpha"]}
    else:
        r = analyze_run.analyze_log(str(log), keep_series=True, settle_s=scn.settle_s)
        e = r["series"]["e"]
        rad = {"max_abs_e": np.nanmax(np.abs(e), axis=0), "final_e": e[-1]}
        rad.update({k: r[k] for k in r if k.startswith(("e_at_", "max_abs_e_after_", "rms_e"))})
        traj = {"e": e}
    rad = {k: np.atleast_1d(np.asarray(v, float)) for k, v in rad.items()}
    return rad, {k: r[k] for k in DISCRETE if k in r}, {"t": r["series"]["t"], **traj}


def label(rule, n):
    return f"{rule} {n}"


def run_one(name, n, build, work, rule="rk4"):
    """One batch run of a scenario with the rule at n sub-steps (n None: the scenario's and robot's
    own choice of both)."""
    scn = scenarios.load(name, [] if n is None else [f"plant.integrator={rule}", f"plant.substeps={n}"])
    log = Path(work) / f"{scn.name}_{rule}_{n or 'default'}.lcmlog"
    t0 = time.monotonic()
    res = scenario.run_scenario_batch(log, scn, build)
    wall = time.monotonic() - t0
    if res["sim_rc"] != 0 or res["fw_rc"] not in (0, 3):
        tail = (res["fw_stderr"] + res["sim_stderr"]).strip().splitlines()[-1:]
        raise scenario.RunError(f"{name} at {n} sub-steps: rcs-batch exit {res['rc']}: {' '.join(tail)}")
    rad, discrete, traj = figures(scn, log)
    rule_used, substeps = plant_integration(log)
    log.unlink()
    return {"rad": rad, "discrete": discrete, "traj": traj, "wall_s": wall, "substeps": substeps,
            "rule": rule_used}


def plant_integration(log):
    """(rule, sub-steps per period) the run's plant used (its PLANT_CONFIG)."""
    msgs, _ = analyze_run.read_log(str(log))
    p = analyze_run._params(msgs["PLANT_CONFIG"][-1])
    return ("tsit5" if p.get("integrator_tsit5") == 1 else "rk4"), int(p["substeps"])


def robot_integration(name, build, work):
    """What rcs-sim takes for the robot of a scenario when neither it nor the scenario states a
    rule or count (the robot file's sim_integrator and sim_substeps), from a short batch run's
    PLANT_CONFIG: (rule, n)."""
    scn = scenarios.load(name, ["duration_s=0.01"])
    for k in ("substeps", "integrator"):
        scn.data.get("plant", {}).pop(k, None)
    log = Path(work) / f"{scn.name}_probe.lcmlog"
    res = scenario.run_scenario_batch(log, scn, build)
    if res["sim_rc"] != 0:
        raise scenario.RunError(f"{name}: rcs-batch exit {res['rc']}: {res['sim_stderr'].strip()[-200:]}")
    used = plant_integration(log)
    log.unlink()
    return used


def nan_abs_max(a, b):
    """max |a - b| where NaN equals NaN; inf where only one is NaN."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape or (np.isnan(a) != np.isnan(b)).any():
        return float("inf")
    d = np.abs(a - b)[~np.isnan(a)]
    return float(d.max()) if d.size else 0.0


def figure_change(r, ref):
    """The largest change of a tracking figure in rad (inf if a discrete figure differs)."""
    if r["discrete"] != ref["discrete"] or set(r["rad"]) != set(ref["rad"]):
        return float("inf")
    return max(nan_abs_max(r["rad"][k], ref["rad"][k]) for k in r["rad"])


def trajectory_deviation(r, ref):
    if not np.array_equal(r["traj"]["t"], ref["traj"]["t"]):
        return float("inf")
    return max(nan_abs_max(r["traj"][k], ref["traj"][k]) for k in r["traj"] if k != "t")


def compare(r, ref, base):
    """The row of one run: against the reference and against the default of 10."""
    return {"traj_dev_ref": trajectory_deviation(r, ref), "fig_change_ref": figure_change(r, ref),
            "fig_change_10": figure_change(r, base), "wall_s": r["wall_s"]}


def configs(counts, tsit5_counts):
    """The (rule, n) compared, in the tables' order."""
    return [("rk4", n) for n in counts] + [("tsit5", n) for n in tsit5_counts]


def study(names, counts, build, work, jobs=2, progress=print, tsit5_counts=TSIT5_COUNTS):
    """{scenario: {"robot", "stated", "runs": {label: row}}} and per robot its choice."""
    cfgs = configs(counts, tsit5_counts)
    todo = [(s, c) for s in names for c in dict.fromkeys(cfgs + [("rk4", DEFAULT_SUBSTEPS), ("rk4", REF_SUBSTEPS)])]
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        runs = dict(zip(todo, pool.map(lambda sc: run_one(sc[0], sc[1][1], build, work, sc[1][0]), todo)))
    table = {}
    in_use = {}
    for s in names:
        robot = scenarios.load(s).robot
        if robot not in in_use:
            in_use[robot] = robot_integration(s, build, work)
        scn = scenarios.load(s)
        ref, base = runs[(s, ("rk4", REF_SUBSTEPS))], runs[(s, ("rk4", DEFAULT_SUBSTEPS))]
        table[s] = {"robot": scn.robot, "stated": stated_substeps(scn),
                    "runs": {label(*c): compare(runs[(s, c)], ref, base) for c in cfgs}}
        progress(f"{s:<24} " + "  ".join(f"{k}: {row['traj_dev_ref']:.1e}/{row['fig_change_ref']:.1e}/"
                                         f"{row['fig_change_10']:.1e}" for k, row in table[s]["runs"].items()))
    return table, choose(table, cfgs), in_use


def choose(table, cfgs):
    """Per robot: the (rule, n) with the fewest accel calls per tick (RK4 first on a tie) whose
    figures stay within TOL_RAD of RK4 at 10 in every scenario of the robot that does not state
    its own plant.substeps; RK4 at DEFAULT_SUBSTEPS if none cheaper does."""
    out = {}
    order = sorted(cfgs, key=lambda c: (CALLS[c[0]] * c[1], c[0] != "rk4"))
    for robot in dict.fromkeys(v["robot"] for v in table.values()):
        rows = [v for v in table.values() if v["robot"] == robot and v["stated"] is None]
        ok = [c for c in order if all(v["runs"][label(*c)]["fig_change_10"] <= TOL_RAD for v in rows)]
        out[robot] = (ok + [("rk4", DEFAULT_SUBSTEPS)])[0] if rows else None
    return out


def cell(x):
    return "differs" if x == float("inf") else f"{x:.1e}"


def column(c):
    return f"RK4 N = {c[1]}" if c[0] == "rk4" else f"Tsit5 N = {c[1]}"


def write_doc(path, table, chosen, in_use, cfgs, wall_s, jobs):
    head = "| scenario | " + " | ".join(column(c) for c in cfgs) + " |"
    rule = "|---" * (len(cfgs) + 1) + "|"
    ref_rows, base_rows = [head, rule], [head, rule]
    for s, v in table.items():
        pin = f" (states {v['stated']})" if v["stated"] is not None else ""
        ref_rows.append(f"| {s}{pin} | " + " | ".join(f"{cell(r['traj_dev_ref'])} / {cell(r['fig_change_ref'])}"
                                                       for r in v["runs"].values()) + " |")
        base_rows.append(f"| {s}{pin} | " + " | ".join(cell(r["fig_change_10"]) for r in v["runs"].values()) + " |")
    robots = ["| robot | fewest accel calls within 1e-9 rad of RK4 N = 10 | the robot file's sim_integrator, "
              "sim_substeps | wall s of its scenarios at RK4 N = 10 / at that choice |", "|---|---|---|---|"]
    for robot, c in chosen.items():
        names = [s for s, v in table.items() if v["robot"] == robot]
        w10 = sum(table[s]["runs"][label("rk4", DEFAULT_SUBSTEPS)]["wall_s"] for s in names)
        wn = sum(table[s]["runs"][label(*c)]["wall_s"] for s in names)
        what = f"{column(c)}, {CALLS[c[0]] * c[1]} calls" + (" (none cheaper)" if c == ("rk4", DEFAULT_SUBSTEPS) else "")
        robots.append(f"| {robot} | {what} | {in_use[robot][0]}, {in_use[robot][1]} | {w10:.1f} / {wn:.1f} |")
    rk4 = [c[1] for c in cfgs if c[0] == "rk4"]
    ts = [c[1] for c in cfgs if c[0] == "tsit5"]
    text = f"""# The plant's integrator

Regenerate (about {f"{wall_s:.0f} s" if wall_s < 120 else f"{wall_s / 60:.0f} minutes"} with {jobs} jobs on 2 cores):

```sh
make integrator-study
```

`rcs-sim` (and `rcs-batch`, which steps the same plant) integrates the plant with a fixed-step
Runge-Kutta rule at N sub-steps per 1 ms tick, the held torque constant over the tick and the
arm2's disturbance evaluated at every stage time. The rules: classic RK4 (4 N `accel` calls per
tick) and the fifth-order solution of Tsitouras's 5(4) pair, Tsit5 (6 N calls; the pair's error
estimate is not used). The rule is `--integrator rk4|tsit5`, else the robot file's
`sim_integrator`, else rk4; N is `--substeps`, else the robot file's `sim_substeps`, else 10. A
scenario may state `plant.integrator` and `plant.substeps`. Every scenario of `make run` runs in
batch (`host/tools/integrator_study.py`; batch gives the LCM lockstep run's figures, docs/batch.md)
with RK4 at N = {", ".join(map(str, rk4))}, Tsit5 at N = {", ".join(map(str, ts))}, and RK4 at a
reference of {REF_SUBSTEPS} ({1000 // REF_SUBSTEPS} us steps).

The tracking figures, all in rad (the tendon robot's degrees converted): max |e| per joint over
the run, e at the last tick, `analyze_run`'s e at 2 s, max |e| after the settle times and RMS e;
for the tendon robot max |e| of the controlled output, the final alpha and max |alpha_1| before a
fault. Discrete figures (final state, fault reason, the tick of a fault or of the first pinned
tension, du sign changes) must be equal, else a cell says `differs`.

## Error against the reference

A cell: the largest deviation of the trajectory from the reference's, max over t and joints of
|e_N(t) - e_ref(t)| (and of alpha for the tendon robot), then after the slash the largest change
of a tracking figure, both in rad.

{chr(10).join(ref_rows)}

## Change of the figures against RK4 at 10 sub-steps

A cell: the largest change of a tracking figure against the run with RK4 at N = 10, in rad.

{chr(10).join(base_rows)}

## The choice per robot

The rule and N with the fewest `accel` calls per tick whose figures stay within 1e-9 rad of RK4
at N = 10 in every scenario of the robot that does not state `plant.substeps` itself; the robot
file's `sim_integrator` and `sim_substeps` are what `rcs-sim` uses (one place;
`tests/integration/test_integrator.py` checks that they keep the figures within 1e-9 rad of RK4
at 10). Wall times are of the rcs-batch runs alone (no analysis), {jobs} in parallel on a machine
shared with other work: a rough guide.

{chr(10).join(robots)}
"""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text + NOTES)


# What the figures mean; written below the tables (the reasoning holds while the tables do).
NOTES = """
## What follows from it

- Where the loop is smooth RK4's error falls as N^-4 (the trajectory deviations against the
  reference) and Tsit5's faster, and a smooth law's figures come within 1e-9 rad of RK4 at
  N = 10 at far fewer calls. The Puma 560 takes one Tsit5 step per tick: 6 calls, 5.8e-10 rad
  from RK4 at ten, against RK4's 8 calls at two (7.5e-10). The arm2's sat and PI-sat laws at
  the 1 kHz-feasible gain meet it with RK4 at one.
- The arm2 keeps RK4 at ten: its sgn scenarios and its scenarios at the paper's gain (K about
  2000, twice the sampled-data limit of 1000, so the boundary layer chatters) are sampled relays
  whose limit cycle amplifies any difference. Their figures move by 1e-6 to 1e-2 rad with every
  other rule, even between RK4 at ten and the reference; nothing makes them reproducible to
  1e-9 rad, and docs/smc-paper.md quotes them to three digits.
- The tendon robot, whose springs and light bars make it the stiffest, takes two Tsit5 steps:
  12 calls instead of 40. RK4 at five moves its CTC figures by 1e-8 to 1e-7 rad. Against the
  reference, two Tsit5 steps are closer than RK4 at ten in every tendon scenario. Its diverging
  CTC of alpha_1 is the narrowest case: 9.6e-10 rad from RK4 at ten, which itself is 5.9e-9 rad
  from the reference (two Tsit5 steps: 5.0e-9).
- du sign changes count steps of u above 1e-6 N m only (`analyze_run.DU_FLOOR`): a held torque
  carries rounding noise of 1e-13 to 1e-9 N m, whose sign flips had counted as chatter and made
  the Puma's wrist figure depend on the rule.
- A scenario may state `plant.integrator` and `plant.substeps` (rcs-run `--set` too); the choice
  per robot counts only the scenarios that do not state `plant.substeps`.
"""


def main(argv=None):
    ap = argparse.ArgumentParser(prog="integrator_study", description=__doc__.split("\n\n")[0],
                                 epilog=__doc__.split("\n\n", 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenarios", nargs="*", metavar="SCENARIO", help="default: the Makefile's RUN_SCENARIOS")
    ap.add_argument("--build", default=str(ROOT / "build"), help="build folder (default build/)")
    ap.add_argument("--out", default=str(ROOT / "out"), help="the JSON goes to OUT/integrator/ (default out/)")
    ap.add_argument("--substeps", default=",".join(map(str, COUNTS)),
                    help=f"RK4 sub-step counts to compare (default {','.join(map(str, COUNTS))}; 10 is always run)")
    ap.add_argument("--tsit5-substeps", default=",".join(map(str, TSIT5_COUNTS)),
                    help=f"Tsit5 sub-step counts to compare (default {','.join(map(str, TSIT5_COUNTS))}; '' for none)")
    ap.add_argument("--jobs", type=int, default=2, help="batch runs in parallel (default 2)")
    ap.add_argument("--doc", default=str(ROOT / "docs/integrator.md"), help="Markdown page to write ('' for none)")
    a = ap.parse_args(argv)
    try:
        counts = sorted({int(x) for x in a.substeps.split(",")} | {DEFAULT_SUBSTEPS})
        ts_counts = sorted({int(x) for x in a.tsit5_substeps.split(",") if x.strip()})
        if min(counts + ts_counts) < 1:
            raise ValueError
    except ValueError:
        print(f"integrator_study: --substeps/--tsit5-substeps: a comma list of whole numbers >= 1, not "
              f"{a.substeps!r}/{a.tsit5_substeps!r}", file=sys.stderr)
        return 2
    if not (Path(a.build) / "bin/rcs-batch").exists():
        print(f"integrator_study: {Path(a.build) / 'bin/rcs-batch'} is missing: run `make all`", file=sys.stderr)
        return 2
    try:
        names = a.scenarios or make_run_scenarios()
        bad = [s.name for s in map(scenarios.load, names) if s.clock != "lockstep" or s.section("faults")]
    except (scenarios.ScenarioError, ValueError, OSError) as e:
        print(f"integrator_study: {e}", file=sys.stderr)
        return 2
    if bad:
        print(f"integrator_study: batch runs lockstep scenarios without faults, not {', '.join(bad)}", file=sys.stderr)
        return 2
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory() as work:
        try:
            table, chosen, in_use = study(names, counts, a.build, work, a.jobs, lambda m: print(m, flush=True),
                                          ts_counts)
        except scenario.RunError as e:
            print(f"integrator_study: {e}", file=sys.stderr)
            return 1
    wall = time.monotonic() - t0
    for robot, c in chosen.items():
        print(f"{robot}: fewest accel calls within {TOL_RAD:g} rad of RK4 at 10: {label(*c)}; "
              f"rcs-sim takes {label(*in_use[robot])} (the robot file)")
    out = Path(a.out) / "integrator"
    out.mkdir(parents=True, exist_ok=True)
    (out / "integrator.json").write_text(json.dumps({"reference_substeps": REF_SUBSTEPS, "tol_rad": TOL_RAD,
                                                     "chosen": chosen, "in_use": in_use, "scenarios": table}, indent=1) + "\n")
    if a.doc:
        write_doc(Path(a.doc), table, chosen, in_use, configs(counts, ts_counts), wall, a.jobs)
        print(f"integrator_study: wrote {a.doc}, {out / 'integrator.json'} ({wall:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
