"""Identification of the 6×6 tip compliance C of Eq 4.1 from (wrench, deflection)
records, as a symmetric positive semidefinite least-squares problem in cvxpy.

Problem solved
--------------
    minimise  ‖ W' C' − D' ‖_F²   over symmetric C' (and C' ⪰ 0 when ``psd=True``)

(plus a tiny ridge term, see :func:`identify_compliance`) where the rows of W (n×6) are applied wrenches (N, N·m) and the rows of D the
measured deflections (m, rad), D ≈ W C (C symmetric). The columns are put on a
common scale first by the congruence C' = S C S, W' = W S⁻¹, D' = D S with
S = diag(s), s_i = √(rms(W_i)/rms(D_i)); congruence keeps symmetry and
definiteness, so the constraint means the same thing in both scalings, and the
mixed units (m/N next to rad/(N·m)) do not let the large entries dominate the fit.
The estimate is returned in SI, C = S⁻¹ C' S⁻¹.

Errors-in-variables (noise in the applied wrenches) is not modelled: the wrenches
are taken as known.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import _validate as _v
from ..errors import ModelError, ParameterError

__all__ = ["ComplianceEstimate", "identify_compliance", "scaled_error"]


@dataclass(frozen=True, eq=False)
class ComplianceEstimate:
    """``compliance`` the 6×6 estimate (SI); ``scale`` the s of the congruence;
    ``residual_rms`` rms of D' − W'C' (scaled units); ``min_eigenvalue`` of the
    scaled estimate (negative ⇒ not PSD); ``psd`` whether the constraint was used."""

    compliance: np.ndarray = field(repr=False)
    scale: np.ndarray = field(repr=False)
    residual_rms: float
    min_eigenvalue: float
    psd: bool
    n_samples: int
    solver: str

    @property
    def c33_m_per_n(self) -> float:
        return float(self.compliance[2, 2])


def identify_compliance(
    wrenches: np.ndarray,
    deflections: np.ndarray,
    *,
    psd: bool = True,
    ridge: float = 1e-6,
    solver: str | None = None,
) -> ComplianceEstimate:
    """Least-squares C (symmetric; PSD when ``psd``) from ``wrenches`` and
    ``deflections``, each (n, 6) in SI. Needs n ≥ 1; with n < 4 the symmetric
    problem (21 unknowns, 6n equations) is under-determined and the solver returns
    one minimiser.

    ``ridge`` adds ridge·mean(diag(W'ᵀW'))·‖C'‖_F² to the objective: negligible when
    the data determine C, it picks the smallest-norm minimiser when they do not
    (fewer than 6 independent wrenches leave a null space in which any symmetric,
    or PSD, addition fits equally well).
    """
    import cvxpy as cp

    w = _v.finite_array("wrenches", wrenches)
    d = _v.finite_array("deflections", deflections)
    if w.ndim != 2 or w.shape[1] != 6:
        raise ParameterError(f"wrenches must have shape (n, 6) (got {w.shape})")
    if d.shape != w.shape:
        raise ParameterError(f"deflections must have the shape of wrenches {w.shape} "
                             f"(got {d.shape})")
    if not isinstance(psd, bool):
        raise ParameterError("psd must be true or false")
    rw = np.sqrt(np.mean(w**2, axis=0))
    rd = np.sqrt(np.mean(d**2, axis=0))
    if np.any(rw <= 0) or np.any(rd <= 0):
        raise ParameterError("every wrench and deflection component must vary "
                             "(a column of wrenches or deflections is all zero)")
    s = np.sqrt(rw / rd)
    ws = w / s
    ds = d * s
    lam = _v.nonnegative("ridge", ridge) * float(np.mean(np.sum(ws**2, axis=0)))
    c = cp.Variable((6, 6), PSD=True) if psd else cp.Variable((6, 6), symmetric=True)
    prob = cp.Problem(cp.Minimize(cp.sum_squares(ws @ c - ds) + lam * cp.sum_squares(c)))
    if solver is None:
        solver = "CLARABEL" if "CLARABEL" in cp.installed_solvers() else "SCS"
    try:
        prob.solve(solver=solver)
    except cp.error.SolverError as exc:  # pragma: no cover - solver failure
        raise ModelError(f"compliance identification failed: {exc}") from None
    if c.value is None or prob.status not in ("optimal", "optimal_inaccurate"):
        raise ModelError(f"compliance identification failed (status {prob.status})")
    cs = 0.5 * (c.value + c.value.T)
    est = cs / np.outer(s, s)
    resid = float(np.sqrt(np.mean((ws @ cs - ds) ** 2)))
    return ComplianceEstimate(est, s, resid, float(np.linalg.eigvalsh(cs).min()), psd,
                              int(w.shape[0]), solver)


def scaled_error(estimate: np.ndarray, truth: np.ndarray, scale: np.ndarray | None = None) -> float:
    """Relative error ‖S(Ĉ − C)S‖_F / ‖S C S‖_F with S = diag(scale), default
    S = diag(1/√C_ii) (so that every entry counts on the scale of its own units)."""
    e = _v.finite_array("estimate", estimate)
    t = _v.finite_array("truth", truth)
    if e.shape != (6, 6) or t.shape != (6, 6):
        raise ParameterError("estimate and truth must be 6x6")
    sc = 1.0 / np.sqrt(np.diag(t)) if scale is None else _v.positive_array("scale", scale)
    m = np.outer(sc, sc)
    return float(np.linalg.norm((e - t) * m) / np.linalg.norm(t * m))
