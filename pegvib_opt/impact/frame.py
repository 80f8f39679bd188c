"""The impact frame ``ᵉT_p`` of Fig 2.4 and the generalized impulse of Eq 2.5 (CasADi).

``ᵉT_p = P_x(d_x) · P_y(d_y) · R_z(−φ) · R_n(180° − α) · R_t(90°)``: the contact point
at ``(d_x, d_y, 0)`` in the end-effector frame, then the three rotations about the
moving axes; orthonormal, unlike the printed matrix (see :mod:`.model`).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from .. import _validate as _v
from .manipulator import SymbolicManipulator

__all__ = ["impact_frame", "impact_frame_sx", "generalized_impulse"]


def _rot(axis: str, ang):
    c, s = ca.cos(ang), ca.sin(ang)
    R = ca.SX.eye(4)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def _trans(x, y, z):
    T = ca.SX.eye(4)
    T[0, 3], T[1, 3], T[2, 3] = x, y, z
    return T


def impact_frame_sx(alpha, phi, dx=0.0, dy=0.0):
    """``ᵉT_p`` (4×4 ``casadi.SX``) from the five steps of Fig 2.4 (see module notes)."""
    return (_trans(dx, 0, 0) @ _trans(0, dy, 0) @ _rot("z", -phi)
            @ _rot("x", math.pi - alpha) @ _rot("y", math.pi / 2))


_FRAME_FN = None


def impact_frame(alpha_rad: float, phi_rad: float, *, dx_m: float = 0.0, dy_m: float = 0.0) -> np.ndarray:
    """Numeric ``ᵉT_p``; ``alpha_rad`` in (0, π/2), the others finite."""
    global _FRAME_FN
    a = _v.in_range("alpha_rad", alpha_rad, 0.0, math.pi / 2, lo_open=True, hi_open=True, unit="rad")
    ph = _v.finite("phi_rad", phi_rad)
    dx = _v.finite("dx_m", dx_m)
    dy = _v.finite("dy_m", dy_m)
    if _FRAME_FN is None:
        s = ca.SX.sym("s", 4)
        _FRAME_FN = ca.Function("eTp", [s], [impact_frame_sx(s[0], s[1], s[2], s[3])])
    return np.array(_FRAME_FN([a, ph, dx, dy]))


def _contact(sym: SymbolicManipulator, q, eTp):
    T = sym.transforms(q)
    Tc = T[-1] @ sym.tool @ eTp
    return T, Tc[:3, 3], Tc[:3, :3]


def generalized_impulse(sym: SymbolicManipulator, q, eTp, P):
    """Eq 2.5: the generalized impulse ``H`` (n-vector, SX) of the impulse ``P`` (given
    in ``n-t-t'``) applied at the contact point of ``eTp``. Point contact: ``G = 0``."""
    T, pc, R0p = _contact(sym, q, eTp)
    F = R0p @ ca.vertcat(*[P[i] for i in range(3)]) if not isinstance(P, ca.SX) else R0p @ P
    frames = [ca.SX.eye(4)] + T[:-1]
    H = []
    for kind, Tj in zip(sym.kinds, frames, strict=False):
        u = Tj[:3, 2]
        if kind == "R":
            H.append(ca.dot(ca.cross(pc - Tj[:3, 3], F), u))
        else:
            H.append(ca.dot(F, u))
    return ca.vertcat(*H)
