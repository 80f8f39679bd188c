"""Vectorised evaluation of an :class:`~.model.ImpactModel` over N points (CasADi
``map`` in padded chunks): :func:`evaluate_batch`, the body of
:meth:`ImpactModel.evaluate_batch <.model.ImpactModel.evaluate_batch>`, with its input
checks, broadcasting and the status codes of :func:`~.validity.impact_status`."""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from .laws import check_isotropic, check_law, stronge_batch


def flag(name: str, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ParameterError(f"{name} must be True or False (got {value!r})")
    return bool(value)


def padded_chunks(cols, N: int, chunk: int) -> Iterator[tuple[int, int, list[np.ndarray]]]:
    """The argument columns ``cols`` (each n_i × N) in blocks of ``chunk`` points: yields
    (start, points in the block, contiguous block columns), the last block padded by
    repeating its last point."""
    for s in range(0, N, chunk):
        sl = [c[:, s:s + chunk] for c in cols]
        m = sl[0].shape[1]
        if m < chunk:  # pad the last block
            sl = [np.hstack([c, np.repeat(c[:, -1:], chunk - m, axis=1)]) for c in sl]
        yield s, m, [np.ascontiguousarray(c) for c in sl]


def evaluate_batch(model, q, qd, *, alpha_rad, phi_rad=0.0, e=0.3, mu=0.2, mu_prime=None,
                   dx_m=0.0, dy_m=0.0, params=None, on_invalid: str = "raise",
                   chunk: int = 4096, allow_energy_gain: bool = False,
                   hole_velocity_m_s=None, impact_law: str = "paper") -> dict[str, np.ndarray]:
    """:meth:`ImpactModel.evaluate_batch <.model.ImpactModel.evaluate_batch>` of ``model``."""
    law = check_law(impact_law)
    if law == "stronge":
        check_isotropic(mu, mu_prime)
    if on_invalid not in ("raise", "mask"):
        raise ParameterError(f"on_invalid must be 'raise' or 'mask' (got {on_invalid!r})")
    allow_energy_gain = flag("allow_energy_gain", allow_energy_gain)
    n = model.n
    qa = _v.finite_array("q", q)
    qda = _v.finite_array("qd", qd)
    qa = qa.reshape(-1, n) if qa.ndim > 1 else qa.reshape(1, n)
    qda = qda.reshape(-1, n) if qda.ndim > 1 else qda.reshape(1, n)
    scal = {"alpha": alpha_rad, "phi": phi_rad, "dx": dx_m, "dy": dy_m, "e": e, "mu": mu,
            "mu_prime": mu if mu_prime is None else mu_prime}
    arrs = {k: np.atleast_1d(_v.finite_array(k, val)).astype(float) for k, val in scal.items()}
    P = np.tile(model.param_values, (1, 1))
    pmap = {}
    if params is not None:
        if not isinstance(params, Mapping):
            raise ParameterError("params must be a mapping name -> value(s) in evaluate_batch")
        model._params({k: float(np.ravel(val)[0]) for k, val in params.items()})  # name check
        pmap = {k: np.atleast_1d(_v.finite_array(k, val)) for k, val in params.items()}
        for k, val in pmap.items():
            model._check_param(k, val)
    N = max([qa.shape[0], qda.shape[0]] + [a.size for a in arrs.values()]
            + [a.size for a in pmap.values()])
    for name, arr in list(arrs.items()) + list(pmap.items()):
        if arr.size not in (1, N):
            raise ParameterError(f"{name} must be a scalar or have {N} entries (got {arr.size})")
    if qa.shape[0] not in (1, N) or qda.shape[0] not in (1, N):
        raise ParameterError(f"q and qd must have 1 or {N} rows")
    a = arrs["alpha"]
    if np.any(a <= 0) or np.any(a >= math.pi / 2):
        raise ParameterError(f"alpha_rad (chamfer angle) must be in (0, 1.5708) rad (got {a[(a <= 0) | (a >= math.pi / 2)][0]:g})")
    ev = arrs["e"]
    if np.any(ev < 0) or np.any(ev > 1):
        raise ParameterError(f"e (coefficient of restitution) must be in [0, 1] (got {ev[(ev < 0) | (ev > 1)][0]:g})")
    for k in ("mu", "mu_prime"):
        if np.any(arrs[k] < 0):
            raise ParameterError(f"{k} (friction coefficient) must be >= 0 (got {arrs[k][arrs[k] < 0][0]:g})")
    P = np.tile(model.param_values.reshape(-1, 1), (1, N)).copy()
    for k, val in pmap.items():
        P[model.param_names.index(k)] = np.broadcast_to(val, N)
    cols = [np.broadcast_to(qa, (N, n)).T, np.broadcast_to(qda, (N, n)).T] + [
        np.broadcast_to(arrs[k], N).reshape(1, N) for k in ("alpha", "phi", "dx", "dy", "e", "mu", "mu_prime")
    ] + [P]
    chunk = min(_v.positive_int("chunk", chunk), N)
    shift = None
    if hole_velocity_m_s is not None:
        qd_rel = model._relative_qd(cols, hole_velocity_m_s, chunk=chunk)
        shift = cols[1].T - qd_rel
        cols[1] = np.ascontiguousarray(qd_rel.T)
    if law == "stronge":
        out = stronge_batch(model, [np.ascontiguousarray(c, dtype=float) for c in cols], chunk)
    else:
        out = paper_batch(model, cols, N, chunk)
    if shift is not None:
        out["qd_post"] = out["qd_post"] + shift
    status = model.status(out, allow_energy_gain=allow_energy_gain)
    out["status"] = status
    out["energy_gain"] = model.energy_gain(out) & (status == 0)
    bad = status != 0
    if bad.any():
        if on_invalid == "raise":
            i = int(np.argmax(bad))
            single = {k: out[k][i] for k in model.output_names}
            model._raise(single, int(status[i]), where=f"at point {i} ({int(bad.sum())} of {N} points invalid)")
        for k in model.output_names:
            out[k] = out[k].astype(float)
            out[k][bad] = np.nan
    return out


def paper_batch(model, cols, N: int, chunk: int) -> dict[str, np.ndarray]:
    """The paper's law (:attr:`~.model.ImpactModel.function`, mapped) on the columns ``cols``."""
    F = model.mapped(chunk)
    pieces = []
    for _, m, sl in padded_chunks(cols, N, chunk):
        res = F(*sl)
        pieces.append([np.array(r)[:, :m] for r in res])
    out = {}
    for i, name in enumerate(model.output_names):
        arr = np.hstack([pc[i] for pc in pieces])
        out[name] = arr.T if name == "qd_post" else arr.reshape(-1)
    return out
