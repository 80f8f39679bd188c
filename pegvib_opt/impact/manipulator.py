"""General serial manipulator (paper 2.1–2.2, Eqs 2.2–2.4): standard Denavit–Hartenberg
kinematics, 4×4 pseudo-inertia matrices and the trace-formula mass matrix in CasADi.

Conventions
-----------
* Standard DH (as Table 2.1): ``A_i = Rz(θ_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)``; the joint
  variable adds to ``θ_i`` (revolute, ``"R"``) or to ``d_i`` (prismatic, ``"P"``).
  ``⁰T_i = A_1 ⋯ A_i``; joint ``j`` moves about / along ``z_{j-1}``.
* Link ``i``'s inertial data are expressed in frame ``i`` (the frame at the *end* of
  ``A_i``). The pseudo-inertia of Eq 2.2 is ``J_i = ∫ r̃ r̃ᵀ dm`` with ``r̃ = (x, y, z, 1)``,
  i.e. ``[[Σ, m c], [m cᵀ, m]]`` with ``Σ = ∫ r rᵀ dm = ½ tr(Ī) 1 − Ī`` and ``Ī`` the
  inertia tensor about the frame origin.
* Kinetic energy (Eq 2.2, indices as in PAPER-GUIDE.md):
  ``K = ½ Σ_i Σ_p Σ_k Tr(∂T_i/∂q_p · J_i · ∂T_iᵀ/∂q_k) q̇_p q̇_k + ½ Σ_i I_i q̇_i²`` so the mass
  matrix is ``M_jk = Σ_{i ≥ max(j,k)} Tr(U_ij J_i U_ikᵀ) + I_j δ_jk`` with
  ``U_ij = ∂⁰T_i/∂q_j = ⁰T_{j-1} Q_j ʲ⁻¹T_i`` (Uicker/Kahn). ``I_j`` is the motor (rotor)
  inertia reflected to joint ``j`` (kg m² for a revolute, kg for a prismatic joint).

SI units throughout (m, kg, rad). Everything symbolic works with ``casadi.SX`` so that
derivatives with respect to configuration *and* geometry are available.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import casadi as ca
import numpy as np

from .. import _validate as _v
from ..errors import ParameterError

__all__ = [
    "LinkInertia",
    "DHJoint",
    "SerialManipulator",
    "SymbolicManipulator",
    "dh_matrix",
    "pseudo_inertia",
]

_Q_REVOLUTE = np.array([[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]], float)
_Q_PRISMATIC = np.array([[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]], float)


def dh_matrix(alpha, a, d, theta):
    """Standard DH link transform ``Rz(θ) Tz(d) Tx(a) Rx(α)`` as a 4×4 ``casadi.SX``."""
    ct, st = ca.cos(theta), ca.sin(theta)
    ca_, sa = ca.cos(alpha), ca.sin(alpha)
    T = ca.SX.zeros(4, 4)
    T[0, 0], T[0, 1], T[0, 2], T[0, 3] = ct, -st * ca_, st * sa, a * ct
    T[1, 0], T[1, 1], T[1, 2], T[1, 3] = st, ct * ca_, -ct * sa, a * st
    T[2, 1], T[2, 2], T[2, 3] = sa, ca_, d
    T[3, 3] = 1
    return T


def pseudo_inertia(mass, com, inertia_com):
    """Pseudo-inertia ``J = ∫ r̃ r̃ᵀ dm`` (Eq 2.2) from mass, centre of mass and the
    inertia tensor about the centre of mass (all in the link frame). Works for numbers
    (returns ``numpy``) and for ``casadi.SX``."""
    if any(isinstance(x, (ca.SX, ca.MX)) for x in (mass, com, inertia_com)):
        c = ca.reshape(ca.SX(com) if not isinstance(com, ca.SX) else com, 3, 1)
        Ic = ca.SX(inertia_com) if not isinstance(inertia_com, ca.SX) else inertia_com
        Io = Ic + mass * (ca.dot(c, c) * ca.SX.eye(3) - c @ c.T)
        S = 0.5 * ca.trace(Io) * ca.SX.eye(3) - Io
        return ca.vertcat(ca.horzcat(S, mass * c), ca.horzcat(mass * c.T, mass))
    c = np.asarray(com, float).reshape(3)
    Ic = np.asarray(inertia_com, float).reshape(3, 3)
    Io = Ic + mass * (c @ c * np.eye(3) - np.outer(c, c))
    S = 0.5 * np.trace(Io) * np.eye(3) - Io
    J = np.zeros((4, 4))
    J[:3, :3], J[:3, 3], J[3, :3], J[3, 3] = S, mass * c, mass * c, mass
    return J


@dataclass(frozen=True)
class LinkInertia:
    """Inertial data of one link in its own DH frame: mass (kg), centre of mass (m) and
    the inertia tensor about the centre of mass (kg m², symmetric, physically valid)."""

    mass_kg: float
    com_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia_com_kgm2: tuple[tuple[float, float, float], ...] = (
        (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))

    def __post_init__(self):
        _v.positive("mass_kg", self.mass_kg)
        c = _v.finite_array("com_m", self.com_m)
        if c.shape != (3,):
            raise ParameterError(f"com_m must have 3 entries (got shape {c.shape})")
        inertia = _v.finite_array("inertia_com_kgm2", self.inertia_com_kgm2)
        if inertia.shape != (3, 3):
            raise ParameterError(f"inertia_com_kgm2 must be 3x3 (got shape {inertia.shape})")
        scale = max(1.0, float(np.abs(inertia).max()))
        if not np.allclose(inertia, inertia.T, atol=1e-12 * scale):
            raise ParameterError("inertia_com_kgm2 must be symmetric")
        ev = np.linalg.eigvalsh(inertia)
        tol = 1e-12 * scale
        if ev.min() < -tol or ev[0] + ev[1] < ev[2] - tol:
            raise ParameterError(
                "inertia_com_kgm2 must be positive semi-definite with principal moments "
                f"satisfying the triangle inequality (got {ev.tolist()})")
        object.__setattr__(self, "com_m", tuple(float(x) for x in c))
        object.__setattr__(self, "inertia_com_kgm2", tuple(tuple(float(x) for x in r) for r in inertia))

    @property
    def pseudo_inertia(self) -> np.ndarray:
        """The 4×4 pseudo-inertia matrix J_i of Eq 2.2."""
        return pseudo_inertia(self.mass_kg, self.com_m, self.inertia_com_kgm2)

    @classmethod
    def from_pseudo_inertia(cls, J) -> LinkInertia:
        """Inverse of :attr:`pseudo_inertia` (mass, centre of mass, inertia about it)."""
        J = np.asarray(J, float)
        if J.shape != (4, 4):
            raise ParameterError(f"pseudo-inertia must be 4x4 (got shape {J.shape})")
        m = float(J[3, 3])
        _v.positive("pseudo-inertia mass J[3,3]", m)
        c = J[:3, 3] / m
        S = 0.5 * (J[:3, :3] + J[:3, :3].T)
        Io = np.trace(S) * np.eye(3) - S
        Ic = Io - m * (c @ c * np.eye(3) - np.outer(c, c))
        return cls(m, tuple(c), tuple(map(tuple, Ic)))


@dataclass(frozen=True)
class DHJoint:
    """One joint + link: kind ``"R"`` or ``"P"``, DH constants (the joint variable adds to
    ``theta_rad`` or ``d_m``), the link's inertia and the motor inertia at the joint."""

    kind: str
    alpha_rad: float
    a_m: float
    d_m: float
    theta_rad: float
    inertia: LinkInertia
    motor_inertia: float = 0.0

    def __post_init__(self):
        if self.kind not in ("R", "P"):
            raise ParameterError(f"kind must be 'R' (revolute) or 'P' (prismatic) (got {self.kind!r})")
        for name in ("alpha_rad", "a_m", "d_m", "theta_rad"):
            object.__setattr__(self, name, _v.finite(name, getattr(self, name)))
        object.__setattr__(self, "motor_inertia", _v.nonnegative("motor_inertia", self.motor_inertia))
        if not isinstance(self.inertia, LinkInertia):
            raise ParameterError("inertia must be a LinkInertia")


class SymbolicManipulator:
    """A serial chain whose DH constants, pseudo-inertias and motor inertias may be
    ``casadi.SX`` expressions (e.g. functions of geometry parameters).

    ``dh`` rows are ``(alpha, a, d, theta)`` constants; ``tool`` is ``ⁿT_e`` (4×4).
    """

    def __init__(self, kinds: Sequence[str], dh: Sequence[Sequence], pseudo_inertias: Sequence,
                 motor_inertias: Sequence, tool=None):
        self.kinds = tuple(kinds)
        if any(k not in ("R", "P") for k in self.kinds):
            raise ParameterError(f"joint kinds must be 'R' or 'P' (got {self.kinds})")
        self.n = len(self.kinds)
        if self.n < 1:
            raise ParameterError("a manipulator needs at least one joint (got 0 joint kinds)")
        if not (len(dh) == len(pseudo_inertias) == len(motor_inertias) == self.n):
            raise ParameterError("dh, pseudo_inertias and motor_inertias need one entry per joint")
        self.dh = [tuple(row) for row in dh]
        self.J = [ca.SX(Ji) if not isinstance(Ji, ca.SX) else Ji for Ji in pseudo_inertias]
        self.motor = list(motor_inertias)
        self.tool = ca.SX.eye(4) if tool is None else (tool if isinstance(tool, ca.SX) else ca.SX(tool))

    def link_transforms(self, q) -> list:
        """The relative transforms ``A_i(q_i)``."""
        out = []
        for i, (kind, (al, a, d, th)) in enumerate(zip(self.kinds, self.dh, strict=False)):
            if kind == "R":
                out.append(dh_matrix(al, a, d, th + q[i]))
            else:
                out.append(dh_matrix(al, a, d + q[i], th))
        return out

    def transforms(self, q) -> list:
        """``[⁰T_1, …, ⁰T_n]``."""
        T, out = ca.SX.eye(4), []
        for A in self.link_transforms(q):
            T = T @ A
            out.append(T)
        return out

    def end_effector(self, q):
        """``⁰T_e = ⁰T_n · ⁿT_e``."""
        return self.transforms(q)[-1] @ self.tool

    def mass_matrix(self, q):
        """Trace-formula mass matrix (Eqs 2.2–2.3) as an n×n ``casadi.SX``."""
        n = self.n
        A = self.link_transforms(q)
        T = [ca.SX.eye(4)]  # T[i] = ⁰T_i, T[0] = identity
        for Ai in A:
            T.append(T[-1] @ Ai)
        # U[i][j] = ∂⁰T_i/∂q_j = ⁰T_{j-1} Q_j ʲ⁻¹T_i  (j <= i, 1-based i; here 0-based)
        U = [[None] * n for _ in range(n)]
        for i in range(n):
            tail = ca.SX.eye(4)  # ʲ⁻¹T_i built from the right
            for j in range(i, -1, -1):
                tail = A[j] @ tail
                Q = _Q_REVOLUTE if self.kinds[j] == "R" else _Q_PRISMATIC
                U[i][j] = T[j] @ ca.SX(Q) @ tail
        M = ca.SX.zeros(n, n)
        for j in range(n):
            for k in range(j, n):
                s = 0
                for i in range(k, n):
                    s = s + ca.trace(U[i][j] @ self.J[i] @ U[i][k].T)
                M[j, k] = s
                M[k, j] = s
            M[j, j] = M[j, j] + self.motor[j]
        return M

    def kinetic_energy(self, q, qd):
        """``K = ½ q̇ᵀ M(q) q̇`` (Eq 2.2)."""
        return 0.5 * ca.dot(qd, self.mass_matrix(q) @ qd)


@dataclass(frozen=True)
class SerialManipulator:
    """A numeric serial manipulator: a tuple of :class:`DHJoint` and the tool transform
    ``ⁿT_e`` (4×4, default identity). ``mass_matrix(q)`` and ``forward_kinematics(q)``
    evaluate compiled CasADi functions."""

    joints: tuple[DHJoint, ...]
    tool_transform: tuple[tuple[float, ...], ...] = field(
        default=((1.0, 0, 0, 0), (0, 1.0, 0, 0), (0, 0, 1.0, 0), (0, 0, 0, 1.0)))

    def __post_init__(self):
        joints = tuple(self.joints)
        if not joints or not all(isinstance(j, DHJoint) for j in joints):
            raise ParameterError("joints must be a non-empty sequence of DHJoint")
        object.__setattr__(self, "joints", joints)
        T = _v.finite_array("tool_transform", self.tool_transform)
        if T.shape != (4, 4) or not np.allclose(T[3], [0, 0, 0, 1]) or not np.allclose(
                T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-9):
            raise ParameterError("tool_transform must be a 4x4 homogeneous transform with a rotation block")
        object.__setattr__(self, "tool_transform", tuple(map(tuple, T)))

    @property
    def n(self) -> int:
        return len(self.joints)

    @property
    def kinds(self) -> tuple[str, ...]:
        return tuple(j.kind for j in self.joints)

    def symbolic(self) -> SymbolicManipulator:
        """The same chain as a :class:`SymbolicManipulator` with numeric constants."""
        return SymbolicManipulator(
            self.kinds,
            [(j.alpha_rad, j.a_m, j.d_m, j.theta_rad) for j in self.joints],
            [j.inertia.pseudo_inertia for j in self.joints],
            [j.motor_inertia for j in self.joints],
            tool=np.array(self.tool_transform),
        )

    @cached_property
    def _functions(self):
        s = self.symbolic()
        q = ca.SX.sym("q", self.n)
        qd = ca.SX.sym("qd", self.n)
        M = s.mass_matrix(q)
        Te = s.end_effector(q)
        return (ca.Function("mass_matrix", [q], [M], ["q"], ["M"]),
                ca.Function("fk", [q], [Te], ["q"], ["T_e"]),
                ca.Function("kinetic_energy", [q, qd], [0.5 * ca.dot(qd, M @ qd)], ["q", "qd"], ["K"]))

    def _q(self, q, name="q") -> np.ndarray:
        arr = _v.finite_array(name, q).reshape(-1)
        if arr.shape != (self.n,):
            raise ParameterError(f"{name} must have {self.n} entries (got {arr.size})")
        return arr

    def mass_matrix(self, q) -> np.ndarray:
        """M(q) (n×n) by the trace formula."""
        return np.array(self._functions[0](self._q(q)))

    def forward_kinematics(self, q) -> np.ndarray:
        """``⁰T_e(q)`` (4×4)."""
        return np.array(self._functions[1](self._q(q)))

    def kinetic_energy(self, q, qd) -> float:
        """``½ q̇ᵀ M q̇`` in J."""
        return float(self._functions[2](self._q(q), self._q(qd, "qd")))

    def to_pinocchio(self):
        """A Pinocchio ``Model`` with the same kinematics, inertias and motor inertias
        (``armature``), plus the frame id of the end effector ``"ee"``.

        Joint ``i`` sits in frame ``i-1`` (its axis is ``z_{i-1}``); the fixed part of
        ``A_i`` after the joint motion, ``F_i = Rz(θ0) Tz(d0) Tx(a) Rx(α)``, places link
        ``i``'s body and the next joint. Requires the optional ``pin`` package.
        """
        import pinocchio as pin

        model = pin.Model()
        parent, placement = 0, pin.SE3.Identity()
        armature = []
        for j in self.joints:
            jm = pin.JointModelRZ() if j.kind == "R" else pin.JointModelPZ()
            jid = model.addJoint(parent, jm, placement, f"joint{len(armature) + 1}")
            F = np.array(ca.DM(dh_matrix(j.alpha_rad, j.a_m, j.d_m, j.theta_rad)))
            Fse3 = pin.SE3(F[:3, :3], F[:3, 3])
            inertia = pin.Inertia(j.inertia.mass_kg, np.array(j.inertia.com_m),
                                  np.array(j.inertia.inertia_com_kgm2))
            model.appendBodyToJoint(jid, Fse3.act(inertia), pin.SE3.Identity())
            armature.append(j.motor_inertia)
            parent, placement = jid, Fse3
        T = np.array(self.tool_transform)
        ee = placement * pin.SE3(T[:3, :3], T[:3, 3])
        fid = model.addFrame(pin.Frame("ee", parent, 0, ee, pin.FrameType.OP_FRAME))
        model.armature = np.array(armature, float)
        return model, fid
