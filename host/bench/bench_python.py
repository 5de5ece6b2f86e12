#!/usr/bin/env python3
"""The Python benchmark of `make bench` (run with build/venv's python, where
`make py` installed rcs and bench.mk the peers): the Puma 560 dynamics from
Python, rcs vs roboticstoolbox-python and Pinocchio's bindings (pin), in one
run, per call and batched, with their agreement.

All three compute "motor inertia on (G^2 Jm), friction off":
  rcs   rcs.load(host/robots/puma560.robot).nofriction(coulomb=True, viscous=True)
  rtb   rtb.models.DH.Puma560().nofriction(coulomb=True, viscous=True) (the
        file was read off this model: bench_rtb.py checks the parameters)
  pin   a pin.Model built here from the robot file (standard DH as joints RZ
        with placements, armature = G^2 Jm), as host/bench/bench_pinocchio.cpp

  bench_python.py [--states N] [--batch N] [--reps R] [--budget S] [--json FILE]
"""
import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
ROBOT = ROOT / "host/robots/puma560.robot"
FUNCTIONS = ["rne", "inertia", "accel", "gravload", "fkine", "jacob0"]


def read_robot_file(path):
    out = {}
    for line in open(path):
        line = line.split("#", 1)[0].strip()
        if "=" in line:
            k, v = (s.strip() for s in line.split("=", 1))
            try:
                out[k] = np.array([float(x) for x in v.strip("[]").split(",")]) if v.startswith("[") else float(v)
            except ValueError:
                out[k] = v
    return out


def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def pin_model(path):
    """Standard DH A_i = Rz(q_i + offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i): joint i
    is RZ in link frame {i-1}; X_i = Rz(offset) Tz(d) Tx(a) Rx(alpha) places
    body i (inertia in frame {i}) and joint i+1."""
    import pinocchio as pin
    f = read_robot_file(path)
    n = int(f["num_joints"])
    m = pin.Model()
    m.gravity.linear = np.asarray(f["gravity_vector_m_s2"])
    parent, placement = 0, pin.SE3.Identity()
    arm = np.zeros(n)
    for k in range(n):
        jid = m.addJoint(parent, pin.JointModelRZ(), placement, f"joint{k + 1}")
        Rz = rot_z(f["dh_offset"][k])
        X = pin.SE3(Rz @ rot_x(f["dh_alpha_rad"][k]), Rz @ np.array([f["dh_a_m"][k], 0, f["dh_d_m"][k]]))
        I6 = f["inertia_kgm2"][6 * k:6 * k + 6]  # Ixx Iyy Izz Ixy Iyz Ixz
        Ic = np.array([[I6[0], I6[3], I6[5]], [I6[3], I6[1], I6[4]], [I6[5], I6[4], I6[2]]])
        m.appendBodyToJoint(jid, pin.Inertia(f["mass_kg"][k], f["com_m"][3 * k:3 * k + 3], Ic), X)
        arm[k] = f["gear_ratio"][k] ** 2 * f["motor_inertia_kgm2"][k]
        parent, placement = jid, X
    m.armature = arm
    return m, placement  # the last X: link frame {n} in joint n's frame


class Pin:
    """pin's calls for the functions of the table (Python-level, one call each)."""

    def __init__(self, path):
        import pinocchio as pin
        self.pin = pin
        self.model, self.Xn = pin_model(path)
        self.data = self.model.createData()
        self.jn = self.model.njoints - 1

    def rne(self, q, qd, qdd):
        return self.pin.rnea(self.model, self.data, q, qd, qdd)

    def inertia(self, q):
        M = self.pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle

    def accel(self, q, qd, tau):
        return self.pin.aba(self.model, self.data, q, qd, tau)

    def gravload(self, q):
        return self.pin.computeGeneralizedGravity(self.model, self.data, q)

    def fkine(self, q):
        self.pin.forwardKinematics(self.model, self.data, q)
        return (self.data.oMi[self.jn] * self.Xn).homogeneous

    def jacob0(self, q):
        # The Puma's frame {6} shares joint 6's origin (a6 = d6 = 0): the joint's
        # world-aligned Jacobian is the tool point's, rows [v; omega].
        self.pin.computeJointJacobians(self.model, self.data, q)
        return self.pin.getJointJacobian(self.model, self.data, self.jn, self.pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)


def calls(lib, kind, robot):
    """{function: f(state)} for one library."""
    if kind == "rcs":
        return {"rne": lambda s: robot.rne(s[0], s[1], s[2]),
                "inertia": lambda s: robot.inertia(s[0]),
                "accel": lambda s: robot.accel(s[0], s[1], s[3]),
                "gravload": lambda s: robot.gravload(s[0]),
                "fkine": lambda s: robot.fkine(s[0]),
                "jacob0": lambda s: robot.jacob0(s[0])}
    if kind == "rtb":
        return {"rne": lambda s: robot.rne(s[0], s[1], s[2]),
                "inertia": lambda s: robot.inertia(s[0]),
                "accel": lambda s: robot.accel(s[0], s[1], s[3]),
                "gravload": lambda s: robot.gravload(s[0]),
                "fkine": lambda s: robot.fkine(s[0]).A,
                "jacob0": lambda s: robot.jacob0(s[0])}
    return {"rne": lambda s: robot.rne(*s[:3]), "inertia": lambda s: robot.inertia(s[0]),
            "accel": lambda s: robot.accel(s[0], s[1], s[3]), "gravload": lambda s: robot.gravload(s[0]),
            "fkine": lambda s: robot.fkine(s[0]), "jacob0": lambda s: robot.jacob0(s[0])}


def per_call(fn, states, budget_s, reps):
    """Median over reps of the mean time per call cycling through the states, s."""
    ns = len(states)
    t0, k = time.perf_counter(), 0
    while time.perf_counter() - t0 < 0.02 or k < ns:
        fn(states[k % ns])
        k += 1
    count = max(ns, int(budget_s / reps / ((time.perf_counter() - t0) / k)))
    samples = []
    for _ in range(reps):
        t0 = time.perf_counter()
        for i in range(count):
            fn(states[i % ns])
        samples.append((time.perf_counter() - t0) / count)
    return float(np.median(samples))


def batched(fn, reps):
    samples = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return float(np.median(samples))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--states", type=int, default=200, help="random states for agreement and per-call timing")
    ap.add_argument("--batch", type=int, default=2000, help="states per batched call")
    ap.add_argument("--reps", type=int, default=5, help="timed repetitions (median)")
    ap.add_argument("--budget", type=float, default=0.6, help="seconds per function and library, per call")
    ap.add_argument("--json", default=None, help="write the results here")
    a = ap.parse_args(argv)

    import rcs
    libs, missing = {"rcs": rcs.load(str(ROBOT)).nofriction(coulomb=True, viscous=True)}, {}
    try:
        warnings.filterwarnings("ignore")
        import roboticstoolbox as rtb
        libs["rtb"] = rtb.models.DH.Puma560().nofriction(coulomb=True, viscous=True)
    except Exception as e:  # noqa: BLE001  (a peer that does not import is reported, not fatal)
        missing["rtb"] = f"{type(e).__name__}: {e}"
    try:
        libs["pin"] = Pin(ROBOT)
    except Exception as e:  # noqa: BLE001
        missing["pin"] = f"{type(e).__name__}: {e}"
    versions = {"rcs": getattr(rcs, "__version__", "0.1.0")}
    if "rtb" in libs:
        versions["rtb"] = rtb.__version__
    if "pin" in libs:
        versions["pin"] = libs["pin"].pin.__version__

    rng = np.random.default_rng(560)
    lo, hi = libs["rcs"].qlim
    n = libs["rcs"].n
    S = [(rng.uniform(lo, hi), rng.uniform(-1, 1, n), rng.uniform(-2, 2, n), rng.uniform(-20, 20, n))
         for _ in range(a.states)]
    fns = {k: calls(None, k, r) for k, r in libs.items()}

    # Agreement: max abs difference, and scaled by 1 + |reference|.
    agree = {}
    for peer in ("rtb", "pin"):
        if peer not in libs:
            continue
        for f in FUNCTIONS:
            ours = np.array([fns["rcs"][f](s) for s in S])
            theirs = np.array([np.asarray(fns[peer][f](s)) for s in S])
            d = np.abs(ours - theirs)
            agree[f"{f}:{peer}"] = {"abs": float(d.max()), "scaled": float((d / (1 + np.abs(theirs))).max())}

    # Per call.
    t = {k: {f: per_call(fns[k][f], S, a.budget, a.reps) for f in FUNCTIONS} for k in libs}

    # Batched: rcs on (N, 6) arrays in one call; the peers in a Python loop
    # over the same N states (rtb's rne also takes (N, 6) itself: timed too).
    N = a.batch
    B = [rng.uniform(lo, hi, (N, n)), rng.uniform(-1, 1, (N, n)), rng.uniform(-2, 2, (N, n)),
         rng.uniform(-20, 20, (N, n))]
    rows = [tuple(x[i] for x in B) for i in range(N)]
    r = libs["rcs"]
    rcs_batch = {"rne": lambda: r.rne(B[0], B[1], B[2]), "inertia": lambda: r.inertia(B[0]),
                 "accel": lambda: r.accel(B[0], B[1], B[3]), "gravload": lambda: r.gravload(B[0]),
                 "fkine": lambda: r.fkine(B[0]), "jacob0": lambda: r.jacob0(B[0])}
    tb = {"rcs": {f: batched(rcs_batch[f], a.reps) / N for f in FUNCTIONS}}
    for k in ("pin", "rtb"):
        if k in libs:
            loop_reps = a.reps if k == "pin" else 1
            tb[k] = {f: batched(lambda f=f: [fns[k][f](s) for s in rows[: N if k == "pin" else N // 10]], loop_reps)
                     / (N if k == "pin" else N // 10) for f in FUNCTIONS}
    if "rtb" in libs:
        tb["rtb_rne_matrix"] = batched(lambda: libs["rtb"].rne(B[0], B[1], B[2]), 1) / N
        chk = np.abs(libs["rtb"].rne(B[0][:50], B[1][:50], B[2][:50]) - r.rne(B[0][:50], B[1][:50], B[2][:50])).max()
        agree["rne(N x 6):rtb"] = {"abs": float(chk), "scaled": float(chk)}

    res = {"robot": str(ROBOT.relative_to(ROOT)), "versions": versions, "missing": missing, "states": a.states,
           "batch": N, "reps": a.reps, "agreement": agree, "per_call_s": t, "batched_per_state_s": tb,
           "python": sys.version.split()[0]}
    report(res)
    if a.json:
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        Path(a.json).write_text(json.dumps(res, indent=1))
    return 0


def us(x):
    return f"{x * 1e6:.2f}"


def report(res):
    t, tb, v = res["per_call_s"], res["batched_per_state_s"], res["versions"]
    print(f"  Python, Puma 560 ({res['robot']}), motor inertia on, friction off; "
          + ", ".join(f"{k} {x}" for k, x in v.items()) + f"; Python {res['python']}")
    for k, why in res["missing"].items():
        print(f"  PEER MISSING: {k}: {why}")
    print(f"  per call (us, median of {res['reps']}) and ratio peer / rcs:")
    hdr = f"  {'function':10s} {'rcs':>8s} {'rtb':>10s} {'rtb/rcs':>8s} {'pin':>8s} {'pin/rcs':>8s}"
    print(hdr + "\n  " + "-" * (len(hdr) - 2))
    for f in FUNCTIONS:
        o = t["rcs"][f]
        rt = t.get("rtb", {}).get(f)
        pn = t.get("pin", {}).get(f)
        print(f"  {f:10s} {us(o):>8s} {us(rt) if rt else '-':>10s} {f'{rt / o:.1f}x' if rt else '-':>8s} "
              f"{us(pn) if pn else '-':>8s} {f'{pn / o:.2f}x' if pn else '-':>8s}")
    print(f"  batched: rcs one call on ({res['batch']}, 6) arrays vs the peers' Python loop, us per state:")
    hdr = f"  {'function':10s} {'rcs':>8s} {'pin loop':>9s} {'pin/rcs':>8s} {'rtb loop':>9s} {'rtb/rcs':>8s}"
    print(hdr + "\n  " + "-" * (len(hdr) - 2))
    for f in FUNCTIONS:
        o = tb["rcs"][f]
        pn = tb.get("pin", {}).get(f)
        rt = tb.get("rtb", {}).get(f)
        print(f"  {f:10s} {us(o):>8s} {us(pn) if pn else '-':>9s} {f'{pn / o:.1f}x' if pn else '-':>8s} "
              f"{us(rt) if rt else '-':>9s} {f'{rt / o:.0f}x' if rt else '-':>8s}")
    if "rtb_rne_matrix" in tb:
        print(f"  (rtb's own rne on the (N, 6) matrix: {us(tb['rtb_rne_matrix'])} us per state, "
              f"{tb['rtb_rne_matrix'] / tb['rcs']['rne']:.0f}x rcs)")
    worst = {k: v["scaled"] for k, v in res["agreement"].items()}
    if worst:
        print("  agreement over %d states, max |rcs - peer| / (1 + |peer|): " % res["states"]
              + ", ".join(f"{k} {x:.1e}" for k, x in worst.items()))


if __name__ == "__main__":
    sys.exit(main())
