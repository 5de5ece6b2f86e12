#!/usr/bin/env python3
"""integrator_study [SCENARIO...]: the plant's integrator, chosen with numbers. Each scenario of
`make run` (default: the Makefile's RUN_SCENARIOS) runs in batch (rcs-batch, the figures of the
LCM lockstep run) with rcs-sim's RK4 at N sub-steps per 1 ms tick and at a fine reference.

Per scenario and N it reports the largest deviation of the closed-loop trajectory from the
reference's (max over t and joints of |e_N(t) - e_ref(t)|, and of alpha for the tendon robot),
the largest change of the tracking figures against the reference's and against those at the
current default of 10 sub-steps, and per robot the cheapest N whose figures stay within 1e-9 rad
of those at 10 in every one of its scenarios that does not state plant.substeps itself. Writes
docs/integrator.md and out/integrator/integrator.json.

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


def run_one(name, n, build, work):
    """One batch run of a scenario at n sub-steps (None: the scenario's and robot's own choice)."""
    scn = scenarios.load(name, [] if n is None else [f"plant.substeps={n}"])
    log = Path(work) / f"{scn.name}_{n or 'default'}.lcmlog"
    t0 = time.monotonic()
    res = scenario.run_scenario_batch(log, scn, build)
    wall = time.monotonic() - t0
    if res["sim_rc"] != 0 or res["fw_rc"] not in (0, 3):
        tail = (res["fw_stderr"] + res["sim_stderr"]).strip().splitlines()[-1:]
        raise scenario.RunError(f"{name} at {n} sub-steps: rcs-batch exit {res['rc']}: {' '.join(tail)}")
    rad, discrete, traj = figures(scn, log)
    substeps = plant_substeps(log)
    log.unlink()
    return {"rad": rad, "discrete": discrete, "traj": traj, "wall_s": wall, "substeps": substeps}


def plant_substeps(log):
    """The RK4 steps per period the run's plant used (its PLANT_CONFIG)."""
    msgs, _ = analyze_run.read_log(str(log))
    return int(analyze_run._params(msgs["PLANT_CONFIG"][-1])["substeps"])


def robot_substeps(name, build, work):
    """What rcs-sim takes for the robot of a scenario when neither it nor the scenario states a
    count (the robot file's sim_substeps), from a short batch run's PLANT_CONFIG."""
    scn = scenarios.load(name, ["duration_s=0.01"])
    scn.data.get("plant", {}).pop("substeps", None)
    log = Path(work) / f"{scn.name}_probe.lcmlog"
    res = scenario.run_scenario_batch(log, scn, build)
    if res["sim_rc"] != 0:
        raise scenario.RunError(f"{name}: rcs-batch exit {res['rc']}: {res['sim_stderr'].strip()[-200:]}")
    n = plant_substeps(log)
    log.unlink()
    return n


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


def study(names, counts, build, work, jobs=2, progress=print):
    """{scenario: {"robot", "stated", "runs": {n: row}}} and per robot its choice."""
    todo = [(s, n) for s in names for n in sorted(set(counts) | {DEFAULT_SUBSTEPS, REF_SUBSTEPS})]
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        runs = dict(zip(todo, pool.map(lambda sn: run_one(sn[0], sn[1], build, work), todo)))
    table = {}
    in_use = {}
    for s in names:
        robot = scenarios.load(s).robot
        if robot not in in_use:
            in_use[robot] = robot_substeps(s, build, work)
        scn = scenarios.load(s)
        ref, base = runs[(s, REF_SUBSTEPS)], runs[(s, DEFAULT_SUBSTEPS)]
        table[s] = {"robot": scn.robot, "stated": stated_substeps(scn),
                    "runs": {n: compare(runs[(s, n)], ref, base) for n in counts}}
        progress(f"{s:<24} " + "  ".join(f"{n}: {row['traj_dev_ref']:.1e}/{row['fig_change_ref']:.1e}/"
                                         f"{row['fig_change_10']:.1e}" for n, row in table[s]["runs"].items()))
    return table, choose(table, counts), in_use


def choose(table, counts):
    """Per robot: the cheapest N whose figures stay within TOL_RAD of those at 10 in every scenario of
    the robot that does not state its own plant.substeps; DEFAULT_SUBSTEPS if none cheaper does."""
    out = {}
    for robot in dict.fromkeys(v["robot"] for v in table.values()):
        rows = [v for v in table.values() if v["robot"] == robot and v["stated"] is None]
        ok = [n for n in sorted(counts) if all(v["runs"][n]["fig_change_10"] <= TOL_RAD for v in rows)]
        out[robot] = min(ok + [DEFAULT_SUBSTEPS]) if rows else None
    return out


def cell(x):
    return "differs" if x == float("inf") else f"{x:.1e}"


def write_doc(path, table, chosen, in_use, counts, wall_s, jobs):
    head = "| scenario | " + " | ".join(f"N = {n}" for n in counts) + " |"
    rule = "|---" * (len(counts) + 1) + "|"
    ref_rows, base_rows = [head, rule], [head, rule]
    for s, v in table.items():
        pin = f" (states {v['stated']})" if v["stated"] is not None else ""
        ref_rows.append(f"| {s}{pin} | " + " | ".join(f"{cell(r['traj_dev_ref'])} / {cell(r['fig_change_ref'])}"
                                                       for r in v["runs"].values()) + " |")
        base_rows.append(f"| {s}{pin} | " + " | ".join(cell(r["fig_change_10"]) for r in v["runs"].values()) + " |")
    robots = ["| robot | cheapest N within 1e-9 rad of N = 10 | sim_substeps of the robot file | "
              "wall s of its scenarios at N = 10 / at that N |", "|---|---|---|---|"]
    for robot, n in chosen.items():
        names = [s for s, v in table.items() if v["robot"] == robot]
        w10 = sum(table[s]["runs"][DEFAULT_SUBSTEPS]["wall_s"] for s in names)
        wn = sum(table[s]["runs"][n]["wall_s"] for s in names) if n in counts else float("nan")
        robots.append(f"| {robot} | {n if n != DEFAULT_SUBSTEPS else '10 (none cheaper)'} | "
                      f"{in_use[robot]} | {w10:.1f} / {wn:.1f} |")
    text = f"""# The plant's integrator

Regenerate (about {wall_s / 60:.0f} minutes with {jobs} jobs on 2 cores):

```sh
make integrator-study
```

`rcs-sim` (and `rcs-batch`, which steps the same plant) integrates the plant with classic RK4 at
N sub-steps per 1 ms tick, the held torque constant over the tick and the arm2's disturbance
evaluated at every stage time: 4 N `accel` calls per tick. N is `--substeps`, else the robot
file's `sim_substeps`, else 10; a scenario may state `plant.substeps`. Every scenario of `make run`
runs in batch (`host/tools/integrator_study.py`; batch gives the LCM lockstep run's figures, docs/batch.md)
at N = {", ".join(map(str, counts))} and at a reference of {REF_SUBSTEPS} ({1000 // REF_SUBSTEPS} us steps).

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

## Change of the figures against the default of 10 sub-steps

A cell: the largest change of a tracking figure against the run at N = 10, in rad.

{chr(10).join(base_rows)}

## The choice per robot

The cheapest N whose figures stay within 1e-9 rad of those at N = 10 in every scenario of the
robot that does not state `plant.substeps` itself; the robot file's `sim_substeps` is what
`rcs-sim` uses (one place; `tests/integration/test_integrator.py` checks that it keeps the
figures within 1e-9 rad of a finer run). Wall times are of the rcs-batch runs alone (no
analysis), {jobs} in parallel on a machine shared with other work: a rough guide.

{chr(10).join(robots)}
"""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text + NOTES)


# What the figures mean; written below the tables (the reasoning holds while the tables do).
NOTES = """
## What follows from it

- Where the loop is smooth RK4's error falls as N^-4 (the trajectory deviations against the
  reference), and a smooth law's figures come within 1e-9 rad of those at N = 10 at far fewer
  steps: the Puma 560 at two (three leave a margin of about 7x), the arm2's sat and PI-sat laws at
  the 1 kHz-feasible gain at one.
- The arm2 keeps ten: its sgn scenarios and its scenarios at the paper's gain (K about 2000, twice
  the sampled-data limit of 1000, so the boundary layer chatters) are sampled relays whose limit
  cycle amplifies any difference. Their figures move by 1e-6 to 1e-2 rad at every other N, even
  between 10 and the reference; no step count makes them reproducible to 1e-9 rad, and
  docs/smc-paper.md quotes them to three digits.
- The tendon robot, whose springs and light bars make it the stiffest, keeps ten: five move its
  CTC figures by 1e-8 to 1e-7 rad. Its diverging CTC of alpha_1 is 6e-9 rad from the reference
  even at ten.
- A scenario may state `plant.substeps` (rcs-run `--set plant.substeps=N` too); the choice per
  robot counts only the scenarios that do not.
"""


def main(argv=None):
    ap = argparse.ArgumentParser(prog="integrator_study", description=__doc__.split("\n\n")[0],
                                 epilog=__doc__.split("\n\n", 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenarios", nargs="*", metavar="SCENARIO", help="default: the Makefile's RUN_SCENARIOS")
    ap.add_argument("--build", default=str(ROOT / "build"), help="build folder (default build/)")
    ap.add_argument("--out", default=str(ROOT / "out"), help="the JSON goes to OUT/integrator/ (default out/)")
    ap.add_argument("--substeps", default=",".join(map(str, COUNTS)),
                    help=f"sub-step counts to compare (default {','.join(map(str, COUNTS))}; 10 is always run)")
    ap.add_argument("--jobs", type=int, default=2, help="batch runs in parallel (default 2)")
    ap.add_argument("--doc", default=str(ROOT / "docs/integrator.md"), help="Markdown page to write ('' for none)")
    a = ap.parse_args(argv)
    try:
        counts = sorted({int(x) for x in a.substeps.split(",")} | {DEFAULT_SUBSTEPS})
        if min(counts) < 1:
            raise ValueError
    except ValueError:
        print(f"integrator_study: --substeps: a comma list of whole numbers >= 1, not {a.substeps!r}", file=sys.stderr)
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
            table, chosen, in_use = study(names, counts, a.build, work, a.jobs, lambda m: print(m, flush=True))
        except scenario.RunError as e:
            print(f"integrator_study: {e}", file=sys.stderr)
            return 1
    wall = time.monotonic() - t0
    for robot, n in chosen.items():
        print(f"{robot}: cheapest N within {TOL_RAD:g} rad of N = 10: {n}; rcs-sim takes {in_use[robot]} (the robot file)")
    out = Path(a.out) / "integrator"
    out.mkdir(parents=True, exist_ok=True)
    (out / "integrator.json").write_text(json.dumps({"reference_substeps": REF_SUBSTEPS, "tol_rad": TOL_RAD,
                                                     "chosen": chosen, "in_use": in_use, "scenarios": table}, indent=1) + "\n")
    if a.doc:
        write_doc(Path(a.doc), table, chosen, in_use, counts, wall, a.jobs)
        print(f"integrator_study: wrote {a.doc}, {out / 'integrator.json'} ({wall:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
