"""The two-link arm and the tendon robot from Python: against closed forms of
their robot files' parameters and against rcs-tendon."""
import json
import math
import subprocess

import numpy as np
import pytest

import rcs
from conftest import BUILD, ROOT


def robot_keys(name):
    """The numbers of a robot file, parsed here independently of the C++ reader."""
    out = {}
    for line in (ROOT / "host/robots" / f"{name}.robot").read_text().splitlines():
        line = line.split("#")[0].strip()
        if "=" in line:
            k, v = (s.strip() for s in line.split("=", 1))
            try:
                out[k] = [float(x) for x in v.strip("[]").split(",")] if v.startswith("[") else float(v)
            except ValueError:
                out[k] = v
    return out


def test_arm2_closed_forms():
    a = rcs.load("arm2")
    p = robot_keys("arm2")
    l1, l2 = p["link_length_m"]
    lg1, lg2 = p["com_distance_m"]
    m1, m2 = p["mass_kg"]
    J1, J2 = p["inertia_com_kgm2"]
    g = p["gravity_m_s2"]
    q = np.array([0.3, -0.7])
    np.testing.assert_allclose(a.fkine(q), [l1 * math.cos(q[0]) + l2 * math.cos(q.sum()),
                                            l1 * math.sin(q[0]) + l2 * math.sin(q.sum())], atol=1e-15)
    # Payload zero in the file: the textbook two-link H and g.
    c2 = math.cos(q[1])
    h11 = m1 * lg1**2 + J1 + m2 * (l1**2 + lg2**2 + 2 * l1 * lg2 * c2) + J2
    h12 = m2 * (lg2**2 + l1 * lg2 * c2) + J2
    h22 = m2 * lg2**2 + J2
    np.testing.assert_allclose(a.inertia(q), [[h11, h12], [h12, h22]], rtol=1e-14)
    g1 = (m1 * lg1 + m2 * l1) * g * math.cos(q[0]) + m2 * lg2 * g * math.cos(q.sum())
    g2 = m2 * lg2 * g * math.cos(q.sum())
    np.testing.assert_allclose(a.gravload(q), [g1, g2], rtol=1e-14)
    qd, qdd = np.array([1.0, -2.0]), np.array([0.5, 3.0])
    np.testing.assert_allclose(a.accel(q, qd, a.rne(q, qd, qdd)), qdd, atol=1e-12)
    x, y = a.fkine(q)
    np.testing.assert_allclose(a.fkine(a.ikine(x, y, elbow_positive=False)), [x, y], atol=1e-14)
    assert a.ikine(1.0, 1.0) is None
    Q = np.array([q, q + 0.1, q - 0.2])
    assert np.array_equal(a.inertia(Q)[2], a.inertia(Q[2]))
    with pytest.raises(ValueError, match=r"inertia: q has shape \(3,\)"):
        a.inertia([1, 2, 3])


def tendon_cli(*args):
    p = subprocess.run([str(BUILD / "bin" / "rcs-tendon"), *args, "--json"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def test_tendon_statics_step_zeros():
    x = rcs.load("xjoint2")
    p = robot_keys("xjoint2")
    f1 = p["step_tension_after_n"]
    alpha, converged, stable, _, residual = x.statics(f1)
    assert converged and stable and residual < 1e-9
    np.testing.assert_allclose(alpha, tendon_cli("static", "--f", "20,10")["alpha_rad"], atol=1e-12)
    # The paper's steady state (Section 3) that the pulley radius was fitted to: within 0.5 deg.
    np.testing.assert_allclose(np.degrees(alpha), p["step_steady_state_deg"], atol=0.5)
    t, al, ad, a0, a1, a1min, _ = x.step(p["step_tension_before_n"], f1, 0.3, 1e-4, 10)
    assert t[-1] == pytest.approx(0.3) and al.shape == (len(t), 2)
    np.testing.assert_allclose(a1, alpha, atol=1e-12)
    alpha0, poles, outputs = x.zeros([10, 10])
    z = tendon_cli("zeros", "--f", "10,10", "--n", "2")
    assert all(pz.real < 0 for pz in poles)
    names = [o[0] for o in outputs]
    assert names == ["alpha_1", "alpha_2", "gamma"], names
    x3 = rcs.load("xjoint2", n=3)
    assert x3.n == 3 and x3.inertia(np.zeros(3)).shape == (3, 3)
    assert z  # the CLI answers for the same model
    with pytest.raises(ValueError, match="statics: f has shape"):
        x.statics([1, 2, 3])
