"""rcs.SerialLink against the C++ CLI rcs-robot (a separate program over the
same library: the bindings must pass arguments and results through intact),
against the Robotics Toolbox paper's printed Puma 560 values, batched against
per-call, and bad input."""
import numpy as np
import pytest

import rcs
from conftest import cli, csv

RNG = np.random.default_rng(7)


@pytest.fixture(scope="module")
def puma():
    return rcs.load("puma560")


def states(robot, k):
    lo, hi = robot.qlim
    return [(RNG.uniform(lo, hi), RNG.uniform(-2, 2, robot.n), RNG.uniform(-5, 5, robot.n)) for _ in range(k)]


def test_dynamics_agree_with_rcs_robot(puma):
    for q, qd, qdd in states(puma, 3):
        r = cli("puma560", "rne", "--q", csv(q), "--qd", csv(qd), "--qdd", csv(qdd))
        np.testing.assert_allclose(puma.rne(q, qd, qdd), r["tau"], rtol=0, atol=1e-12)
        r = cli("puma560", "inertia", "--q", csv(q))
        np.testing.assert_allclose(puma.inertia(q), r["M"], rtol=0, atol=1e-12)
        r = cli("puma560", "coriolis", "--q", csv(q), "--qd", csv(qd))
        np.testing.assert_allclose(puma.coriolis(q, qd), r["C"], rtol=0, atol=1e-12)
        r = cli("puma560", "gravload", "--q", csv(q))
        np.testing.assert_allclose(puma.gravload(q), r["tau_g"], rtol=0, atol=1e-12)
        r = cli("puma560", "accel", "--q", csv(q), "--qd", csv(qd), "--tau", csv(qdd))
        np.testing.assert_allclose(puma.accel(q, qd, qdd), r["qdd"], rtol=1e-12, atol=1e-12)
        r = cli("puma560", "rne", "--q", csv(q), "--qd", csv(qd), "--qdd", csv(qdd), "--no-friction",
                "--no-motor-inertia", "--gravity", "0,0,-1.62")
        np.testing.assert_allclose(puma.rne(q, qd, qdd, gravity=[0, 0, -1.62], motor_inertia=False, friction=False),
                                   r["tau"], rtol=0, atol=1e-12)


def test_kinematics_agree_with_rcs_robot(puma):
    for q, _, _ in states(puma, 3):
        np.testing.assert_allclose(puma.fkine(q), cli("puma560", "fkine", "--q", csv(q))["T"], rtol=0, atol=1e-14)
        np.testing.assert_allclose(puma.jacob0(q), cli("puma560", "jacob0", "--q", csv(q))["J"], rtol=0, atol=1e-14)
        np.testing.assert_allclose(puma.jacobe(q), cli("puma560", "jacobe", "--q", csv(q))["J"], rtol=0, atol=1e-14)
    qz, qr, qn = (puma.poses[k] for k in ("qz", "qr", "qn"))
    r = cli("puma560", "jtraj", "--q0", "qz", "--q1", "qr", "--steps", 7)
    j = rcs.jtraj(qz, qr, 7)
    for k in ("t", "q", "qd", "qdd"):
        np.testing.assert_allclose(getattr(j, k), r[k], rtol=0, atol=1e-14)
    r = cli("puma560", "ctraj", "--q0", "qz", "--q1", "qn", "--steps", 5)
    np.testing.assert_allclose(rcs.ctraj(puma.fkine(qz), puma.fkine(qn), 5), r["T"], rtol=0, atol=1e-14)


def test_ikine_reaches_the_pose(puma):
    qn = puma.poses["qn"]
    T = puma.fkine(qn)
    s = puma.ikine(T, q0=qn + 0.2)
    assert s.success and s.residual < 1e-10, s
    np.testing.assert_allclose(puma.fkine(s.q), T, atol=1e-10)
    r = cli("puma560", "ikine", "--T", csv(T.ravel()), "--q0", csv(qn + 0.2))
    np.testing.assert_allclose(s.q, r["q"], atol=1e-12)
    far = np.eye(4)
    far[0, 3] = 5.0
    bad = puma.ikine(far, ilimit=50)
    assert not bad.success and "out of reach" in bad.reason


# The Robotics Toolbox paper (Corke 1996, /work/shared/seeds/003), Sections 3
# and 5, for its Puma 560 (host/robots/puma560_1995.robot): printed to 4 decimals.
PRINTED = 0.5e-4 + 1e-12


def test_toolbox_paper_values():
    p = rcs.load("puma560_1995")
    np.testing.assert_allclose(p.fkine(p.poses["qz"])[:3, 3], [0.4521, -0.1254, 0.4318], atol=PRINTED)
    q = [0.1, 0.75, -2.25, 0, 0.75, 0]
    J0 = [[0.0501, -0.3031, -0.0102, 0, 0, 0], [0.7569, -0.0304, -0.0010, 0, 0, 0], [0.0000, 0.7481, 0.4322, 0, 0, 0],
          [0.0000, 0.0998, 0.0998, 0.9925, 0.0998, 0.6782], [0.0000, -0.9950, -0.9950, 0.0996, -0.9950, 0.0681],
          [1.0000, 0.0000, 0.0000, 0.0707, 0.0000, 0.7317]]
    Jn = [[0.0918, -0.7328, -0.3021, 0, 0, 0], [0.7481, 0.0000, 0.0000, 0, 0, 0], [0.0855, 0.3397, 0.3092, 0, 0, 0],
          [-0.6816, 0, 0, 0.6816, 0, 0], [-0.0000, -1.0000, -1.0000, -0.0000, -1.0000, 0],
          [0.7317, 0.0000, 0.0000, 0.7317, 0.0000, 1.0000]]
    np.testing.assert_allclose(p.jacob0(q), J0, atol=PRINTED)
    np.testing.assert_allclose(p.jacobe(q), Jn, atol=PRINTED)
    assert p.manipulability(q) == pytest.approx(0.0632, abs=PRINTED)
    np.testing.assert_allclose(np.linalg.solve(p.jacobe(q), [0.1, 0, 0, 0, 0, 0]),
                               [0.0000, -0.2495, 0.2741, 0.0000, -0.0246, 0.0000], atol=PRINTED)


def test_equation_of_motion_identities(puma):
    """rne = M qdd + C qd + G + F (eq. 6), from separately computed terms."""
    for q, qd, qdd in states(puma, 5):
        rhs = puma.inertia(q) @ qdd + puma.coriolis(q, qd) @ qd + puma.gravload(q) + puma.friction(qd)
        np.testing.assert_allclose(puma.rne(q, qd, qdd), rhs, rtol=0, atol=1e-10)
        np.testing.assert_allclose(puma.accel(q, qd, puma.rne(q, qd, qdd)), qdd, rtol=0, atol=1e-9)


def test_batched_equals_per_call(puma):
    S = states(puma, 40)
    Q, QD, QDD = (np.array([s[i] for s in S]) for i in range(3))
    for name, args in [("rne", (Q, QD, QDD)), ("inertia", (Q,)), ("coriolis", (Q, QD)), ("gravload", (Q,)),
                       ("accel", (Q, QD, QDD)), ("fkine", (Q,)), ("jacob0", (Q,)), ("jacobe", (Q,)),
                       ("friction", (QD,)), ("manipulability", (Q,))]:
        f = getattr(puma, name)
        batch = f(*args)
        single = np.array([f(*(a[i] for a in args)) for i in range(len(Q))])
        assert batch.shape == single.shape, name
        assert np.array_equal(batch, single), name
    # An unbatched argument is shared by every row.
    z = np.zeros(puma.n)
    assert np.array_equal(puma.rne(Q, z, z), np.array([puma.rne(q, z, z) for q in Q]))
    Ts = puma.fkine(Q)
    ik = puma.ikine(Ts, q0=Q + 0.05)
    assert ik.q.shape == Q.shape and ik.success.shape == (len(Q),)
    single = puma.ikine(Ts[3], q0=Q[3] + 0.05)
    assert np.array_equal(ik.q[3], single.q)


def test_inputs_lists_ints_and_views(puma):
    q = puma.poses["qn"]
    ref = puma.rne(q, np.ones(6), np.ones(6))
    assert np.array_equal(puma.rne(list(q), [1] * 6, (1, 1, 1, 1, 1, 1)), ref)
    big = np.zeros((3, 12))
    big[:, ::2] = q
    Q = big[:, ::2]  # a non-contiguous view
    assert np.array_equal(puma.rne(Q, np.ones(6), np.ones(6))[1], ref)


def test_fdyn(puma):
    qn = puma.poses["qn"]
    r = puma.fdyn(0.05, qn, Q=puma.gravload(qn), friction=False)
    assert r.success and r.t[-1] == pytest.approx(0.05)
    np.testing.assert_allclose(r.q[-1], qn, atol=1e-9)  # held by its gravity load: stays
    tau = np.zeros(6)
    calls = []
    r2 = puma.fdyn(0.02, qn, Q=lambda robot, t, q, qd: calls.append(t) or tau, solver="RK4", dt=1e-3, friction=False)
    assert r2.success and len(r2.t) == 21 and calls and r2.q[-1][1] != qn[1]
    with pytest.raises(ValueError, match="solver"):
        puma.fdyn(0.1, qn, solver="euler")


@pytest.mark.parametrize("call, match", [
    (lambda p: p.rne([0, 0], [0] * 6, [0] * 6), r"rne: q has shape \(2,\), expected \(6,\) or \(N, 6\)"),
    (lambda p: p.rne(np.zeros((2, 3, 6)), [0] * 6, [0] * 6), r"rne: q has shape \(2,3,6\)"),
    (lambda p: p.rne(np.zeros((4, 6)), np.zeros((3, 6)), [0] * 6), "different lengths"),
    (lambda p: p.inertia([0, 0, np.nan, 0, 0, 0]), "inertia: q has a NaN"),
    (lambda p: p.fkine(np.array([[0.0] * 6, [np.inf] + [0.0] * 5])), r"fkine: q has a NaN or infinite value \(row 1\)"),
    (lambda p: p.accel([0] * 6, [0] * 6, ["a"] * 6), "accel: torque is not an array of numbers"),
    (lambda p: p.ikine(np.eye(3)), r"ikine: T has shape \(3,3\)"),
    (lambda p: p.gravload([0] * 6, gravity=[0, 0]), "gravload: gravity has shape"),
    (lambda p: rcs.jtraj([0, 0], [1, 1, 1], 5), "jtraj: qf has shape"),
    (lambda p: rcs.jtraj([0, 0], [1, 1], 1), "jtraj: "),
])
def test_bad_input_raises_value_error(puma, call, match):
    with pytest.raises(ValueError, match=match):
        call(puma)


def test_none_is_a_type_error(puma):
    with pytest.raises(TypeError, match="rne.*incompatible function arguments"):
        puma.rne(None, [0] * 6, [0] * 6)


def test_unknown_robot_and_bad_file(tmp_path):
    with pytest.raises(ValueError, match="unknown robot 'nosuch'.*puma560"):
        rcs.load("nosuch")
    with pytest.raises(ValueError, match="no robot file"):
        rcs.load(tmp_path / "missing.robot")
    f = tmp_path / "bad.robot"
    f.write_text("robot = x\nmodel = serial_dh\nnum_joints = 99\n")
    with pytest.raises(ValueError, match="bad.robot:"):
        rcs.load(f)


def test_stubs_and_docstrings():
    import inspect
    from pathlib import Path
    stub = Path(rcs.__file__).with_name("_core.pyi").read_text()
    for name in ("def rne(self, q", "def inertia(", "def coriolis(", "def gravload(", "def accel(", "def fkine(",
                 "def jacob0(", "def jacobe(", "class Arm2", "class XJoint", "def statics(", "def ctraj("):
        assert name in stub, name
    assert "Newton-Euler" in rcs.SerialLink.rne.__doc__
    assert "Levenberg-Marquardt" in inspect.getdoc(rcs.SerialLink.ikine)


def test_nofriction(puma):
    q, qd, qdd = puma.poses["qn"], np.full(6, 0.5), np.ones(6)
    nf = puma.nofriction(coulomb=True, viscous=True)
    np.testing.assert_array_equal(nf.rne(q, qd, qdd), puma.rne(q, qd, qdd, friction=False))
    assert np.all(nf.friction(qd) == 0) and np.any(puma.friction(qd) != 0)
    coulomb_only = puma.nofriction()  # the toolbox's default: Coulomb off, viscous kept
    np.testing.assert_allclose(coulomb_only.friction(qd), puma.friction(qd) - puma.friction(np.full(6, 1e-300)),
                               rtol=1e-12, atol=1e-12)
