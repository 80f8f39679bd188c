"""Quasi-static contact of the peg's bottom face with the hole piece (geometry and
the Python side of the solve; the compiled kernel is :mod:`.contact_kernel`).

Surfaces (hole frame, m): the top surface z_s(x, y) (:class:`~.surface.Surface`)
outside the mouth; inside it the 45° chamfer, a cone of half-width w
(``chamfer_width_m``) and height ``chamfer_height_m`` from the mouth radius R + w
down to the hole radius R, z = z_s − tan α (R + w − ρ), tan α = height/width; and
the open bore (ρ < R), which supports nothing (its wall is not modelled: the trial
ends when the peg's bottom enters the bore, see :mod:`.bench`). The face (a disk of
radius r) is sampled at rim and interior points (:func:`face_points`).

Per instant the solve is an LCP over the face points (rigid unilateral contact with
a small local compliance, the mount and the piece's vertical spring in series,
Coulomb friction μ along the table velocity projected on the surface touched),
solved exactly by an active-set method and linearised about the previous
deflection (two passes). Its residual is returned and tested on 10^4 random states.
"""

from __future__ import annotations

import math

import numpy as np

from .contact_kernel import contact_batch, face_trig

__all__ = ["face_trig", "face_points", "geometry_vector", "support_height", "relative_compliance",
           "solve_contact"]


def face_points(peg_radius_m: float, n_rim_points: int) -> np.ndarray:
    """(n, 2) sample points of the bottom face's rim in the tip frame (m).

    The rim alone suffices: the face is rigid and every support surface here (plane,
    cone, millimetre-scale waviness of µm amplitude) is met first, and held, at the
    rim (the gap of a plane is linear over the disk, so it is smallest on the rim;
    the cone rises with ρ). Interior points would only add work."""
    ang = 2 * math.pi * np.arange(n_rim_points) / n_rim_points
    return np.column_stack([peg_radius_m * np.cos(ang), peg_radius_m * np.sin(ang)])


def geometry_vector(p) -> np.ndarray:
    """The kernel's geometry vector for bench parameters ``p`` (see
    :mod:`.contact_kernel`)."""
    s, ph = p.surface, p.peg_hole
    return np.array([s.slope_x, s.slope_y, s.waviness_amplitude_m,
                     2.0 * math.pi / s.waviness_wavelength_m, s.waviness_phase_x_rad,
                     s.waviness_phase_y_rad, ph.hole_radius_m,
                     ph.hole_radius_m + ph.chamfer_width_m,
                     ph.chamfer_height_m / ph.chamfer_width_m,
                     p.peg_tilt_rad[0], p.peg_tilt_rad[1]], float)


def support_height(geo: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Height (m) of the piece's support under points (x, y): top surface, chamfer
    cone, −inf over the bore."""
    kw = geo[3]
    h = geo[0] * x + geo[1] * y + geo[2] * np.sin(kw * x + geo[4]) * np.sin(kw * y + geo[5])
    rho = np.hypot(x, y)
    h = h - np.where(rho < geo[7], geo[8] * (geo[7] - rho), 0.0)
    return np.where(rho < geo[6], -np.inf, h)


def relative_compliance(p) -> np.ndarray:
    """C_rel = C + e_z e_zᵀ / k_c: the mount in series with the piece's vertical spring."""
    c = np.array(p.compliance, float)
    c[2, 2] += 1.0 / p.contact_stiffness_n_m
    return c


def solve_contact(p, q: np.ndarray, trig: np.ndarray, geo: np.ndarray, crel: np.ndarray,
                  e_xy: np.ndarray, z: np.ndarray, v_table: np.ndarray,
                  d_rel0: np.ndarray | None = None, *, relin_m: float = 2e-5,
                  entry_z_m: float = -math.inf):
    """Contact for a sequence of instants on the bench ``p``: ``e_xy`` (n, 2)
    undeflected tip offset from the hole centre, ``z`` (n,) robot height, ``v_table``
    (n, 2) table velocity; each instant is linearised about the previous one's
    relative deflection (the first about ``d_rel0``), and re-linearised (up to three
    times) while its solution moves a face point by more than ``relin_m`` (the gap
    is exactly linear in the deflection on a plane; this only matters at the chamfer's
    edges). ``trig`` from :func:`.contact_kernel.face_trig`. Returns wrench (n, 6) on
    the peg, mount deflection (n, 6), relative deflection (n, 6), |f| (n,) and the
    summary of :func:`.contact_kernel.contact_batch` (with ``entry_z_m`` the height
    the face's top must pass below to count as inside the bore)."""
    d0 = np.zeros(6) if d_rel0 is None else np.asarray(d_rel0, float)
    cfg = np.array([p.friction_smoothing_m_s, p.friction_coefficient,
                    p.local_compliance_m_per_n, 1e-13, 60, relin_m, p.force_limit_n,
                    entry_z_m])
    return contact_batch(q, trig, geo, cfg, np.asarray(p.compliance, float), crel,
                         np.ascontiguousarray(e_xy, dtype=float),
                         np.ascontiguousarray(z, dtype=float),
                         np.ascontiguousarray(v_table, dtype=float), d0)
