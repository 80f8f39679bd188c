"""Quasi-static contact of the peg's bottom face with the hole piece.

The bottom face (a disk of radius r) is sampled at rim and interior points
(:func:`face_points`). For a batch of instants, :func:`solve_contact` returns the
wrench on the peg and the mount's deflection. Points over the chamfer mouth have no
support; elsewhere the deepest point carries a single-point contact force through
a contact spring in series with the mount, Coulomb friction μ f_z along the table
velocity (regularised below ``friction_smoothing_m_s``).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["face_points", "solve_contact"]


def face_points(peg_radius_m: float, n_rim_points: int) -> np.ndarray:
    """(N, 2) sample points of the bottom face in the tip frame (m): ``n_rim_points``
    on the rim, half as many at 0.75 r, a quarter at 0.45 r, and the centre."""
    r = peg_radius_m
    n = n_rim_points
    pts = []
    for frac, m in ((1.0, n), (0.75, n // 2), (0.45, n // 4)):
        ang = 2 * math.pi * (np.arange(m) + (0.5 if frac < 1 else 0.0)) / m
        pts.append(np.column_stack([frac * r * np.cos(ang), frac * r * np.sin(ang)]))
    pts.append(np.zeros((1, 2)))
    return np.vstack(pts)


def solve_contact(p, q: np.ndarray, e_xy: np.ndarray, z: np.ndarray, v_table: np.ndarray,
                  defl0: np.ndarray | None = None, iterations: int = 3):
    """Contact for a batch of instants on the bench ``p`` (:class:`~.params.BenchParams`).

    ``q`` the face points (:func:`face_points`); ``e_xy`` (n, 2) undeflected tip
    offset from the hole centre; ``z`` (n,) robot height; ``v_table`` (n, 2) table
    velocity. Returns the wrench (n, 6) on the peg and the deflection (n, 6).
    """
    n = len(z)
    c = np.asarray(p.compliance)
    tilt0 = np.asarray(p.peg_tilt_rad)
    mouth_r2 = (p.peg_hole.hole_radius_m + p.peg_hole.chamfer_width_m) ** 2
    defl = np.zeros((n, 6)) if defl0 is None else np.broadcast_to(defl0, (n, 6)).copy()
    vn = np.sqrt(np.sum(v_table**2, axis=1) + p.friction_smoothing_m_s**2)
    u = v_table / vn[:, None]
    mu = p.friction_coefficient
    fz = np.zeros(n)
    g = np.zeros((n, 6))
    for _ in range(iterations):
        ex = e_xy[:, 0:1] + defl[:, 0:1] + q[None, :, 0]
        ey = e_xy[:, 1:2] + defl[:, 1:2] + q[None, :, 1]
        zs = p.surface.height(ex, ey)
        thx = tilt0[0] + defl[:, 3:4]
        thy = tilt0[1] + defl[:, 4:5]
        zb = (z[:, None] + defl[:, 2:3]) + thx * q[None, :, 1] - thy * q[None, :, 0]
        interf = zs - zb
        interf[ex * ex + ey * ey < mouth_r2] = -np.inf
        j = np.argmax(interf, axis=1)
        ival = interf[np.arange(n), j]
        qx = q[j, 0]
        qy = q[j, 1]
        g = np.column_stack([mu * u[:, 0], mu * u[:, 1], np.ones(n), qy, -qx,
                             mu * (qx * u[:, 1] - qy * u[:, 0])])
        cg = g @ c  # C symmetric: (C g)^T = g^T C
        a = cg[:, 2] + qy * cg[:, 3] - qx * cg[:, 4]  # vertical compliance at contact
        # ival already contains the deflection of the previous iterate (fz a);
        # solve the fixed-contact linear problem exactly
        rigid = np.where(np.isfinite(ival), ival + fz * a, -np.inf)
        fz = np.maximum(rigid, 0.0) / (1.0 / p.contact_stiffness_n_m + a)
        defl = fz[:, None] * cg
    return fz[:, None] * g, defl
