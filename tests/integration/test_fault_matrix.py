"""The fault matrix over LCM. Each robot's controller
(arm2 smc_pi_sat in the paper's scenario, the Puma 560 smc_pi_sat tracking
run, the tendon robot's tendon_ctc of alpha_2) against each fault the
simulator injects on the state channel (rcs-sim --inject-*, host/sim/faults.hpp),
one pytest id per cell. Each cell asserts its outcome (keeps tracking within a
stated factor of the clean run's figure, or faults with the stated reason
within the stated ticks) and, every time: both programs exit without a crash
(rcs-sim 0; rcs-fw 0, or 3 on a fault) and nothing is lost from the log
(tests/integration/fault_cells.py: check_log_complete).

Runs are short: 2 s of plant time in lockstep (1.5 s for the tendon robot);
the silence cells run on the 1 kHz clock (lockstep gives the firmware no clock
for its freshness check), 1.5 s. The table goes to $RCS_BUILD/fault_matrix.json
(README: "Fault matrix").

    RCS_BUILD=$PWD/build /usr/bin/python3 -m pytest -q tests/integration/test_fault_matrix.py
"""
import pytest

import fault_cells as fc

CELLS = [(robot, fault) for robot in fc.ROBOTS for fault in fc.FAULTS]


@pytest.fixture(scope="module")
def clean(build, tmp_path_factory):
    """The clean lockstep run of each robot (the reference figures), lazily."""
    d = tmp_path_factory.mktemp("fault_matrix_clean")
    cache = {}

    def get(robot):
        if robot not in cache:
            cache[robot] = fc.run_cell(build, d, robot, "clean")
            fc.check_run(cache[robot])
        return cache[robot]
    return get


@pytest.mark.parametrize("robot,fault", CELLS, ids=[f"{r}-{f}" for r, f in CELLS])
def test_fault_cell_lcm(build, tmp_path, clean, robot, fault):
    ref = clean(robot)
    cell = fc.run_cell(build, tmp_path, robot, fault)
    if fc.disturbed_realtime_miss(cell, ref):
        # a real-time cell that missed its outcome while its own counters show
        # the machine stalled it (overruns): measured again once, not judged
        (tmp_path / "again").mkdir()
        cell = fc.run_cell(build, tmp_path / "again", robot, fault)
    fc.check_run(cell)                     # no crash, log complete
    cell["_build"], cell["_ref"] = build, ref
    fc.judge(cell, ref)                    # the cell's stated outcome
    fc.record(build, cell, ref)


def test_clean_runs_track(build, clean):
    for robot in fc.ROBOTS:
        c = clean(robot)
        assert c["outcome"] == "tracking", (robot, c["outcome"], c["fw_stderr"][-800:])
        fc.record(build, c, c)


def test_inject_options_are_validated(build):
    """Clear errors, exit 2: the CAN-only bus-off over LCM, bad probabilities,
    half-given pairs, times after the run's end."""
    import subprocess
    sim = str(build / "bin/rcs-sim")
    robot = str(fc.ROOT / "host/robots/arm2.robot")
    bad = {
        ("--inject-bus-off-at", "1", "--inject-bus-off-ms", "50"): "CAN only",
        ("--inject-drop", "1.5"): "probability",
        ("--inject-duplicate", "-0.1"): "probability",
        ("--inject-silence-at", "1"): "go together",
        ("--inject-payload-step-kg", "1"): "go together",
        ("--inject-nan-ticks", "3"): "needs --inject-nan-at",
        ("--inject-freeze-at", "9"): "not before the run's end",
        ("--inject-delay-ticks", "5000"): "must be an integer",
        ("--inject-seed", "x"): "must be an integer",
    }
    for args, why in bad.items():
        p = subprocess.run([sim, "--robot", robot, *args], capture_output=True, text=True, timeout=10)
        assert p.returncode == 2, (args, p.stderr)
        assert why in p.stderr, (args, p.stderr)
    h = subprocess.run([sim, "--help"], capture_output=True, text=True, timeout=10)
    for opt in ("--inject-drop", "--inject-delay-ticks", "--inject-freeze-at", "--inject-nan-at",
                "--inject-payload-step-at", "--inject-bus-off-at", "--inject-seed", "--inject-silence-at"):
        assert opt in h.stdout, opt
