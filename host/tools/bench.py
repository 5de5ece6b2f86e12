#!/usr/bin/env python3
"""`make bench`: timing figures measured on this machine. The 2-link PI-sat
scenario in real-time mode (firmware and simulator each ticking at 1 kHz on
absolute CLOCK_MONOTONIC deadlines) for 10 s over LCM; prints the firmware's
tick period error distribution (lateness of each wake-up against its
deadline), compute time and overruns from its CTRL_STATUS channel, and writes
them to out/bench/realtime_arm2.json.

Then the Puma 560 dynamics (puma560()): per-call times of our host library
(rcs::rne, inertia, accel, fkine, jacob0, gravload) and the firmware's C
Newton-Euler against Pinocchio's C++ API and roboticstoolbox-python in the
same run, after checking that all of them compute the same numbers, and the
wall time of fdyn (the Puma collapsing under gravity from qz for 2 s, no
friction) against the toolbox's fdyn, each at a stated final-state error
against a fine fixed-step reference; written to out/bench/puma560.json.

Then the same Puma from Python (python_puma560(), host/bench/bench_python.py
in build/venv): the rcs package against roboticstoolbox-python and pin, per
call and batched; written to out/bench/python.json.
First the lockstep closed loop's ratio to real time over LCM and in batch
(rcs-batch), arm2 and Puma 560, with the per-tick cost breakdown
(host/tools/bench_lockstep.py, out/bench/lockstep.json).
Figures on shared machines are noisy: they are reported (medians, and ratios
against the peer measured in the same run), never asserted."""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import analyze_run  # noqa: E402
import bench_lockstep  # noqa: E402
import numpy as np  # noqa: E402
import scenario  # noqa: E402


def realtime_arm2(build, out, duration_s):
    out_dir = Path(out) / "bench"
    log = out_dir / "realtime_arm2.lcmlog"
    print(f"[bench] 2-link PI-sat, real-time mode, {duration_s:g} s over LCM ...", flush=True)
    res = scenario.run_arm2_paper(log, "smc_pi_sat", "feasible", build=build, clock="realtime",
                                  duration_s=duration_s, timeout_s=duration_s + 60)
    if res["sim_rc"] != 0 or res["fw_rc"] != 0:
        sys.stderr.write(res["fw_stderr"] + res["sim_stderr"])
        raise SystemExit("bench: the real-time run failed")
    r = analyze_run.analyze_log(str(log))
    tm, st = r["timing"], r["controller_status"]
    summary = {
        "scenario": "arm2 smc_pi_sat feasible gain, realtime",
        "duration_s": r["duration_s"],
        "ticks": st["ticks"],
        "period_error_us": {"p50": tm["period_err_p50_us"], "p99": tm["period_err_p99_us"],
                            "p99.9": tm["period_err_p999_us"], "max": tm["period_err_max_us"]},
        "compute_us": {"p50": tm["compute_p50_us"], "p99": tm["compute_p99_us"], "max": tm["compute_max_us"]},
        "overruns": tm["overruns"],
        "link_quality": tm["link_quality"],
        "bridged_ticks": st["bridged_ticks"],
        "e_at_2s_rad": r["e_at_2s"],
        "max_abs_e_after_0_5s_rad": r["max_abs_e_after_0_5s"],
        "final_state": r["final_state"],
    }
    (out_dir / "realtime_arm2.json").write_text(json.dumps(analyze_run.json_safe(summary), indent=2) + "\n")
    pe, ct = summary["period_error_us"], summary["compute_us"]
    print(f"  ticks {summary['ticks']}, overruns {summary['overruns']}, link quality {summary['link_quality']:.3f} "
          f"(bridged ticks {summary['bridged_ticks']})")
    print(f"  period error (us): p50 {pe['p50']:.0f}  p99 {pe['p99']:.0f}  p99.9 {pe['p99.9']:.0f}  max {pe['max']:.1f}")
    print(f"  compute time (us): p50 {ct['p50']:.0f}  p99 {ct['p99']:.0f}  max {ct['max']:.1f}")
    print(f"  tracking: e at 2 s {analyze_run._fmt(r['e_at_2s'][0])}, {analyze_run._fmt(r['e_at_2s'][1])} rad; "
          f"final state {r['final_state']}")
    print(f"[bench] wrote {out_dir / 'realtime_arm2.json'}")


# ---- Puma 560 dynamics: ours against Pinocchio (C++) and roboticstoolbox-python ----------------
REPO = Path(__file__).resolve().parents[2]
PUMA_ROBOT = "host/robots/puma560.robot"
PUMA_STATES = 8          # random states, the same for every implementation (checks and timing loops)
AGREE_TOL = 1e-9         # max abs difference, scaled by max(1, max abs value) of the quantity
GB_REPS = 10             # Google Benchmark repetitions (medians over them)
GB_MIN_TIME = 0.1        # s per repetition
FDYN_T = 2.0             # the Toolbox paper's fdyn: 2 s from qz, zero torque
FDYN_REF_H = 1e-5        # reference: fixed-step RK4 of 200,000 steps (checked against 2 h and Pinocchio)
# (what, our benchmark, Pinocchio's, RTB-python's): each row also names what the peer calls
PUMA_ROWS = [
    ("rne: rcs::rne", "rcs/rne", "rne", "rne"),
    ("rne: firmware fw_serial_rne", "fw/rne", "rne", "rne"),
    ("inertia: rcs::inertia", "rcs/inertia", "inertia", "inertia"),
    ("inertia: firmware fw_serial_inertia", "fw/inertia", "inertia", "inertia"),
    ("accel: rcs::accel", "rcs/accel", "accel", "accel"),
    ("fkine: rcs::fkine", "rcs/fkine", "fkine", "fkine"),
    ("jacob0: rcs::jacob0", "rcs/jacob0", "jacob0", "jacob0"),
    ("gravload: rcs::gravload", "rcs/gravload", "gravload", "gravload"),
]
PEER_NAMES = {
    "pinocchio": {"rne": "rnea", "inertia": "crba (upper triangle)", "accel": "aba",
                  "fkine": "forwardKinematics + updateFramePlacement", "jacob0": "computeFrameJacobian "
                  "(LOCAL_WORLD_ALIGNED)", "gravload": "computeGeneralizedGravity"},
    "rtb-python": {"rne": "rne (frne C extension)", "inertia": "inertia (rne, n columns)",
                   "accel": "accel (Walker-Orin method 1)", "fkine": "fkine", "jacob0": "jacob0",
                   "gravload": "gravload"},
}


def _run(cmd, what, timeout=600):
    """Runs cmd, returns stdout; a failure is an error naming what failed."""
    p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, cwd=REPO, timeout=timeout)
    if p.returncode != 0:
        raise RuntimeError(f"{what} failed (exit {p.returncode}): {' '.join(map(str, cmd))}\n"
                           f"{p.stderr.strip()[-2000:]}")
    return p.stdout


def _log_tail(path, n=2):
    try:
        lines = [l for l in Path(path).read_text().splitlines() if l.strip()]
        return " | ".join(lines[-n:]) if lines else ""
    except OSError:
        return ""


def _peers(build):
    """Which peers are there, and for a missing one why (from the make rules' logs)."""
    bdir = Path(build) / "bench"
    peers = {}
    pin = Path(build) / "bin" / "bench_pinocchio"
    if pin.exists():
        peers["pinocchio"] = {"ok": True, "bin": str(pin)}
    else:
        why = _log_tail(bdir / "bench_pinocchio.log") or "not built (`make bench` builds it)"
        venv = _log_tail(bdir / "venv.log")
        peers["pinocchio"] = {"ok": False, "why": why + (f" [venv.log: {venv}]" if venv and "pip" in why else "")}
    vpy = Path(build) / "venv" / "bin" / "python"
    if not vpy.exists():
        peers["rtb-python"] = {"ok": False, "why": f"no venv at {vpy.parent.parent} ({_log_tail(bdir / 'venv.log') or '`make bench` creates it'})"}
    else:
        p = subprocess.run([str(vpy), "-c", "import roboticstoolbox, scipy, numpy; print(roboticstoolbox.__version__)"],
                           capture_output=True, text=True, cwd=REPO)
        if p.returncode == 0:
            peers["rtb-python"] = {"ok": True, "python": str(vpy), "version": p.stdout.strip()}
        else:
            err = [l for l in p.stderr.splitlines() if l.strip()]
            peers["rtb-python"] = {"ok": False, "why": f"import roboticstoolbox failed in {vpy}: "
                                   f"{err[-1] if err else '?'} (pip log: {bdir / 'venv.log'})"}
    return peers


def _write_states(path, robot_file, count, seed=560):
    """count states (q within the joint limits, qd, qdd and tau uniform) in the plain format every
    implementation reads: 'count n' then per state the lines q, qd, qdd, tau."""
    f = {}
    for line in Path(robot_file).read_text().splitlines():
        line = line.split("#", 1)[0]
        if "=" in line:
            k, v = (x.strip() for x in line.split("=", 1))
            if v.startswith("["):
                f[k] = np.array([float(x) for x in v.strip("[]").split(",")])
    lo, hi = f["q_min_rad"], f["q_max_rad"]
    n = len(lo)
    rng = np.random.default_rng(seed)
    rows = [f"{count} {n}"]
    for _ in range(count):
        for v in (rng.uniform(lo, hi), rng.uniform(-2, 2, n), rng.uniform(-5, 5, n),
                  rng.uniform(-0.3, 0.3, n) * f["tau_max_nm"]):
            rows.append(" ".join(f"{x:.17g}" for x in v))
    Path(path).write_text("\n".join(rows) + "\n")


def _agreement(ours, theirs, keys):
    """Per quantity: max abs difference over the states, the scale (max abs value) and ok."""
    res = {}
    for k, ko in keys:
        d = max(float(np.max(np.abs(np.asarray(a[ko]) - np.asarray(b[k])))) for a, b in zip(ours, theirs))
        scale = max(float(np.max(np.abs(np.asarray(a[ko])))) for a in ours)
        res[k] = {"max_abs_diff": d, "scale": scale, "ok": bool(d <= AGREE_TOL * max(1.0, scale))}
    return res


def _gbench(binary, states, what):
    out = _run([binary, "--robot", PUMA_ROBOT, "--states", states, f"--benchmark_repetitions={GB_REPS}",
                "--benchmark_report_aggregates_only=true", "--benchmark_format=json",
                f"--benchmark_min_time={GB_MIN_TIME}"], what)
    res = {}
    scale = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}
    for b in json.loads(out)["benchmarks"]:
        if b.get("run_type") != "aggregate":
            continue
        r = res.setdefault(b["run_name"], {})
        if b["aggregate_name"] == "cv":  # a fraction, whatever the time unit
            r["cv"] = b["real_time"]
        else:
            r[b["aggregate_name"] + "_ns"] = b["real_time"] * scale[b["time_unit"]]
    return res


def _state_error(r, ref):
    return {"q_max_abs_rad": float(np.max(np.abs(np.asarray(r["q"]) - ref["q"]))),
            "qd_max_abs_rad_s": float(np.max(np.abs(np.asarray(r["qd"]) - ref["qd"])))}


def _fmt_ns(v):
    return "-" if v is None else (f"{v:.0f}" if v >= 100 else f"{v:.1f}")


def puma560(build, out):
    build, out = Path(build).resolve(), Path(out).resolve()  # the tools run with the repository as cwd
    out_dir, work = out / "bench", build / "bench"
    out_dir.mkdir(parents=True, exist_ok=True)
    work.mkdir(parents=True, exist_ok=True)
    ours_bin = Path(build) / "bin" / "bench_rcs"
    if not ours_bin.exists():
        raise SystemExit(f"bench: {ours_bin} is missing: run `make bench` (it builds the Puma benchmarks)")
    print(f"[bench] Puma 560 dynamics ({PUMA_ROBOT}): ours vs Pinocchio (C++) and roboticstoolbox-python, "
          f"load average {os.getloadavg()[0]:.2f}", flush=True)
    peers = _peers(build)
    for name, p in peers.items():
        if not p["ok"]:
            print(f"  PEER MISSING: {name}: {p['why']}")
    states = out_dir / "puma560_states.txt"
    _write_states(states, REPO / PUMA_ROBOT, PUMA_STATES)
    states = str(states)

    # 1. Same numbers first: every implementation at the same states, motor inertia on, friction off.
    ours = json.loads(_run([ours_bin, "--robot", PUMA_ROBOT, "--eval", states], "bench_rcs --eval"))["states"]
    # the firmware's rne, inertia and flange position against the host library's
    agree = {"firmware vs host": _agreement(
        [{"rne": s["rne"], "inertia": s["inertia"], "fkine_pos": [s["fkine"][3], s["fkine"][7], s["fkine"][11]]}
         for s in ours],
        [{"rne": s["fw_rne"], "inertia": s["fw_inertia"], "fkine_pos": s["fw_fkine_pos"]} for s in ours],
        [("rne", "rne"), ("inertia", "inertia"), ("fkine_pos", "fkine_pos")])}
    keys = [(k, k) for k in ("rne", "inertia", "accel", "fkine", "jacob0", "gravload")]
    versions = {}
    if peers["pinocchio"]["ok"]:
        try:
            pe = json.loads(_run([peers["pinocchio"]["bin"], "--robot", PUMA_ROBOT, "--eval", states],
                                 "bench_pinocchio --eval"))
            versions["pinocchio"] = pe["version"]
            agree["pinocchio vs ours"] = _agreement(ours, pe["states"], keys)
        except RuntimeError as e:
            peers["pinocchio"] = {"ok": False, "why": str(e)}
            print(f"  PEER MISSING: pinocchio: {e}")
    if peers["rtb-python"]["ok"]:
        try:
            re_ = json.loads(_run([peers["rtb-python"]["python"], "host/bench/bench_rtb.py", "--robot", PUMA_ROBOT,
                                   "--eval", states], "bench_rtb.py --eval"))
            versions["rtb-python"] = re_["version"]
            versions["rtb-python numpy"] = re_["numpy"]
            agree["rtb-python vs ours"] = _agreement(ours, re_["states"], keys)
            agree["rtb-python vs ours"]["parameters vs robot file"] = {
                "max_abs_diff": re_["param_max_abs_diff_vs_robot_file"], "scale": 1.0,
                "ok": re_["param_max_abs_diff_vs_robot_file"] <= 1e-12}
        except RuntimeError as e:
            peers["rtb-python"] = {"ok": False, "why": str(e)}
            print(f"  PEER MISSING: rtb-python: {e}")
    print(f"  agreement at {PUMA_STATES} random states (max abs difference; motor inertia on, friction off):")
    for pair, res in agree.items():
        items = ", ".join(f"{k} {v['max_abs_diff']:.1e}{'' if v['ok'] else ' (DISAGREES)'}" for k, v in res.items())
        print(f"    {pair}: {items}")
    bad = [(pair, k) for pair, res in agree.items() for k, v in res.items() if not v["ok"]]
    if bad:
        print(f"  WARNING: disagreement beyond {AGREE_TOL:g} (scaled): {bad}; those rows get no peer figure")

    def peer_failed(name, e):
        peers[name] = {"ok": False, "why": str(e)}
        print(f"  PEER FAILED: {name}: {e}")

    def agrees(peer, fn):
        res = agree.get(f"{peer} vs ours", {})
        return fn in res and res[fn]["ok"]

    # 2. Per-call times, each implementation cycling through the same states.
    print(f"  timing: Google Benchmark, {GB_REPS} repetitions of >= {GB_MIN_TIME:g} s each (medians) ...", flush=True)
    t_ours = _gbench(ours_bin, states, "bench_rcs")
    t_pin, t_rtb = {}, {}
    if peers["pinocchio"]["ok"]:
        try:
            t_pin = _gbench(peers["pinocchio"]["bin"], states, "bench_pinocchio")
        except RuntimeError as e:
            peer_failed("pinocchio", e)
    if peers["rtb-python"]["ok"]:
        try:
            rt = json.loads(_run([peers["rtb-python"]["python"], "host/bench/bench_rtb.py", "--time", states],
                                 "bench_rtb.py --time"))["timings"]
            t_rtb = {k: {"median_ns": v["median_s"] * 1e9, "reps": v["reps"], "calls_per_rep": v["calls_per_rep"]}
                     for k, v in rt.items()}
        except RuntimeError as e:
            peer_failed("rtb-python", e)
    rows = []
    for label, ob, pk, rk in PUMA_ROWS:
        fn = ob.split("/")[1]
        o = t_ours.get(ob, {}).get("median_ns")
        p = t_pin.get(f"pinocchio/{pk}", {}).get("median_ns") if agrees("pinocchio", pk) and (
            not ob.startswith("fw/") or agree["firmware vs host"][fn]["ok"]) else None
        r = t_rtb.get(rk, {}).get("median_ns") if agrees("rtb-python", rk) and (
            not ob.startswith("fw/") or agree["firmware vs host"][fn]["ok"]) else None
        rows.append({"function": label, "ours_ns": o, "pinocchio_ns": p, "pinocchio_call": PEER_NAMES["pinocchio"][pk],
                     "pinocchio_over_ours": p / o if p and o else None, "rtb_ns": r,
                     "rtb_call": PEER_NAMES["rtb-python"][rk], "rtb_over_ours": r / o if r and o else None})

    # 3. fdyn: the Puma collapsing under gravity from qz for 2 s, zero torque, no friction.
    print(f"  fdyn: {FDYN_T:g} s from qz, zero torque, no friction; reference RK4 h = {FDYN_REF_H:g} s ...", flush=True)
    ref = json.loads(_run([ours_bin, "--robot", PUMA_ROBOT, "--fdyn-ref", FDYN_T, FDYN_REF_H], "reference"))
    ref2 = json.loads(_run([ours_bin, "--robot", PUMA_ROBOT, "--fdyn-ref", FDYN_T, 2 * FDYN_REF_H], "reference 2h"))
    refs = {"q": np.asarray(ref["q"]), "qd": np.asarray(ref["qd"])}
    fd = [dict(ref, role="reference", error=_state_error(ref, refs),
               note=f"step-halving check (vs h = {2 * FDYN_REF_H:g}): {_state_error(ref2, refs)}")]
    ref_conv = _state_error(ref2, refs)
    if peers["pinocchio"]["ok"]:
        try:
            rp = json.loads(_run([peers["pinocchio"]["bin"], "--robot", PUMA_ROBOT, "--fdyn-ref", FDYN_T,
                                  FDYN_REF_H], "Pinocchio reference"))
            fd.append(dict(rp, role="reference cross-check (independent dynamics)", error=_state_error(rp, refs)))
        except RuntimeError as e:
            peer_failed("pinocchio", e)
    rtb_fd = {}
    if peers["rtb-python"]["ok"]:
        try:
            rr = json.loads(_run([peers["rtb-python"]["python"], "host/bench/bench_rtb.py", "--fdyn", FDYN_T,
                                  "--tol", "default", "--tol", "1e-8,1e-10", "--fdyn-reps", "5"],
                                 "bench_rtb.py --fdyn"))
            rtb_fd = {(r["rtol"], r["atol"]): r for r in rr["fdyn"]}
        except RuntimeError as e:
            peer_failed("rtb-python", e)
    for method, tol in (("rk45:1e-3:1e-6", (1e-3, 1e-6)), ("rk45:1e-8:1e-10", (1e-8, 1e-10)), ("rk4:1e-3", None)):
        r = json.loads(_run([ours_bin, "--robot", PUMA_ROBOT, "--fdyn", FDYN_T, method, "--reps", "21"], "rcs::fdyn"))
        r.update(role="ours", error=_state_error(r, refs))
        fd.append(r)
        if tol in rtb_fd:
            p = rtb_fd[tol]
            p.update(role="rtb-python", error=_state_error(p, refs), rtb_over_ours_wall=p["wall_s"] / r["wall_s"])
            fd.append(p)

    # 4. Report.
    print(f"\n  Per-call time, median of {GB_REPS} (C++: Google Benchmark; RTB-python: {7} timed loops); ratio = peer / ours")
    hdr = f"  {'function':38s} {'ours (ns)':>10s} {'Pinocchio (ns)':>15s} {'ratio':>7s} {'RTB-python (us)':>16s} {'ratio':>8s}"
    print(hdr)
    print("  " + "-" * (len(hdr) - 2))
    for r in rows:
        pn = _fmt_ns(r["pinocchio_ns"]) if peers["pinocchio"]["ok"] else "missing"
        rn = f"{r['rtb_ns'] / 1e3:.1f}" if r["rtb_ns"] else ("missing" if not peers["rtb-python"]["ok"] else "-")
        pr = f"{r['pinocchio_over_ours']:.2f}" if r["pinocchio_over_ours"] else "-"
        rr_ = f"{r['rtb_over_ours']:.0f}" if r["rtb_over_ours"] else "-"
        print(f"  {r['function']:38s} {_fmt_ns(r['ours_ns']):>10s} {pn:>15s} {pr:>7s} {rn:>16s} {rr_:>8s}")
    print("  Pinocchio: " + "; ".join(f"{k} = {v}" for k, v in PEER_NAMES["pinocchio"].items()))
    print(f"\n  fdyn, the Puma collapsing under gravity from qz for {FDYN_T:g} s (no friction, motor inertia on);"
          f" error = max abs over joints of the final state vs the reference")
    hdr = f"  {'method':50s} {'wall (ms)':>10s} {'q err (rad)':>12s} {'qd err (rad/s)':>15s} {'accel calls':>12s}"
    print(hdr)
    print("  " + "-" * (len(hdr) - 2))
    for r in fd:
        if r["role"] == "reference":
            m = f"reference: RK4, h = {r['h']:g} s, rcs::accel"
        elif r["role"].startswith("reference cross"):
            m = f"cross-check: RK4, h = {r['h']:g} s, Pinocchio aba"
        elif r["role"] == "rtb-python":
            m = f"rtb-python fdyn: scipy RK45, rtol {r['rtol']:g}, atol {r['atol']:g}"
        else:
            m = r["method"].replace(" (Dormand-Prince)", "")
        extra = f"  ({r['rtb_over_ours_wall']:.0f}x ours)" if "rtb_over_ours_wall" in r else ""
        print(f"  {m:50s} {r['wall_s'] * 1e3:10.3f} {r['error']['q_max_abs_rad']:12.1e} "
              f"{r['error']['qd_max_abs_rad_s']:15.1e} {r['accel_calls']:12d}{extra}")
    print(f"  reference step-halving check (h vs 2h): q {ref_conv['q_max_abs_rad']:.1e} rad, "
          f"qd {ref_conv['qd_max_abs_rad_s']:.1e} rad/s")
    print("  (ours: 1 CRBA + 1 Newton-Euler pass + LDL^T per accel call; the toolbox's accel: 2 frne C calls, "
          "n + 1 Newton-Euler passes; the Toolbox paper's MATLAB fdyn took 1697 s on a 33 MHz 486)")
    summary = {
        "robot": PUMA_ROBOT, "states_file": os.path.relpath(states, REPO), "load_average_1min": os.getloadavg()[0],
        "options": "motor inertia on (G^2 Jm; Pinocchio armature), friction off (rtb nofriction(coulomb=True, viscous=True))",
        "compile": "g++ -O3 -DNDEBUG -std=c++17 for ours and Pinocchio", "versions": versions,
        "peers": peers, "agreement_tol_scaled": AGREE_TOL, "agreement": agree,
        "timing": {"method": f"Google Benchmark {GB_REPS} repetitions x >= {GB_MIN_TIME} s, median; "
                             "rtb-python: 7 timed loops, median", "rows": rows,
                   "raw": {"ours": t_ours, "pinocchio": t_pin, "rtb-python": t_rtb}},
        "fdyn": {"T_s": FDYN_T, "q0": "qz", "torque": "zero", "reference": {"method": ref["method"], "h": ref["h"],
                 "q": ref["q"], "qd": ref["qd"], "step_halving_diff": ref_conv}, "runs": fd},
    }
    (out_dir / "puma560.json").write_text(json.dumps(analyze_run.json_safe(summary), indent=2) + "\n")
    print(f"[bench] wrote {out_dir / 'puma560.json'}")


def python_puma560(build, out):
    """host/bench/bench_python.py in the venv that `make py` and bench.mk filled."""
    vpy = Path(build) / "venv" / "bin" / "python"
    print("[bench] Puma 560 dynamics from Python: rcs vs roboticstoolbox-python and pin ...", flush=True)
    if not vpy.exists():
        print(f"  MISSING: no venv at {vpy.parent.parent} (make py creates it)")
        return
    dest = Path(out) / "bench" / "python.json"
    p = subprocess.run([str(vpy), str(Path(__file__).resolve().parents[1] / "bench/bench_python.py"), "--json",
                        str(dest)], text=True, capture_output=True, timeout=1800)
    print(p.stdout, end="")
    if p.returncode != 0:
        print(f"  FAILED: bench_python.py exited {p.returncode}: {p.stderr.strip().splitlines()[-1:]}")
        return
    print(f"[bench] wrote {dest}")


def identification(build, out, duration_s=60.0):
    """Time rcs-ident on 60 s of 1 kHz Puma 560 log
    (a synthetic run with known truth: rcs-ident synth, 2^20-count encoders,
    1 % torque noise), median of 3, with the same run's log read timed alone."""
    build = Path(build) if Path(build).is_absolute() else REPO / build
    out_dir = Path(out) / "bench"
    out_dir.mkdir(parents=True, exist_ok=True)
    ident = build / "bin/rcs-ident"
    robot = REPO / "host/robots/puma560.robot"
    exc = REPO / "identification/excitations/puma560.exc"
    log = out_dir / "puma560_60s.lcmlog"
    print(f"[bench] identification: {duration_s:g} s of 1 kHz Puma 560 log ...", flush=True)
    _run([str(ident), "synth", "--robot", str(robot), "--excitation", str(exc), "--duration", str(duration_s),
          "--encoder-counts", "1048576", "--tau-noise-rel", "0.01", "--seed", "1", "--out", str(log)], "rcs-ident synth")
    walls = []
    for i in range(3):
        t0 = time.monotonic()
        _run([str(ident), "identify", "--robot", str(robot), "--log", str(log), "--quiet",
              "--report", str(out_dir / "puma560_ident")], "rcs-ident identify")
        walls.append(time.monotonic() - t0)
    rep = json.loads((out_dir / "puma560_ident.json").read_text())
    summary = {"log_s": duration_s, "log_bytes": log.stat().st_size, "wall_s_median": statistics.median(walls),
               "wall_s": walls, "num_base_parameters": len(rep.get("parameters", [])), "cores": os.cpu_count()}
    print(f"  {duration_s:g} s log ({log.stat().st_size / 1e6:.0f} MB): identify {summary['wall_s_median']:.2f} s "
          f"(median of 3: {', '.join(f'{w:.2f}' for w in walls)}) on {os.cpu_count()} cores")
    (out_dir / "identification.json").write_text(json.dumps(summary, indent=1))
    log.unlink()
    print(f"[bench] wrote {out_dir / 'identification.json'}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--out", default="out")
    ap.add_argument("--duration", type=float, default=10.0, help="real-time run length in s (default 10)")
    ap.add_argument("--only", choices=["lockstep", "arm2", "puma560", "python", "ident"], help="run one part only")
    a = ap.parse_args(argv)
    if a.only in (None, "lockstep"):
        bench_lockstep.bench(a.build, a.out)
    if a.only in (None, "arm2"):
        realtime_arm2(a.build, a.out, a.duration)
    if a.only in (None, "puma560"):
        puma560(a.build, a.out)
    if a.only in (None, "python"):
        python_puma560(a.build, a.out)
    if a.only in (None, "ident"):
        identification(a.build, a.out)


if __name__ == "__main__":
    main()
