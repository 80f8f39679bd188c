"""The impact laws an :class:`~.model.ImpactModel` evaluates (issue 26), one switch
``impact_law``:

* ``"paper"`` (default, the reproduction rows): Eqs 2.11-2.14 as printed — Newton's
  restitution on the normal velocity and the fixed-direction friction ``P_t = μ P_n``,
  ``P_t' = μ' P_n`` (can add kinetic energy, see :mod:`.energy`);
* ``"stronge"``: Stronge's energetic law with Coulomb stick-slip integrated in the
  normal impulse (:mod:`.stronge`); isotropic friction (``mu_prime`` must equal ``mu``
  or be left out), never adds kinetic energy.

For ``"stronge"`` the model's symbolic core gives two CasADi functions of the same
inputs as :attr:`ImpactModel.function`: *pre* → the contact-space inverse inertia ``W =
Hᵀ M⁻¹ H`` and the pre-impact contact velocity ``u0 = (v_n, v_t, v_t')`` (taken from the
same expressions as the paper's law, so any change of the pre-impact velocity there —
e.g. a moving hole — reaches both laws), and *post* (inputs plus the compressive impulse
``p``) → every output of :attr:`ImpactModel.function`, with ``q̇' = q̇ − M⁻¹ H p`` and
post-impact velocities ``u0 − W p``. Derivatives: CasADi Jacobians of *pre* and *post*
chained with the kernel's in-regime derivative ``∂p/∂θ``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..errors import ParameterError
from .stronge import REGIMES, stronge_impulse

__all__ = ["IMPACT_LAWS", "check_law", "stronge_functions", "stronge_batch", "stronge_gradient"]

IMPACT_LAWS = ("paper", "stronge")
_W_SYM = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


def check_law(impact_law) -> str:
    """The validated law name."""
    if impact_law not in IMPACT_LAWS:
        raise ParameterError(f"impact_law must be one of {IMPACT_LAWS} (got {impact_law!r})")
    return impact_law


def check_isotropic(mu, mu_prime) -> None:
    """Stronge's law uses one isotropic Coulomb coefficient."""
    if mu_prime is None:
        return
    a, b = np.asarray(mu, float), np.asarray(mu_prime, float)
    if not np.allclose(np.broadcast_to(a, np.broadcast_shapes(a.shape, b.shape)), b, rtol=0, atol=0):
        raise ParameterError("mu_prime must equal mu (or be omitted) under impact_law='stronge': "
                             "Coulomb friction there is isotropic (got mu_prime != mu)")


def stronge_functions(model):
    """(pre, post) CasADi functions of ``model`` (built once, cached on the model)."""
    cached = getattr(model, "_stronge_fns", None)
    if cached is not None:
        return cached
    ex = model._ex
    sx_in = model._sx_in
    H, M = ex["H"], ex["M"]
    MiH = ca.solve(M, H)
    W = H.T @ MiH
    W = 0.5 * (W + W.T)
    u0 = ca.vertcat(ex["vn_pre"], ex["vt_pre"], ex["vtp_pre"])
    names = list(model._input_names)
    pre = ca.Function("impact_pre", sx_in, [ca.reshape(W, 9, 1), u0], names, ["W", "u0"])
    p = ca.SX.sym("P", 3)
    qd = sx_in[1]
    qd_post = qd - MiH @ p
    up = u0 - W @ p
    K_pre = ex["K_pre"]
    K_post = 0.5 * ca.dot(qd_post, M @ qd_post)
    outs = {"Pn": p[0], "Pt": p[1], "Ptp": p[2], "qd_post": qd_post, "vn_pre": u0[0], "vt_pre": u0[1],
            "vtp_pre": u0[2], "vn_post": up[0], "vt_post": up[1], "vtp_post": up[2],
            "gamma": ca.atan2(-up[0], up[1]), "K_pre": K_pre, "K_post": K_post,
            "den": ex["den0"], "den0": ex["den0"], "manip": ex["manip"]}
    post = ca.Function("impact_post", [*sx_in, p], [outs[k] for k in model.output_names],
                       [*names, "P"], list(model.output_names))
    model._stronge_fns = (pre, post, outs, p)
    model._stronge_maps = {}
    return model._stronge_fns


def _compiled_pair(model):
    """(pre, post) as CasADi-generated C compiled to a shared library, once per model,
    when the model itself was compiled (:meth:`~.model.ImpactModel.compile`: the same
    compiler and flags); None when not compiled or when compiling fails (then the SX
    virtual machine runs them, ~3-4x slower)."""
    if getattr(model, "_compiled", None) is None:
        return None
    cached = getattr(model, "_stronge_compiled", False)
    if cached is not False:
        return cached
    import os
    import shutil
    import subprocess
    import tempfile

    pre, post, _, _ = stronge_functions(model)
    model._stronge_compiled = None
    if shutil.which("gcc") is None:
        return None
    d = tempfile.mkdtemp(prefix="pegvib_stronge_")
    name = f"pegvib_stronge_{id(model)}"
    try:
        cg = ca.CodeGenerator(f"{name}.c")
        cg.add(pre)
        cg.add(post)
        cg.generate(d + os.sep)
        lib = os.path.join(d, f"{name}.so")
        subprocess.run(["gcc", "-O2", "-fPIC", "-shared", os.path.join(d, f"{name}.c"), "-o", lib],
                       check=True, capture_output=True, timeout=600)
        model._stronge_compiled = (ca.external("impact_pre", lib), ca.external("impact_post", lib))
    except (OSError, subprocess.SubprocessError, RuntimeError):
        model._stronge_compiled = None
    return model._stronge_compiled


def _mapped(model, which: int, n: int):
    key = (which, n)
    if key not in model._stronge_maps:
        stronge_functions(model)
        pair = _compiled_pair(model)
        f = stronge_functions(model)[which] if pair is None else pair[which]
        model._stronge_maps[key] = f.map(n)
    return model._stronge_maps[key]


def stronge_batch(model, cols, chunk: int) -> dict[str, np.ndarray]:
    """Every output of :attr:`ImpactModel.function` under Stronge's law at the points
    whose input columns are ``cols`` (as :meth:`ImpactModel.evaluate_batch` builds
    them, points in columns), plus ``regime`` (codes of :data:`~.stronge.REGIMES`, −1
    where the point is not an impact) and ``slip_stop_Pn`` (normal impulse at which
    the slip stopped, NaN if it did not). Points that are no impact (v_n <= 0,
    singular, non-finite) get NaN impulses and are classified by the validity function."""
    stronge_functions(model)
    N = cols[0].shape[1]
    chunk = min(chunk, N)

    def run(which, columns):
        F = _mapped(model, which, chunk)
        pieces = []
        for s in range(0, N, chunk):
            sl = [c[:, s:s + chunk] for c in columns]
            m = sl[0].shape[1]
            if m < chunk:
                sl = [np.hstack([c, np.repeat(c[:, -1:], chunk - m, axis=1)]) for c in sl]
            res = F(*[np.ascontiguousarray(c) for c in sl])
            res = res if isinstance(res, (list, tuple)) else [res]
            pieces.append([np.array(r)[:, :m] for r in res])
        return [np.hstack([pc[i] for pc in pieces]) for i in range(len(pieces[0]))]

    Wf, u0 = run(0, cols)
    W = Wf.T.reshape(N, 3, 3).transpose(0, 2, 1)
    u0 = u0.T
    e, mu = cols[6].reshape(-1), cols[7].reshape(-1)
    ok = np.isfinite(W).all(axis=(1, 2)) & np.isfinite(u0).all(axis=1) & (u0[:, 0] > 0) & (W[:, 0, 0] > 0)
    with np.errstate(invalid="ignore"):
        ok &= np.linalg.eigvalsh(np.where(ok[:, None, None], W, np.eye(3)))[:, 0] > 1e-14 * np.where(
            ok, W[:, 0, 0], 1)
    P = np.full((N, 3), np.nan)
    regime = np.full(N, -1)
    x_stop = np.full(N, np.nan)
    if ok.any():
        k = stronge_impulse(W[ok], u0[ok], mu[ok], e[ok])
        P[ok], regime[ok], x_stop[ok] = k["p"], k["regime"], k["x_stop"]
    res = run(1, [*cols, np.ascontiguousarray(P.T)])
    out = {}
    for i, name in enumerate(model.output_names):
        out[name] = res[i].T if name == "qd_post" else res[i].reshape(-1)
    out["regime"] = regime
    out["slip_stop_Pn"] = x_stop
    return out


def stronge_gradient(model, output: str, args) -> dict[str, np.ndarray]:
    """Derivatives of one output at one point under Stronge's law with respect to every
    input (as :meth:`ImpactModel.gradient`): ``∂post/∂x + ∂post/∂p · ∂p/∂θ · ∂θ/∂x``,
    ``θ = (u0, W, μ, e)``, the in-regime derivative of :func:`~.stronge.stronge_impulse`
    (complex-step forward mode, no differencing). Also returns ``regime`` (name)."""
    pre, post, outs, psym = stronge_functions(model)
    key = ("grad", output)
    if key not in model._stronge_maps:
        y = outs[output]
        W9, u0 = pre(*model._sx_in)
        theta = ca.vertcat(u0, *[W9[a + 3 * b] for a, b in _W_SYM])
        jx = [ca.jacobian(y, x) for x in model._sx_in]
        jth = [ca.jacobian(theta, x) for x in model._sx_in]
        model._stronge_maps[key] = ca.Function(
            f"dstronge_{output}", [*model._sx_in, psym],
            [*jx, ca.jacobian(y, psym), *jth, W9, u0])
    f = model._stronge_maps[key]
    nin = len(model._sx_in)
    W9, u0 = (np.array(v) for v in pre(*args))
    W = W9.reshape(3, 3, order="F")
    u0 = u0.reshape(-1)
    e, mu = float(args[6]), float(args[7])
    k = stronge_impulse(W, u0, mu, e, derivatives=True)
    p = k["p"][0]
    res = [np.array(r) for r in f(*args, p)]
    jx, jp, jth = res[:nin], res[nin], res[nin + 1:2 * nin + 1]
    dp = k["dp_dtheta"][0]  # 3 × 11
    out = {}
    names = model._input_names
    for i, name in enumerate(names):
        d = jx[i] + jp @ (dp[:, :9] @ jth[i])
        if name == "mu":
            d = d + jp @ dp[:, 9:10]
        if name == "e":
            d = d + jp @ dp[:, 10:11]
        out[name] = d.reshape(-1) if d.shape[0] == 1 else d
    out["regime"] = REGIMES[int(k["regime"][0])]
    return out

