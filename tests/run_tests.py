#!/usr/bin/env python3
"""Runs the whole suite: every gtest binary build/bin/test_* and the pytest
integration tests, and with --stages also the sanitizer stage (the gtest
binaries built with ASan + UBSan into build-asan, one entry per binary) and
the fuzz stage (each libFuzzer target of tests/fuzz for 30 s, one entry per
target); prints one closing line 'N passed, N failed'."""
import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("-k", default=None, help="pytest -k expression (integration tests only)")
    ap.add_argument("--stages", default=",".join(DEFAULT_STAGES),
                    help="comma-separated, in this order: " + ", ".join(STAGES)
                    + " (default: " + ",".join(DEFAULT_STAGES) + "; .ci/run adds asan,fuzz)")
    ap.add_argument("--asan-build", default=None, help="build folder of the asan stage (default: BUILD-asan)")
    ap.add_argument("--fuzz-seconds", type=int, default=30, help="run time of each fuzz target")
    ap.add_argument("--check", action="store_true",
                    help="the edit-compile-test loop (make check): the unit stage and the closed loops over LCM only")
    # 3 lanes (two VMs at once) measured slower on 2 shared cores: a starved
    # guest boots in minutes; 2 stays the default
    ap.add_argument("--lanes", type=int, choices=(1, 2, 3), default=2 if (os.cpu_count() or 1) >= 2 else 1,
                    help="pytest processes side by side: 2 runs the VM tests beside the rest, 3 spreads them "
                         "over two processes (default: 2 on 2+ cores)")
    a = ap.parse_args()
    build = (ROOT / a.build) if not Path(a.build).is_absolute() else Path(a.build)
    stages = [x for x in a.stages.split(",") if x]
    unknown = set(stages) - set(STAGES)
    if unknown:
        ap.error(f"unknown stages {sorted(unknown)}")
    passed = failed = 0
    t0 = time.monotonic()
    lanes = []
    if "integration" in stages:
        k = a.k or ("not realtime" if a.check else None)
        groups = lane_groups(CHECK_PATHS if a.check else INTEGRATION_PATHS, a.lanes)
        print(f"== integration (pytest, {len(groups)} lane{'s' if len(groups) > 1 else ''})", flush=True)
        # the VM lanes first, beside the unit tests: they are the longest and
        # need nothing of them, and the gtest binaries run one at a time
        lanes = start_lanes(build, k, groups[1:], first=1)
    if "unit" in stages:
        n_pass, n_fail = run_gtests(build)
        passed += n_pass
        failed += n_fail
    if "integration" in stages:
        lanes = start_lanes(build, k, groups[:1]) + lanes
        n_pass, n_fail = finish_integration(lanes)
        passed += n_pass
        failed += n_fail
    # After the normal suite, so they do not slow it down.
    if "asan" in stages:
        asan = Path(a.asan_build) if a.asan_build else Path(str(build) + "-asan")
        n_pass, n_fail = run_asan(build, asan if asan.is_absolute() else ROOT / asan)
        passed += n_pass
        failed += n_fail
    if "fuzz" in stages:
        n_pass, n_fail = run_fuzz(build, a.fuzz_seconds)
        passed += n_pass
        failed += n_fail
    print(f"suite time {time.monotonic() - t0:.0f} s")
    print(f"{passed} passed, {failed} failed")
    return 1 if failed or passed == 0 else 0


def run_gtests(build):
    passed = failed = 0
    for exe in sorted((build / "bin").glob("test_*")):
        print(f"== {exe.name}", flush=True)
        p = subprocess.run([str(exe)], capture_output=True, text=True)
        m = re.search(r"\[  PASSED  \] (\d+) test", p.stdout)
        f = re.search(r"\[  FAILED  \] (\d+) test", p.stdout)
        n_pass = int(m.group(1)) if m else 0
        n_fail = int(f.group(1)) if f else (0 if p.returncode == 0 else 1)
        passed += n_pass
        failed += n_fail
        if p.returncode != 0:
            print(p.stdout[-6000:], p.stderr[-2000:])
        print(f"   {n_pass} passed, {n_fail} failed", flush=True)
    return passed, failed


def lane_groups(paths, lanes):
    """The pytest processes: with lanes > 1 the VM test files (one TCG guest
    each at a time) run beside the rest, spread over lanes - 1 processes."""
    paths = list(paths)
    if lanes < 2 or VM_PATHS[0] not in paths or len(paths) < 2:
        return [paths]
    vm_files = sorted(str(f.relative_to(ROOT)) for f in (ROOT / VM_PATHS[0]).glob("test_*.py"))
    vm_groups = [[] for _ in range(min(lanes - 1, len(vm_files)))]
    for f in sorted(vm_files, key=lambda f: -VM_COST.get(Path(f).name, 1)):   # longest first
        min(vm_groups, key=lambda g: sum(VM_COST.get(Path(x).name, 1) for x in g)).append(f)
    return [[x for x in paths if x != VM_PATHS[0]]] + vm_groups


def start_lanes(build, k, groups, first=0):
    """A pytest process per group of paths; lane numbers from first (lane 0
    runs the non-VM tests, the VM lanes run at nice 10)."""
    env = dict(os.environ, RCS_BUILD=str(build), PYTHONDONTWRITEBYTECODE="1")
    procs = []
    (build / "pytest-tmp").mkdir(parents=True, exist_ok=True)
    for i, group in enumerate(groups, start=first):
        # a base temp folder per lane: pytest prunes older numbered ones
        cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--durations=15",
               f"--basetemp={build / 'pytest-tmp' / f'lane{i}'}", *[str(ROOT / x) for x in group]]
        if k:
            cmd += ["-k", k]
        # the VM lanes at nice 10: their lockstep runs wait out a slow tick, while
        # the real-time runs of the first lane need a core when their deadline
        # comes (SCHED_IDLE starved a guest's boot to minutes under a build)
        procs.append((group, subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                              text=True, preexec_fn=(lambda: os.nice(10)) if i > 0 else None)))
    return procs


def finish_integration(procs):
    passed = failed = 0
    for group, p in procs:
        out, err = p.communicate()
        print(f"-- {' '.join(group)}")
        print(out[-20000:], err[-4000:])
        m = re.search(r"(\d+) passed", out)
        f = re.search(r"(\d+) failed", out)
        e = re.search(r"(\d+) error", out)
        passed += int(m.group(1)) if m else 0
        n_fail = (int(f.group(1)) if f else 0) + (int(e.group(1)) if e else 0)
        if p.returncode not in (0, 5) and n_fail == 0:   # 5: no test collected (a -k filter)
            n_fail = 1
        failed += n_fail
    return passed, failed


def rel(path):
    """path relative to the repo when inside it, as the Makefile's BUILD is."""
    try:
        return str(path.relative_to(ROOT))
    except ValueError:
        return str(path)


def make(build, *args):
    """Runs make on tests/fuzz/rules.mk targets (its own make: no jobserver of a parent make)."""
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    jobs = str(os.cpu_count() or 2)
    p = subprocess.run(["make", "--no-print-directory", "-C", str(ROOT), f"-j{jobs}", f"BUILD={rel(build)}", *args],
                       env=env, capture_output=True, text=True)
    if p.returncode != 0:
        print(p.stdout[-6000:], p.stderr[-4000:])
    return p.returncode == 0


def run_asan(build, asan):
    """The gtest binaries built with ASan + UBSan (make asan-build): one entry each."""
    t0 = time.monotonic()
    print(f"== asan: building into {asan}", flush=True)
    if not make(build, "asan-build", f"ASAN_BUILD={rel(asan)}"):
        print("   asan build FAILED")
        return 0, 1
    print(f"   built in {time.monotonic() - t0:.0f} s", flush=True)
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")
    passed = failed = 0
    for exe in sorted((asan / "bin").glob("test_*")):
        t1 = time.monotonic()
        p = subprocess.run([str(exe)], capture_output=True, text=True, env=env)
        sanitizer = "Sanitizer" in p.stderr or "runtime error:" in p.stderr
        ok = p.returncode == 0 and not sanitizer
        print(f"== asan {exe.name}: {'ok' if ok else 'FAILED'} ({time.monotonic() - t1:.0f} s)", flush=True)
        if not ok:
            print(p.stdout[-4000:], p.stderr[-6000:])
        passed += ok
        failed += not ok
    print(f"   asan stage {time.monotonic() - t0:.0f} s", flush=True)
    return passed, failed


def run_fuzz(build, seconds):
    """Each libFuzzer target for `seconds` (tests/fuzz/run.sh): one entry each."""
    t0 = time.monotonic()
    print("== fuzz: building", flush=True)
    if not make(build, "fuzz-build"):
        print("   fuzz build FAILED (clang-14 and libclang-rt-14-dev installed? make deps)")
        return 0, 1
    print(f"   built in {time.monotonic() - t0:.0f} s", flush=True)
    fuzz_dir = build / "fuzz"
    passed = failed = 0
    for exe in sorted(fuzz_dir.glob("fuzz_*")):
        if not os.access(exe, os.X_OK) or exe.suffix:
            continue
        p = subprocess.run([str(ROOT / "tests/fuzz/run.sh"), str(fuzz_dir), exe.name, str(seconds)],
                           capture_output=True, text=True)
        print("== " + p.stdout.strip()[-8000:], flush=True)
        passed += p.returncode == 0
        failed += p.returncode != 0
    print(f"   fuzz stage {time.monotonic() - t0:.0f} s", flush=True)
    return passed, failed


STAGES = ("unit", "integration", "asan", "fuzz")
INTEGRATION_PATHS = ("tests/integration", "tests/hil", "tests/mcu")
VM_PATHS = ("tests/hil",)
# Rough seconds of each VM test file, to balance the VM lanes (the fault
# matrix boots one VM per robot; the rest one or two each).
VM_COST = {"test_hil_fault_matrix.py": 360, "test_hil_can_faults.py": 180, "test_hil_closed_loop.py": 130,
           "test_vm_smoke.py": 30}
# make check: the closed loops of the three robots over LCM in lockstep (no VM, no real-time run).
CHECK_PATHS = ("tests/integration/test_arm2_closed_loop.py", "tests/integration/test_puma_closed_loop.py",
               "tests/integration/test_tendon_closed_loop.py")
# `make test` runs these; CI (.ci/run) runs the sanitizer and fuzz stages after
# it, which keeps `make test` itself well inside its 20 minutes on 2 cores.
DEFAULT_STAGES = ("unit", "integration")

if __name__ == "__main__":
    sys.exit(main())
