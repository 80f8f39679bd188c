"""Impact of the peg on the chamfer for a general serial manipulator (paper 2.1–2.3,
Eqs 2.1–2.6, 2.11–2.15, 2.22), symbolic in CasADi.

Model
-----
* Impact frame ``ᵉT_p`` (Fig 2.4) from the end-effector frame to the impact frame
  ``n-t-t'``, composed as the paper's own product ``P_x(d_x) · P_y(d_y) · R_z(−φ) ·
  R_n(180° − α) · R_t(90°)``: the contact point sits at ``(d_x, d_y, 0)`` in the
  end-effector frame (translations along the end-effector axes, steps 2–3), then the
  three rotations about the moving axes (steps 1, 4, 5). This reproduces the
  coefficients of Eq 2.10 and, unlike the printed matrix, is orthonormal.
  ``n`` points from the peg into the chamfer, ``t`` lies in the chamfer surface, down
  the slope when the end-effector ``z`` axis points down (as for the SCARA), ``t'`` is
  horizontal.
* Generalized impulse (Eq 2.5, point contact so ``G = 0``): ``H_j = (r_j × F)·u_j``
  (revolute) or ``F·u_j`` (prismatic), with ``F = ⁰R_p P`` the impulse on the peg,
  ``u_j = z_{j-1}`` and ``r_j`` from the origin of frame ``j-1`` to the contact point.
* Impact equations (Eq 2.6): ``M(q)(q̇' − q̇) = H(P)``; restitution (Eq 2.11)
  ``nᵀ J_c q̇' = −e nᵀ J_c q̇``; friction (Eqs 2.12–2.13) ``P_t = μ P_n``,
  ``P_t' = μ' P_n`` — the (n+3)×(n+3) linear system of Eq 2.14, solved in closed form
  by the Schur complement; :meth:`ImpactModel.system` returns the literal matrix.
* Departure angle (Eq 2.22): ``γ = atan2(−v_n', v_t')`` — the angle between the tip's
  post-impact velocity and the chamfer surface, in ``[0, π]``; below 90° the peg leaves
  moving down the chamfer.

Signs reported
--------------
The paper's ``P`` is the impulse on the peg in ``n-t-t'``; since ``n`` points into
the chamfer its ``P_n`` is negative for a real impact. We report the *compressive*
impulses ``Pn = −P·n``, ``Pt = −P·t``, ``Ptp = −P·t'`` (N s), positive for an impact, so
``Pt = μ Pn`` and ``Ptp = μ' Pn`` as in Eqs 2.12–2.13. Velocities are reported along the
paper's ``n, t, t'``: an approaching contact has ``vn_pre > 0`` and ``vn_post = −e vn_pre``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass

import casadi as ca
import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from . import batch as _batch
from .batch import flag as _flag
from .frame import _contact, generalized_impulse, impact_frame, impact_frame_sx
from .laws import check_isotropic, check_law, stronge_batch, stronge_gradient
from .manipulator import SerialManipulator, SymbolicManipulator
from .moving_hole import relative_qd_columns
from .stronge import REGIMES
from .validity import (
    ENERGY_RTOL,
    SCALAR_OUTPUTS,
    STATUS,
    energy_gain,
    impact_status,
    raise_for_status,
)

__all__ = [
    "ImpactResult",
    "ImpactModel",
    "impact_frame",
    "impact_frame_sx",
    "generalized_impulse",
    "SCALAR_OUTPUTS",
    "ENERGY_RTOL",
]

_DIAG_OUTPUTS = ("den", "den0", "manip")
_INPUTS = ("q", "qd", "alpha", "phi", "dx", "dy", "e", "mu", "mu_prime", "p")
_PARAM_KINDS = ("positive", "nonnegative", "finite")


@dataclass(frozen=True)
class ImpactResult:
    """One impact evaluation. Impulses in N s (compressive, positive), velocities in m/s
    along the paper's ``n, t, t'`` axes, ``gamma_rad`` the departure angle (Eq 2.22),
    ``qd_post`` the post-impact joint velocities, kinetic energies in J."""

    Pn_Ns: float
    Pt_Ns: float
    Ptp_Ns: float
    qd_post: tuple[float, ...]
    vn_pre_m_s: float
    vt_pre_m_s: float
    vtp_pre_m_s: float
    vn_post_m_s: float
    vt_post_m_s: float
    vtp_post_m_s: float
    gamma_rad: float
    kinetic_energy_pre_J: float
    kinetic_energy_post_J: float
    energy_gain: bool = False
    """True when the post-impact kinetic energy exceeds the pre-impact one (beyond
    rounding): possible only with the paper's fixed-direction friction law, and returned
    only when the caller opted in with ``allow_energy_gain=True``."""
    impact_law: str = "paper"
    """``"paper"`` (Eqs 2.11-2.14) or ``"stronge"`` (:mod:`.stronge`)."""
    regime: str = ""
    """Stronge's law only: the stick-slip regime (:data:`~.stronge.REGIMES`)."""

    @property
    def gamma_deg(self) -> float:
        return math.degrees(self.gamma_rad)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["qd_post"] = list(self.qd_post)
        d["gamma_deg"] = self.gamma_deg
        return d




class ImpactModel:
    """The impact model of one manipulator as CasADi functions.

    ``sym`` is a :class:`SymbolicManipulator` whose constants may depend on the symbol
    vector ``params`` (e.g. link masses and lengths, see :mod:`pegvib_opt.scara`);
    ``param_values`` are its nominal values and ``param_names`` their names;
    ``param_kinds`` (name → ``"positive"``, ``"nonnegative"`` or ``"finite"``, the
    default) is the range every entry point checks for values given through ``params=``
    (the SCARA: masses, lengths, radii > 0, motor inertias >= 0).

    :attr:`function` is a ``casadi.Function`` with inputs ``q, qd, alpha, phi, dx, dy, e,
    mu, mu_prime, p`` and outputs ``Pn, Pt, Ptp, qd_post, vn_pre, …, gamma, K_pre, K_post``
    plus the diagnostics ``den`` (nᵀJ M⁻¹ W, 1/kg), ``den0`` (same with μ = μ' = 0) and
    ``manip`` (det(JJᵀ)/(tr(JJᵀ)/3)³ of the contact Jacobian, 0 at a kinematic
    singularity). Derivatives: :meth:`gradient` or CasADi's own AD on :attr:`function`.
    """

    def __init__(self, sym: SymbolicManipulator, *, params=None, param_values=(),
                 param_names: Sequence[str] = (), singularity_tol: float = 1e-6,
                 singularity_hint: str = "", param_kinds: Mapping[str, str] | None = None):
        if not isinstance(sym, SymbolicManipulator):
            raise ParameterError(f"sym must be a SymbolicManipulator (got {type(sym).__name__})")
        if sym.n < 1:
            raise ParameterError("the manipulator must have at least one joint (got 0)")
        self.sym = sym
        n = self.n = sym.n
        self.singularity_tol = _v.positive("singularity_tol", singularity_tol)
        self.singularity_hint = singularity_hint
        p = params if params is not None else ca.SX.sym("p", 0)
        self.param_names = tuple(param_names)
        self.param_values = np.asarray(param_values, float).reshape(-1)
        if self.param_values.size != p.numel() or len(self.param_names) != p.numel():
            raise ParameterError("param_values and param_names must match params")
        self.param_kinds = dict(param_kinds or {})
        for k, kind in self.param_kinds.items():
            if k not in self.param_names or kind not in _PARAM_KINDS:
                raise ParameterError(f"param_kinds: {k!r} must be a parameter name with a kind in "
                                     f"{_PARAM_KINDS} (got {kind!r})")
        kinds = [self.param_kinds.get(k, "finite") for k in self.param_names]
        self._positive = np.array([k == "positive" for k in kinds], bool)
        self._nonnegative = np.array([k == "nonnegative" for k in kinds], bool)
        self._check_vector(self.param_values)
        q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
        alpha, phi, dx, dy = (ca.SX.sym(s) for s in ("alpha", "phi", "dx", "dy"))
        e, mu, mup = ca.SX.sym("e"), ca.SX.sym("mu"), ca.SX.sym("mu_prime")
        self._sx_in = [q, qd, alpha, phi, dx, dy, e, mu, mup, p]
        self._input_names = _INPUTS
        ex = self._expressions(*self._sx_in[:-1])
        self._ex = ex
        outs = [ex[k] for k in ("Pn", "Pt", "Ptp", "qd_post")] + [ex[k] for k in SCALAR_OUTPUTS[3:]] \
            + [ex[k] for k in _DIAG_OUTPUTS]
        self.output_names = ("Pn", "Pt", "Ptp", "qd_post") + SCALAR_OUTPUTS[3:] + _DIAG_OUTPUTS
        self.function = ca.Function("impact", self._sx_in, outs, list(_INPUTS), list(self.output_names))
        self._system = ca.Function("impact_system", self._sx_in, [ex["A"], ex["b"], ex["x"]],
                                   list(_INPUTS), ["A", "b", "x"])
        self._jacobian = ca.Function("contact_jacobian", self._sx_in, [ex["Jc"]], list(_INPUTS),
                                     ["Jc"])
        self._jacobian_maps: dict[int, ca.Function] = {}
        self._maps: dict[int, ca.Function] = {}
        self._grads: dict = {}
        self._compiled: ca.Function | None = None

    @classmethod
    def from_manipulator(cls, manipulator: SerialManipulator, **kw) -> ImpactModel:
        """Impact model of a numeric :class:`SerialManipulator` (no geometry parameters)."""
        return cls(manipulator.symbolic(), **kw)

    # ------------------------------------------------------------------ symbolic core
    def _expressions(self, q, qd, alpha, phi, dx, dy, e, mu, mup) -> dict:
        sym, n = self.sym, self.n
        eTp = impact_frame_sx(alpha, phi, dx, dy)
        M = sym.mass_matrix(q)
        _, pc, R0p = _contact(sym, q, eTp)
        Jc = ca.jacobian(pc, q)
        nh, th, tph = R0p[:, 0], R0p[:, 1], R0p[:, 2]
        v = Jc @ qd
        vn, vt, vtp = ca.dot(nh, v), ca.dot(th, v), ca.dot(tph, v)
        # generalized impulse of unit impulse components (Eq 2.5 is linear in P)
        Hmat = ca.horzcat(*[generalized_impulse(sym, q, eTp, ca.SX(np.eye(3)[:, k])) for k in range(3)])
        W = Hmat @ ca.vertcat(1, mu, mup)  # per unit (paper-sign) P_n
        MiW = ca.solve(M, W)
        MiH = ca.solve(M, Hmat[:, 0])
        nJ = (nh.T @ Jc).T
        den = ca.dot(nJ, MiW)
        den0 = ca.dot(nJ, MiH)
        Pn_paper = -(1 + e) * vn / den
        qd_post = qd + MiW * Pn_paper
        v2 = Jc @ qd_post
        vn2, vt2, vtp2 = ca.dot(nh, v2), ca.dot(th, v2), ca.dot(tph, v2)
        # column-normalised (length-scale free): a huge or tiny robot is not "singular"
        norms = ca.sqrt(ca.sum1(Jc * Jc))
        Jn = Jc / ca.repmat(ca.fmax(norms, 1e-300 + 1e-12 * ca.mmax(norms)), 3, 1)
        G = Jn @ Jn.T if n >= 3 else Jn.T @ Jn
        k = min(3, n)
        manip = ca.det(G) / (ca.trace(G) / k) ** k
        # literal (n+3)x(n+3) system of Eq 2.14 (unknowns q̇', P_n, P_t, P_t' in paper signs)
        A = ca.SX.zeros(n + 3, n + 3)
        A[:n, :n] = M
        A[:n, n:] = -Hmat
        A[n, :n] = nJ.T
        A[n + 1, n], A[n + 1, n + 1] = mu, -1
        A[n + 2, n], A[n + 2, n + 2] = mup, -1
        b = ca.vertcat(M @ qd, -e * vn, 0, 0)
        x = ca.vertcat(qd_post, Pn_paper, mu * Pn_paper, mup * Pn_paper)
        return {
            "Pn": -Pn_paper, "Pt": -mu * Pn_paper, "Ptp": -mup * Pn_paper, "qd_post": qd_post,
            "vn_pre": vn, "vt_pre": vt, "vtp_pre": vtp, "vn_post": vn2, "vt_post": vt2,
            "vtp_post": vtp2, "gamma": ca.atan2(e * vn, vt2),  # -v_n' = e v_n exactly (Eq 2.11)
            "K_pre": 0.5 * ca.dot(qd, M @ qd), "K_post": 0.5 * ca.dot(qd_post, M @ qd_post),
            "den": den, "den0": den0, "manip": manip, "A": A, "b": b, "x": x, "M": M, "Jc": Jc,
            "H": Hmat,  # generalized impulses of unit n, t, t' impulses (Stronge's law, .laws)
        }

    # ------------------------------------------------------------------ input handling
    def _point(self, q, qd, alpha_rad, phi_rad, e, mu, mu_prime, dx_m, dy_m, params):
        n = self.n
        qa = _v.finite_array("q", q).reshape(-1)
        qda = _v.finite_array("qd", qd).reshape(-1)
        if qa.size != n or qda.size != n:
            raise ParameterError(f"q and qd must have {n} entries (got {qa.size}, {qda.size})")
        a = _v.in_range("alpha_rad (chamfer angle)", alpha_rad, 0.0, math.pi / 2,
                        lo_open=True, hi_open=True, unit="rad")
        ee = _v.in_range("e (coefficient of restitution)", e, 0.0, 1.0)
        m = _v.nonnegative("mu (friction coefficient)", mu)
        mp = m if mu_prime is None else _v.nonnegative("mu_prime (friction coefficient along t')", mu_prime)
        p = self._params(params)
        return [qa, qda, a, _v.finite("phi_rad", phi_rad), _v.finite("dx_m", dx_m),
                _v.finite("dy_m", dy_m), ee, m, mp, p]

    def _params(self, params) -> np.ndarray:
        if params is None:
            return self.param_values
        if isinstance(params, Mapping):
            unknown = set(params) - set(self.param_names)
            if unknown:
                raise ParameterError(f"unknown parameter(s) {sorted(unknown)}; known: {list(self.param_names)}")
            vals = self.param_values.copy()
            for k, val in params.items():
                vals[self.param_names.index(k)] = _v.finite(k, val)
                self._check_param(k, vals[self.param_names.index(k)])
            return vals
        arr = _v.finite_array("params", params).reshape(-1)
        if arr.size != self.param_values.size:
            raise ParameterError(f"params must have {self.param_values.size} entries (got {arr.size})")
        self._check_vector(arr)
        return arr

    def _check_vector(self, arr: np.ndarray) -> None:
        """Ranges of a full parameter vector (one vectorised test, then the first bad name)."""
        bad = (self._positive & ~(arr > 0)) | (self._nonnegative & ~(arr >= 0))
        if bad.any():
            i = int(np.argmax(bad))
            self._check_param(self.param_names[i], arr[i])

    def _check_param(self, name: str, values) -> None:
        """Range of one geometry parameter (``param_kinds``): masses, lengths and radii
        > 0, inertias >= 0; ``values`` scalar or array."""
        kind = self.param_kinds.get(name, "finite")
        arr = np.atleast_1d(np.asarray(values, float))
        if kind == "positive" and np.any(arr <= 0):
            raise ParameterError(f"{name} must be > 0 (got {arr[arr <= 0][0]:g})")
        if kind == "nonnegative" and np.any(arr < 0):
            raise ParameterError(f"{name} must be >= 0 (got {arr[arr < 0][0]:g})")

    def status(self, out: Mapping[str, np.ndarray], *, allow_energy_gain: bool = False) -> np.ndarray:
        """The one validity function of :meth:`evaluate`, :meth:`evaluate_batch` and
        :meth:`gradient` (:func:`~.validity.impact_status`): per point 0 ok, 1 kinematic
        singularity, 2 no approach, 3 singular impact system, 4 numerically out of range,
        5 kinetic-energy gain (only when ``allow_energy_gain`` is False)."""
        return impact_status(out, singularity_tol=self.singularity_tol, allow_energy_gain=allow_energy_gain)

    energy_gain = staticmethod(energy_gain)

    def _raise(self, out: Mapping, code: int, where: str = "") -> None:
        raise_for_status(out, code, singularity_tol=self.singularity_tol, hint=self.singularity_hint, where=where)

    def _evaluate_point(self, args, allow_energy_gain: bool, impact_law: str = "paper") -> dict:
        """Raw outputs at one point (floats, ``qd_post`` an array) after the validity
        function :meth:`status`; raises :class:`ModelError` where it fails."""
        if impact_law == "stronge":
            check_isotropic(args[7], args[8])
            cols = [np.asarray(a, float).reshape(-1, 1) for a in args]
            raw = stronge_batch(self, cols, 1)
            out = {k: np.asarray(raw[k]).reshape(-1) for k in self.output_names}
            out["regime"] = np.asarray(raw["regime"]).reshape(-1)
        else:
            res = self.function(*args)
            out = {k: np.array(v).reshape(-1) for k, v in zip(self.output_names, res, strict=False)}
        out = {k: (float(v[0]) if k != "qd_post" else v) for k, v in out.items()}
        code = int(self.status(out, allow_energy_gain=allow_energy_gain)[0])
        if code:
            self._raise(out, code)
        return out

    def evaluate(self, q, qd, *, alpha_rad: float, phi_rad: float = 0.0, e: float = 0.3,
                 mu: float = 0.2, mu_prime: float | None = None, dx_m: float = 0.0,
                 dy_m: float = 0.0, params=None, allow_energy_gain: bool = False,
                 hole_velocity_m_s=None, impact_law: str = "paper") -> ImpactResult:
        """One impact. ``mu_prime`` defaults to ``mu`` (as the paper). ``params`` overrides
        geometry parameters by name (mapping) or as a full vector. ``hole_velocity_m_s``
        (3 values, base frame, m/s; None = at rest) is the velocity of the part with the
        hole at contact (e.g. the x–y table's path velocity): see :meth:`relative_qd`. Raises
        :class:`ParameterError` for bad input and :class:`ModelError` at a kinematic
        singularity, when the contact does not approach the chamfer, when the system is
        singular, when the numbers overflow, and — unless ``allow_energy_gain`` (the
        paper's friction law taken as printed) — when the impact would add kinetic
        energy (see :meth:`status`). ``impact_law``: ``"paper"`` or ``"stronge"``
        (:mod:`.laws`; Stronge's needs ``mu_prime`` equal to ``mu`` or omitted)."""
        law = check_law(impact_law)
        args = self._point(q, qd, alpha_rad, phi_rad, e, mu, mu_prime, dx_m, dy_m, params)
        shift = None
        if hole_velocity_m_s is not None:
            rel = self._relative_qd(args, hole_velocity_m_s)
            shift = args[1] - rel[0]
            args[1] = rel[0]
        out = self._evaluate_point(args, _flag("allow_energy_gain", allow_energy_gain), law)
        regime = REGIMES.get(int(out.pop("regime", -1)), "")
        if shift is not None:
            out["qd_post"] = out["qd_post"] + shift
        return ImpactResult(
            out["Pn"], out["Pt"], out["Ptp"], tuple(float(x) for x in out["qd_post"]),
            out["vn_pre"], out["vt_pre"], out["vtp_pre"], out["vn_post"], out["vt_post"],
            out["vtp_post"], out["gamma"], out["K_pre"], out["K_post"], bool(self.energy_gain(out)[0]),
            law, regime)



    def system(self, q, qd, *, alpha_rad, phi_rad=0.0, e=0.3, mu=0.2, mu_prime=None, dx_m=0.0,
               dy_m=0.0, params=None):
        """The literal (n+3)×(n+3) system ``A x = b`` of Eq 2.14 and its solution ``x =
        (q̇', P_n, P_t, P_t')`` in the paper's signs (``P_n < 0`` for an impact)."""
        args = self._point(q, qd, alpha_rad, phi_rad, e, mu, mu_prime, dx_m, dy_m, params)
        A, b, x = self._system(*args)
        return np.array(A), np.array(b).reshape(-1), np.array(x).reshape(-1)

    def compile(self, *, directory: str | None = None, compiler: str = "gcc",
                flags: Sequence[str] = ("-O2",)) -> bool:
        """Generate C for :attr:`function` with CasADi, compile it to a shared library
        and use it for :meth:`evaluate_batch` from now on (about 3-4x faster than the SX
        virtual machine). Returns False, and keeps the SX backend, when no working
        compiler is found. ``directory`` defaults to a fresh temporary folder."""
        import os
        import shutil
        import subprocess
        import tempfile

        if self._compiled is not None:
            return True
        if shutil.which(compiler) is None:
            return False
        d = directory or tempfile.mkdtemp(prefix="pegvib_impact_")
        name = f"pegvib_impact_{id(self)}"
        try:
            cg = ca.CodeGenerator(f"{name}.c")
            cg.add(self.function)
            cg.generate(d + os.sep)
            lib = os.path.join(d, f"{name}.so")
            subprocess.run([compiler, *flags, "-fPIC", "-shared", os.path.join(d, f"{name}.c"), "-o", lib],
                           check=True, capture_output=True, timeout=600)
            self._compiled = ca.external("impact", lib)
        except (OSError, subprocess.SubprocessError, RuntimeError):
            return False
        self._maps.clear()
        return True

    @property
    def backend(self) -> str:
        """``"c"`` after a successful :meth:`compile`, else ``"sx"``."""
        return "sx" if self._compiled is None else "c"

    def mapped(self, n_points: int) -> ca.Function:
        """``function.map(n_points)`` (serial, cached; the compiled C function after
        :meth:`compile`): columns are points."""
        n_points = _v.positive_int("n_points", n_points)
        if n_points not in self._maps:
            f = self.function if self._compiled is None else self._compiled
            self._maps[n_points] = f.map(n_points)
        return self._maps[n_points]

    def evaluate_batch(self, q, qd, *, alpha_rad, phi_rad=0.0, e=0.3, mu=0.2, mu_prime=None,
                       dx_m=0.0, dy_m=0.0, params=None, on_invalid: str = "raise",
                       chunk: int = 4096, allow_energy_gain: bool = False,
                       hole_velocity_m_s=None, impact_law: str = "paper") -> dict[str, np.ndarray]:
        """Vectorised :meth:`evaluate` over N points (CasADi ``map``). ``q``/``qd`` are N×n
        (or n, broadcast); scalars broadcast; ``params`` is a mapping of name → scalar or
        N-array. Returns a dict of arrays (``qd_post`` N×n) plus ``status`` (the codes of
        :meth:`status`: 0 ok, 1 kinematic singularity, 2 no approach, 3 singular system,
        4 numerically out of range, 5 kinetic-energy gain unless ``allow_energy_gain``) and
        ``energy_gain`` (bool: K' > K beyond rounding). ``on_invalid="raise"`` raises
        :class:`ModelError` naming the first bad point; ``"mask"`` sets its outputs to NaN
        and keeps the status. ``hole_velocity_m_s`` (3 or N×3, base frame, m/s; None = at
        rest) as in :meth:`evaluate`. ``impact_law="stronge"`` evaluates Stronge's energetic
        stick-slip law (:mod:`.laws`) and adds ``regime`` (codes of
        :data:`~.stronge.REGIMES`, −1 where invalid) and ``slip_stop_Pn`` (N s)."""
        return _batch.evaluate_batch(
            self, q, qd, alpha_rad=alpha_rad, phi_rad=phi_rad, e=e, mu=mu, mu_prime=mu_prime,
            dx_m=dx_m, dy_m=dy_m, params=params, on_invalid=on_invalid, chunk=chunk,
            allow_energy_gain=allow_energy_gain, hole_velocity_m_s=hole_velocity_m_s,
            impact_law=impact_law)

    def _paper_batch(self, cols, N: int, chunk: int) -> dict[str, np.ndarray]:
        return _batch.paper_batch(self, cols, N, chunk)

    # ------------------------------------------------------------------ moving hole
    def _relative_qd(self, cols, hole_velocity_m_s, *, chunk: int | None = None) -> np.ndarray:
        """Joint velocities (N×n) whose contact-point velocity is the peg's minus the
        hole's (:func:`~.moving_hole.relative_qd_columns`)."""
        return relative_qd_columns(self, cols, hole_velocity_m_s, chunk=chunk)


    def relative_qd(self, q, qd, hole_velocity_m_s, *, alpha_rad, phi_rad=0.0, dx_m=0.0,
                    dy_m=0.0, params=None) -> np.ndarray:
        """The joint velocities of the motion *relative to the hole*: ``q̇ − J_c⁺ v_h``,
        whose contact-point velocity is the peg's minus the hole's ``v_h`` (3 values, base
        frame, m/s). The hole's part moves with the x–y table, a rigid translation
        unaffected by the impact (its drive holds the velocity), so in its frame — an
        inertial frame during the impact — the impact is the one at rest with this
        relative velocity: Pn, Pt, Ptp, the n-t-t' velocities, γ and the kinetic
        energies (hence the energy-gain test: the energy the contact dissipates) are
        those of :meth:`evaluate` at ``relative_qd`` with the hole at rest, and the
        robot's own post-impact joint velocities are ``qd_post + J_c⁺ v_h``. Any joint
        velocity with that contact velocity gives the same impulse and γ (they depend on
        q̇ only through J_c q̇); the minimum-norm one is returned. A ``v_h`` no joint motion
        reproduces (outside the span of J_c, e.g. a planar arm) is a ParameterError."""
        args = self._point(q, qd, alpha_rad, phi_rad, 0.3, 0.2, None, dx_m, dy_m, params)
        return self._relative_qd(args, hole_velocity_m_s)[0]

    # ------------------------------------------------------------------ derivatives
    def derivative_function(self, output: str) -> ca.Function:
        """A ``casadi.Function`` with the same inputs returning the Jacobian of
        ``output`` with respect to every input (``d<output>_d<input>``)."""
        if output not in self.output_names:
            raise ParameterError(f"output must be one of {list(self.output_names)} (got {output!r})")
        if output not in self._grads:
            y = self._ex[output]
            outs = [ca.jacobian(y, x) for x in self._sx_in]
            self._grads[output] = ca.Function(
                f"d{output}", self._sx_in, outs, list(_INPUTS), [f"d{output}_d{x}" for x in _INPUTS])
        return self._grads[output]

    def gradient(self, output: str, q, qd, *, alpha_rad, phi_rad=0.0, e=0.3, mu=0.2,
                 mu_prime=None, dx_m=0.0, dy_m=0.0, params=None,
                 allow_energy_gain: bool = False, impact_law: str = "paper") -> dict[str, np.ndarray]:
        """Derivatives of one output at one point with respect to ``q, qd, alpha, phi, dx,
        dy, e, mu, mu_prime`` and the geometry parameters ``p`` (dict of arrays; when
        ``mu_prime`` is None the ``mu`` entry is the total derivative through both).
        Refuses exactly where :meth:`evaluate` refuses (same validity function,
        :meth:`status`). ``impact_law="stronge"``: the derivative inside the stick-slip
        regime of the point (reported as ``regime``; :func:`~.laws.stronge_gradient`)."""
        if output not in self.output_names:
            raise ParameterError(f"output must be one of {list(self.output_names)} (got {output!r})")
        law = check_law(impact_law)
        args = self._point(q, qd, alpha_rad, phi_rad, e, mu, mu_prime, dx_m, dy_m, params)
        if law == "stronge":
            self._evaluate_point(args, _flag("allow_energy_gain", allow_energy_gain), law)  # same refusals
            out = stronge_gradient(self, output, args)
            if mu_prime is None:
                out["mu"] = out["mu"] + out["mu_prime"]
            return out
        self._evaluate_point(args, _flag("allow_energy_gain", allow_energy_gain))
        res = self.derivative_function(output)(*args)
        out = {name: np.array(r).reshape(-1) if np.array(r).shape[0] == 1 else np.array(r)
               for name, r in zip(_INPUTS, res, strict=False)}
        if mu_prime is None:
            out["mu"] = out["mu"] + out["mu_prime"]
        return out

    def status_name(self, code: int) -> str:
        return STATUS.get(int(code), "?")
