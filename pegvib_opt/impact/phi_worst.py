"""The worst case over the contact location φ ∈ [0, 2π) at one arm configuration,
verified: a dense check on ``n_check`` equally spaced angles, then a zoom around the
largest few (two rounds of 101 points within ± one grid step, then ± 1/50 of it), so the
returned maximum is within ~1e-7 relative of the continuous one for the smooth φ
dependence of the SCARA model (tested against a 3,600-angle evaluation).

Used by :func:`~pegvib_opt.impact.placement.optimise_placement` and
:func:`~pegvib_opt.impact.placement.refine_placement`; the objective is the problem's
own (:meth:`PlacementProblem.combine`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..errors import ModelError, ParameterError
from .configuration import _eval
from .nominal import D3_NOMINAL_M

__all__ = ["PhiWorstCase", "verified_worst", "evaluate_phis"]

_ZOOM_POINTS = 101
_ZOOM_TOP = 3


@dataclass(frozen=True)
class PhiWorstCase:
    """Worst case over φ at one configuration: ``objective`` (the problem's unit), the
    φ where it occurs (rad), Pn (N s) and γ (rad) maxima over the evaluated angles,
    ``energy_gain`` (some evaluated φ adds kinetic energy; only with the paper's law),
    ``n_evaluated`` angles."""

    objective: float
    phi_rad: float
    Pn_Ns: float
    gamma_rad: float
    energy_gain: bool
    n_evaluated: int


def evaluate_phis(problem, theta2_rad: float, theta4_rad: float, phis: np.ndarray) -> dict:
    """The model at one (θ2, θ4) for every φ in ``phis``: dict with ``objective``,
    ``Pn``, ``gamma``, ``status``, ``energy_gain`` arrays."""
    phis = np.asarray(phis, float)
    q = np.array([[0.0, float(theta2_rad), D3_NOMINAL_M, float(theta4_rad)]])
    out = _eval(np.repeat(q, phis.size, axis=0), problem.cond.alpha_rad, phis, problem.cond)
    return {"objective": problem.combine(out["Pn"], out["gamma"]), "Pn": out["Pn"], "gamma": out["gamma"],
            "status": out["status"], "energy_gain": out["energy_gain"]}


def verified_worst(problem, theta2_rad: float, theta4_rad: float, *, n_check: int = 720) -> PhiWorstCase:
    """The continuous worst case over φ at (θ2, θ4): dense check on ``n_check`` angles
    plus a two-round zoom around the ``3`` largest. Raises :class:`ModelError` when some
    φ is not a valid impact (singular, no approach, or — with the strict friction law —
    an energy gain), naming the φ."""
    n_check = _v.positive_int("n_check", n_check)
    if n_check < 8:
        raise ParameterError(f"n_check must be an integer >= 8 (got {n_check})")
    step = 2 * math.pi / n_check
    dense = np.arange(n_check) * step
    o = evaluate_phis(problem, theta2_rad, theta4_rad, dense)
    bad = o["status"] != 0
    if bad.any():
        k = int(np.argmax(bad))
        raise ModelError(f"worst case over phi: the impact at phi = {dense[k]:.6g} rad is invalid "
                         f"(status {int(o['status'][k])}: {_status_name(int(o['status'][k]))}) at "
                         f"theta2 = {theta2_rad:.6g} rad, theta4 = {theta4_rad:.6g} rad")
    phis, vals = [dense], [o["objective"]]
    Pn_max, g_max, gain = float(np.max(o["Pn"])), float(np.max(o["gamma"])), bool(o["energy_gain"].any())
    centres, half = dense[np.argsort(o["objective"])[-_ZOOM_TOP:]], step
    for _ in range(2):
        zoom = (centres[:, None] + np.linspace(-half, half, _ZOOM_POINTS)[None, :]).ravel()
        z = evaluate_phis(problem, theta2_rad, theta4_rad, zoom)
        ok = z["status"] == 0  # a zoom point outside the valid set cannot raise the verified worst
        phis.append(zoom[ok])
        vals.append(z["objective"][ok])
        if ok.any():
            Pn_max = max(Pn_max, float(np.max(z["Pn"][ok])))
            g_max = max(g_max, float(np.max(z["gamma"][ok])))
            gain |= bool(z["energy_gain"][ok].any())
        allp, allv = np.concatenate(phis), np.concatenate(vals)
        centres, half = allp[np.argsort(allv)[-_ZOOM_TOP:]], half / 50
    allp, allv = np.concatenate(phis), np.concatenate(vals)
    k = int(np.argmax(allv))
    return PhiWorstCase(float(allv[k]), float(allp[k] % (2 * math.pi)), Pn_max, g_max, gain, int(allv.size))


def _status_name(code: int) -> str:
    from .scara import scara_impact_model

    return scara_impact_model().status_name(code)
