"""The compliant mount of the peg (Eq 4.1, Fig 4.3): the 6x6 tip compliance and
the contact spring that, in series with it, gives the paper's 42 N per 0.1 mm."""

from __future__ import annotations

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError

__all__ = [
    "mount_compliance",
    "check_compliance",
    "DEFAULT_COMPLIANCE",
    "DEFAULT_CONTACT_STIFFNESS_N_M",
    "PAPER_VERTICAL_STIFFNESS_N_M",
]


#: "moving the peg down 0.1 mm will produce around 42 Newtons" (paper 4.4).
PAPER_VERTICAL_STIFFNESS_N_M = 42.0 / 0.1e-3

def mount_compliance(
    *,
    lateral_m_per_n: float = 2.5e-5,
    axial_m_per_n: float = 1.9e-6,
    rotational_rad_per_nm: float = 2.0e-3,
    torsional_rad_per_nm: float = 5.0e-3,
    center_height_m: float = 0.05,
) -> np.ndarray:
    """The 6×6 tip compliance C of a compliant device with its compliance centre
    ``center_height_m`` above the peg tip (Eq 4.1 order: fx, fy, fz, mx, my, mz).

    At the centre the device is diagonal: lateral (x, y), axial (z), rotational
    (about x, y) and torsional (about z) compliances. Referred to the tip,
    C = Tᵀ C_c T with T the wrench transform [[I, 0], [S, I]], S f = (L f_y, −L f_x, 0)
    (the moment of a tip force about the centre), so C is symmetric PSD by
    construction and a lateral tip force both shifts the tip (c11 + L² c_r) and tilts
    it (c15 = −L c_r, c24 = L c_r).

    Defaults (SI) and why: lateral 2.5e-5 m/N (40 N/mm, a soft remote-centre device
    "to increase lateral compliance", paper 4.2); axial 1.9e-6 m/N and the contact
    spring together give the paper's 42 N per 0.1 mm (see
    ``DEFAULT_CONTACT_STIFFNESS_N_M``); rotational 2e-3 rad/(N·m) (500 N·m/rad) and
    torsional 5e-3 rad/(N·m); centre 50 mm above the tip.
    """
    ct = _v.positive("lateral_m_per_n", lateral_m_per_n)
    cz = _v.positive("axial_m_per_n", axial_m_per_n)
    cr = _v.positive("rotational_rad_per_nm", rotational_rad_per_nm)
    crz = _v.positive("torsional_rad_per_nm", torsional_rad_per_nm)
    L = _v.nonnegative("center_height_m", center_height_m)
    cc = np.diag([ct, ct, cz, cr, cr, crz])
    t = np.eye(6)
    t[3, 1] = L
    t[4, 0] = -L
    return t.T @ cc @ t


def check_compliance(name: str, c: object) -> np.ndarray:
    """A 6×6 finite, symmetric, positive semidefinite compliance with c33 > 0."""
    arr = _v.finite_array(name, c)
    if arr.shape != (6, 6):
        raise ParameterError(f"{name} must be a 6x6 matrix (got shape {arr.shape})")
    scale = float(np.max(np.abs(arr))) or 1.0
    if not np.allclose(arr, arr.T, rtol=1e-9, atol=1e-12 * scale):
        raise ParameterError(f"{name} must be symmetric (max |C - C^T| = "
                             f"{float(np.max(np.abs(arr - arr.T))):.3g})")
    arr = 0.5 * (arr + arr.T)
    # congruence scaling so that mixed units (m/N vs rad/(N m)) do not hide a
    # negative eigenvalue behind large ones
    d = np.sqrt(np.clip(np.diag(arr), 1e-300, None))
    if np.any(np.diag(arr) <= 0.0):
        raise ParameterError(f"{name} must be positive semidefinite with a positive "
                             f"diagonal (diagonal min {float(np.min(np.diag(arr))):.3g})")
    eig = float(np.linalg.eigvalsh(arr / np.outer(d, d)).min())
    if eig < -1e-9:
        raise ParameterError(f"{name} must be positive semidefinite (smallest eigenvalue "
                             f"of the diagonally scaled matrix {eig:.3g} < 0)")
    arr.setflags(write=False)
    return arr


DEFAULT_COMPLIANCE = check_compliance("compliance", mount_compliance())


def _rim_compliance(c: np.ndarray, r: float) -> float:
    """Vertical compliance at a rim contact point (no friction): c33 + r² c_rr."""
    return float(c[2, 2] + r * r * c[3, 3])


#: Contact spring (hole piece, table, local contact) chosen so that, in series with
#: the default mount, a rim contact gives the paper's 42 N per 0.1 mm:
#: 1/k_c = 1/(4.2e5 N/m) − c33 − r² c44  (≈ 6.2e6 N/m).
DEFAULT_CONTACT_STIFFNESS_N_M = 1.0 / (
    1.0 / PAPER_VERTICAL_STIFFNESS_N_M - _rim_compliance(DEFAULT_COMPLIANCE, 12.65e-3)
)

