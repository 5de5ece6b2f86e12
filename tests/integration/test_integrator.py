"""The plant's integrator per robot (the robot file's sim_integrator and sim_substeps, read by
rcs-sim; docs/integrator.md). Where a robot takes fewer accel calls per tick than RK4 at ten steps,
every one of its `make run` scenarios keeps its tracking figures within 1e-9 rad of a run with RK4
at ten; where it keeps RK4 at ten, a cheaper count moves a figure by more. All runs in batch
(rcs-batch), whose figures are the LCM lockstep run's."""
import subprocess

import pytest

import integrator_study as study
import scenarios

TOL_RAD = 1e-9
FINE = 10
MAKE_RUN = study.make_run_scenarios()
ROBOTS = list(dict.fromkeys(scenarios.load(s).robot for s in MAKE_RUN))


@pytest.fixture(scope="module")
def batch(build):
    if not (build / "bin/rcs-batch").exists():
        pytest.fail(f"{build / 'bin/rcs-batch'} is missing: run `make all` first")
    return build


def test_every_make_run_robot_is_covered():
    assert {"arm2", "puma560", "xjoint2"} <= set(ROBOTS)


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_robot_files_rule_keeps_the_figures(batch, tmp_path, robot):
    names = [s for s in MAKE_RUN if scenarios.load(s).robot == robot and study.stated_substeps(scenarios.load(s)) is None]
    rule, n = study.robot_integration(names[0], batch, tmp_path)
    if (rule, n) == ("rk4", FINE):
        pytest.skip(f"{robot} keeps RK4 at {n} steps per period (test_a_cheaper_count_moves_the_figures)")
    assert study.CALLS[rule] * n < study.CALLS["rk4"] * FINE
    for name in names:
        own = study.run_one(name, None, batch, tmp_path)
        fine = study.run_one(name, FINE, batch, tmp_path)
        assert (own["rule"], own["substeps"]) == (rule, n)           # rcs-sim took the robot file's choice
        assert (fine["rule"], fine["substeps"]) == ("rk4", FINE)
        change = study.figure_change(own, fine)
        assert change <= TOL_RAD, f"{name} with {rule} at {n} steps: a figure moves by {change:.2e} rad from RK4 at {FINE}"


# Each robot's choice is the cheapest: a scenario of the robot whose figures move by more than
# 1e-9 rad with the next cheaper rule (RK4 at five for the arm2, which keeps RK4 at ten).
@pytest.mark.parametrize("robot,name,own,cheaper", [
    ("arm2", "arm2_sgn", ("rk4", FINE), ("rk4", 5)),
    ("puma560", "puma560_pi_sat", ("tsit5", 1), ("rk4", 1)),
    ("xjoint2", "tendon_ctc_alpha2", ("tsit5", 2), ("rk4", 2)),
    ("xjoint2", "tendon_ctc_alpha2", ("tsit5", 2), ("tsit5", 1))])
def test_a_cheaper_rule_moves_the_figures(batch, tmp_path, robot, name, own, cheaper):
    assert scenarios.load(name).robot == robot
    assert study.robot_integration(name, batch, tmp_path) == own
    assert study.CALLS[cheaper[0]] * cheaper[1] < study.CALLS[own[0]] * own[1]
    change = study.figure_change(study.run_one(name, cheaper[1], batch, tmp_path, cheaper[0]),
                                 study.run_one(name, FINE, batch, tmp_path))
    assert change > TOL_RAD


def test_the_comparison_sees_a_coarse_integration(batch, tmp_path):
    """One step per period moves the Puma's SMC-PI figures by about 1.6e-8 rad."""
    coarse = study.run_one("puma560_pi_sat", 1, batch, tmp_path)
    fine = study.run_one("puma560_pi_sat", FINE, batch, tmp_path)
    assert TOL_RAD < study.figure_change(coarse, fine) < 1e-6
    assert study.figure_change(fine, fine) == 0.0


@pytest.mark.parametrize("key,value", [("sim_integrator", "euler"), ("sim_integrator", "1"),
                                       ("sim_substeps", "0"), ("sim_substeps", "2.5"), ("sim_substeps", "fast")])
def test_a_bad_simulator_key_is_one_line_exit_2(batch, tmp_path, key, value):
    text = (scenarios.ROOT / "host/robots/puma560.robot").read_text()
    robot = tmp_path / "bad.robot"
    robot.write_text(text.replace(f"\n{key} = ", f"\n{key} = {value}  # ", 1))
    p = subprocess.run([str(batch / "bin/rcs-sim"), "--robot", str(robot), "--start-pose", "qz", "--duration", "0.01"],
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == 2 and len(p.stderr.splitlines()) == 1 and key in p.stderr, p.stderr
