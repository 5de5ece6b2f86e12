"""The robot control stack from Python.

    import rcs
    puma = rcs.load("puma560")          # a robot file of host/robots, by name or path
    tau = puma.rne(q, qd, qdd)          # (6,) or, for (N, 6) inputs, (N, 6): one C++ loop
    M = puma.inertia(q)                 # (6, 6) or (N, 6, 6)
    T = puma.fkine(q)                   # 4x4 (the toolbox's SE3(...).A)

The names and argument order are roboticstoolbox-python's (rne, inertia,
coriolis, gravload, accel, fdyn, fkine, jacob0, jacobe, ikine / ikine_LM,
jtraj, ctraj). Angles in radians, SI units. Every joint-space argument is one
state (n,) or N states (N, n); results of a batch have a leading N axis.
Bad shapes, NaN/inf and unknown robots raise ValueError with one line naming
the function and the argument.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Callable, NamedTuple, Optional, Union

import numpy as np

from . import _core
from ._core import Arm2, XJoint, ctraj

__all__ = ["load", "robots", "SerialLink", "Arm2", "XJoint", "jtraj", "ctraj", "Trajectory", "IKSolution",
           "FdynResult", "ROBOTS_DIR"]

#: The robot files installed with the package (copies of host/robots/*.robot).
ROBOTS_DIR = Path(__file__).resolve().parent / "robots"


class IKSolution(NamedTuple):
    """Result of ikine: q (n,) or (N, n), success, iterations, residual |W e|, reason (why not)."""
    q: np.ndarray
    success: Union[bool, np.ndarray]
    iterations: Union[int, np.ndarray]
    residual: Union[float, np.ndarray]
    reason: Union[str, list]


class FdynResult(NamedTuple):
    """Result of fdyn: times (K,), q and qd (K, n), success, reason, accel_calls."""
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    success: bool
    reason: str
    accel_calls: int


class Trajectory(NamedTuple):
    """Result of jtraj: t (K,), q, qd, qdd (K, n)."""
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


class SerialLink(_core.SerialLink):
    """A serial-link manipulator (robot file model = serial_dh), toolbox-style DH."""

    def __init__(self, path, strict_inertia: bool = False):
        super().__init__(str(path), strict_inertia)
        self._path, self._strict = str(path), strict_inertia

    def nofriction(self, coulomb: bool = True, viscous: bool = False) -> "SerialLink":
        """A copy without Coulomb (and, with viscous=True, viscous) friction, as the toolbox's nofriction()."""
        r = SerialLink(self._path, self._strict)
        r._zero_friction(coulomb, viscous)
        return r

    def ikine(self, T, q0=None, tol: float = 1e-10, ilimit: int = 500, mask=None, joint_limits: bool = True,
              restarts: int = 0, seed: int = 1) -> IKSolution:
        """Numerical inverse kinematics by Levenberg-Marquardt (the toolbox's ikine_LM).

        T: target pose (4, 4) (or an object with .A, such as spatialmath's SE3), or (N, 4, 4).
        q0: initial guess (n,) or (N, n), default zeros. mask: (6,) 0/1 weights of [x y z rx ry rz].
        Returns IKSolution(q, success, iterations, residual, reason); arrays for a batch.
        """
        return IKSolution(*self._ikine(_matrix(T), q0, tol, int(ilimit), mask, joint_limits, int(restarts), int(seed)))

    ikine_LM = ikine

    def fdyn(self, T: float, q0, Q=None, qd0=None, solver: str = "RK45", dt: float = 1e-3, rtol: float = 1e-8,
             atol: float = 1e-10, max_step: float = 0.0, motor_inertia: bool = True,
             friction: bool = True) -> FdynResult:
        """Integrates accel from (q0, qd0) over [0, T] (the toolbox's fdyn).

        Q: None (zero torque), a constant torque (n,), or a callable Q(robot, t, q, qd) -> (n,)
        (the toolbox's signature). solver: 'RK45' (adaptive Dormand-Prince, first step dt) or 'RK4'
        (fixed step dt). Returns FdynResult(t, q, qd, success, reason, accel_calls).
        """
        if callable(Q):
            fn = Q
            Q = lambda t, q, qd: fn(self, t, q, qd)  # noqa: E731
        return FdynResult(*self._fdyn(float(T), q0, Q, qd0, solver, float(dt), float(rtol), float(atol),
                                      float(max_step), motor_inertia, friction))

    def __repr__(self):
        return f"rcs.SerialLink('{self.name}', n={self.n})"


def _matrix(T):
    return T.A if hasattr(T, "A") and not isinstance(T, np.ndarray) else T


def robots() -> list:
    """Names of the robot files installed with the package."""
    return sorted(p.stem for p in ROBOTS_DIR.glob("*.robot"))


def _robot_path(name: Union[str, os.PathLike]) -> Path:
    p = Path(name)
    if p.suffix == ".robot" or os.sep in str(name):
        if not p.is_file():
            raise ValueError(f"load: no robot file {p}")
        return p
    p = ROBOTS_DIR / f"{name}.robot"
    if not p.is_file():
        raise ValueError(f"load: unknown robot '{name}' (known: {', '.join(robots())}; or give a .robot path)")
    return p


def load(name: Union[str, os.PathLike], *, strict_inertia: bool = False, n: Optional[int] = None):
    """Loads a robot file by name (puma560, puma560_1995, arm2, xjoint2) or path.

    Returns a SerialLink (model = serial_dh), an Arm2 (planar2r) or an XJoint (xjoint;
    n overrides its number of joints). Errors in the file raise ValueError with file:line.
    """
    path = _robot_path(name)
    try:
        kind = _core._model_kind(str(path))
        if kind == "serial_dh":
            return SerialLink(str(path), strict_inertia)
        if kind == "planar2r":
            return Arm2(str(path))
        if kind == "xjoint":
            return XJoint(str(path), int(n or 0))
    except (RuntimeError, ValueError) as e:
        raise ValueError(f"load: {e}") from None
    raise ValueError(f"load: {path}: model '{kind}' is not one of serial_dh, planar2r, xjoint")


def jtraj(q0, qf, t, qd0=None, qd1=None) -> Trajectory:
    """Quintic joint-space trajectory from q0 to qf (the toolbox's jtraj), zero end accelerations.

    t: a number of steps (time is linspace(0, 1, t), velocities per unit time) or a vector of
    times (velocities per second). qd0, qd1: end velocities (default zero).
    Returns Trajectory(t, q, qd, qdd), q etc. of shape (len(t), n).
    """
    if isinstance(t, (int, np.integer)) and not isinstance(t, bool):
        t = int(t)
    return Trajectory(*_core._jtraj(q0, qf, t, qd0, qd1))
