"""The one validity test of an impact evaluation, shared by
:meth:`ImpactModel.evaluate`, :meth:`~ImpactModel.evaluate_batch` and
:meth:`~ImpactModel.gradient` (so the derivative is refused exactly where the value is),
and its error messages.

Status codes, the first failing test in this order wins: 4 numerically out of range
(non-finite diagnostics, e.g. lengths or masses beyond double precision), 1 kinematic
singularity (column-normalised manipulability of the contact Jacobian ≤ tolerance, so
the test does not depend on the robot's size), 3 singular impact system (chamfer normal
unreachable), 2 no approach (v_n ≤ 0), 3 friction so large that Pn would not be
positive, 4 non-finite outputs, 5 kinetic-energy gain (K' > K (1 + ENERGY_RTOL); only
when energy gains are not allowed).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..errors import ModelError

__all__ = ["STATUS", "ENERGY_RTOL", "SCALAR_OUTPUTS", "impact_status", "energy_gain", "raise_for_status"]

SCALAR_OUTPUTS = (
    "Pn", "Pt", "Ptp", "vn_pre", "vt_pre", "vtp_pre", "vn_post", "vt_post", "vtp_post",
    "gamma", "K_pre", "K_post",
)
STATUS = {0: "ok", 1: "kinematic singularity", 2: "no approach", 3: "singular impact system",
          4: "numerically out of range", 5: "kinetic energy gain"}
ENERGY_RTOL = 1e-9
"""A post-impact kinetic energy above ``K_pre · (1 + ENERGY_RTOL)`` is an energy gain
(rounding stays below 1e-12 relative at μ = 0)."""


def impact_status(out: Mapping[str, np.ndarray], *, singularity_tol: float,
                  allow_energy_gain: bool = False) -> np.ndarray:
    """Status code per point (see the module docstring) of the raw outputs ``out`` of
    :attr:`ImpactModel.function` (arrays over points, or scalars for one point)."""
    f = {k: np.atleast_1d(np.asarray(out[k], float)) for k in ("manip", "den", "den0", "vn_pre",
                                                                 "K_pre", "K_post")}
    N = f["manip"].size
    finite = np.ones(N, bool)
    for k in list(SCALAR_OUTPUTS) + ["den", "den0", "manip"]:
        finite &= np.isfinite(np.atleast_1d(np.asarray(out[k], float)))
    finite &= np.isfinite(np.asarray(out["qd_post"], float).reshape(N, -1)).all(axis=1)
    with np.errstate(invalid="ignore"):
        tests = [
            (4, ~(np.isfinite(f["manip"]) & np.isfinite(f["den0"]) & np.isfinite(f["vn_pre"]))),
            (1, ~(f["manip"] > singularity_tol)),
            (3, ~(f["den0"] > 0)),
            (2, ~(f["vn_pre"] > 0)),
            (3, ~(f["den"] > 1e-9 * f["den0"])),
            (4, ~finite),
        ]
        if not allow_energy_gain:
            tests.append((5, f["K_post"] > f["K_pre"] * (1 + ENERGY_RTOL)))
    code = np.zeros(N, int)
    for c, bad in reversed(tests):
        code[bad] = c
    return code


def energy_gain(out: Mapping[str, np.ndarray]) -> np.ndarray:
    """True where the post-impact kinetic energy exceeds the pre-impact one beyond
    rounding (:data:`ENERGY_RTOL`)."""
    with np.errstate(invalid="ignore"):
        return np.atleast_1d(np.asarray(out["K_post"], float) > np.asarray(out["K_pre"], float) * (1 + ENERGY_RTOL))


def raise_for_status(out: Mapping, code: int, *, singularity_tol: float, hint: str = "", where: str = "") -> None:
    """Raise the :class:`ModelError` of a failing status ``code`` at one point (scalar ``out``)."""
    tag = f" {where}" if where else ""
    if code == 4:
        raise ModelError(
            f"impact model numerically out of range{tag}: non-finite intermediate results "
            f"(manipulability {out['manip']:.3g}, normal speed {out['vn_pre']:.3g} m/s); check "
            "the magnitudes of the lengths and masses in params")
    if code == 5:
        raise ModelError(
            f"kinetic energy gain{tag}: the post-impact kinetic energy {out['K_post']:.6g} J exceeds "
            f"the pre-impact {out['K_pre']:.6g} J (+{100 * (out['K_post'] / out['K_pre'] - 1):.3g} %). "
            "The paper's fixed-direction friction law (Eqs 2.12-2.13, P_t = mu P_n, P_t' = mu' P_n) "
            "can do positive work; pass allow_energy_gain=True (CLI: --allow-energy-gain) to accept "
            "such results (they are marked energy_gain)")
    if code == 1:
        h = f" ({hint})" if hint else ""
        raise ModelError(
            f"kinematic singularity{tag}{h}: the contact-point Jacobian loses rank "
            f"(column-normalised manipulability {out['manip']:.3g} <= {singularity_tol:g}); "
            "the impact response is ill-conditioned")
    if code == 3 and not out["den0"] > 0:
        raise ModelError(f"singular impact system{tag}: the chamfer normal is not reachable by any joint motion")
    if code == 2:
        raise ModelError(
            f"no impact{tag}: the contact point does not approach the chamfer "
            f"(normal speed v_n = {out['vn_pre']:.3g} m/s must be > 0)")
    if code == 3:
        raise ModelError(
            f"singular impact system{tag}: with the fixed-direction friction of Eqs 2.12-2.13 "
            "(mu, mu_prime) the normal impulse would not be positive; reduce mu or mu_prime")
    if code:
        raise ModelError(f"invalid impact{tag} (status {code})")
