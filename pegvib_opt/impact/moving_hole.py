"""The moving hole (the part on the x–y table): joint velocities of the motion relative
to the hole, ``q̇ − J_c⁺ v_h``, whose contact-point velocity is the peg's minus the
hole's (see :meth:`ImpactModel.relative_qd <.model.ImpactModel.relative_qd>`)."""

from __future__ import annotations

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from .batch import padded_chunks


def relative_qd_columns(model, cols, hole_velocity_m_s, *, chunk: int | None = None) -> np.ndarray:
    """Joint velocities (N×n) whose contact-point velocity is the peg's minus the
    hole's, from the argument columns ``cols`` of ``model.function`` (each n_i × N, or
    the argument list of one point)."""
    single = not isinstance(cols[0], np.ndarray) or cols[0].ndim == 1
    if single:
        cols = [np.asarray(c, float).reshape(-1, 1) for c in cols]
    N = cols[0].shape[1]
    vh = _v.finite_array("hole_velocity_m_s", hole_velocity_m_s)
    vh = vh.reshape(-1, 3) if vh.ndim > 1 else vh.reshape(1, -1)
    if vh.shape[1] != 3 or vh.shape[0] not in (1, N):
        raise ParameterError(f"hole_velocity_m_s must have 3 entries or shape ({N}, 3) "
                             f"(got shape {np.shape(hole_velocity_m_s)})")
    vh = np.broadcast_to(vh, (N, 3))
    chunk = min(chunk or N, N)
    if chunk not in model._jacobian_maps:
        model._jacobian_maps[chunk] = model._jacobian.map(chunk)
    F = model._jacobian_maps[chunk]
    J = np.empty((N, 3, model.n))
    for s, m, sl in padded_chunks(cols, N, chunk):
        Jm = np.array(F(*sl))  # 3 × (n·chunk)
        J[s:s + m] = Jm.reshape(3, chunk, model.n).transpose(1, 0, 2)[:m]
    dq = np.stack([np.linalg.lstsq(J[i], vh[i], rcond=None)[0] for i in range(N)]) \
        if N <= 8 else np.einsum("nij,nj->ni", np.linalg.pinv(J), vh)
    resid = np.linalg.norm(np.einsum("nij,nj->ni", J, dq) - vh, axis=1)
    scale = np.linalg.norm(vh, axis=1)
    bad = resid > 1e-9 * np.maximum(scale, 1e-300)
    if bad.any():
        i = int(np.argmax(bad))
        raise ParameterError(
            f"hole_velocity_m_s must lie in the span of the contact-point Jacobian (no "
            f"joint motion reproduces it at point {i}: residual {resid[i]:.3g} m/s)")
    qd = cols[1].T
    return qd - dq
