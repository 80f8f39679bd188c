"""The SCARA of paper 2.4 (Adept One style): DH table 2.1, nominal values of Table 2.2
and the link shapes of Figs 2.5–2.7, as a symbolic :class:`~pegvib_opt.impact.ImpactModel`
whose geometry parameters are CasADi symbols (so derivatives with respect to masses and
lengths are available).

Joints ``q = (θ1, θ2, d3, θ4)``; DH rows ``(α, a, d, θ)``: ``(0, a1, d1, θ1)``,
``(180°, a2, 0, θ2)``, ``(0, 0, d3, 0)`` (prismatic), ``(0, 0, 0, θ4)``. Frames 2–4 have
``z`` pointing down, so ``ḋ3 > 0`` moves the peg down, towards the chamfer.

Link shapes (derived here; the printed J^1 and J^2 are garbled, see PAPER-GUIDE.md):

* Links 1 and 2 (Figs 2.5, 2.6): a rectangular box (part A, mass m_i1) of length a_i
  between the joint axes, width 2 r_i and height h_i, with two semi-cylindrical ends of
  radius r_i: part C (m_i3) around the proximal joint axis (joint i), part B (m_i2)
  around the distal one (joint i+1), both protruding outward. This is the placement the
  printed J¹₁₁ and J¹₁₃ imply (the printed a11 of Eq 2.14 swaps B and C; at the nominal
  values m_i2 = m_i3 so the numbers do not depend on it). The printed J¹₁₄ = −a1 m/2
  drops the semicylinders' offsets; we keep them. The body is centred on its frame's
  x-y plane (z ∈ [−h/2, h/2]); heights and vertical offsets do not enter the impact
  equations because links 1 and 2 only rotate about vertical axes.
* Links 3 and 4 (Fig 2.7): identical solid cylinders, mass m3, radius r3, length a3,
  along z ∈ [−a3, 0] of their frames (the printed matrix).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import casadi as ca
import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from .manipulator import DHJoint, LinkInertia, SerialManipulator, SymbolicManipulator
from .model import ImpactModel, ImpactResult
from .nominal import D3_NOMINAL_M

__all__ = [
    "ScaraParameters",
    "ScaraState",
    "ScaraImpact",
    "scara_manipulator",
    "scara_impact_model",
    "link12_pseudo_inertia",
    "cylinder_pseudo_inertia",
    "PARAMETER_NAMES",
    "PARAMETER_KINDS",
    "D3_NOMINAL_M",
]

@dataclass(frozen=True)
class ScaraParameters:
    """SCARA geometry and masses (Table 2.2) plus the values the paper leaves out.

    Defaults not in the paper: ``h1_m``, ``h2_m`` (link heights, = 2 r_i; they do not
    affect the impact), motor inertias ``I1..I4`` = 0 (Eq 2.7 has none), ``ag_m`` = 0
    (tool offset ⁴T_e along z4).
    """

    a1_m: float = 0.5
    a2_m: float = 0.4
    a3_m: float = 0.5
    r1_m: float = 0.1
    r2_m: float = 0.08
    r3_m: float = 0.04
    d1_m: float = 0.5
    h1_m: float = 0.2
    h2_m: float = 0.16
    m11_kg: float = 20.0
    m12_kg: float = 3.0
    m13_kg: float = 3.0
    m21_kg: float = 15.0
    m22_kg: float = 1.0
    m23_kg: float = 1.0
    m3_kg: float = 5.0
    I1_kgm2: float = 0.0
    I2_kgm2: float = 0.0
    I3_kg: float = 0.0
    I4_kgm2: float = 0.0
    ag_m: float = 0.0

    def __post_init__(self):
        check = {"nonnegative": _v.nonnegative, "finite": _v.finite, "positive": _v.positive}
        for f in fields(self):
            object.__setattr__(self, f.name, check[PARAMETER_KINDS[f.name]](f.name, getattr(self, f.name)))

    def vector(self) -> np.ndarray:
        return np.array([getattr(self, n) for n in PARAMETER_NAMES], float)

    def replace(self, **kw) -> ScaraParameters:
        unknown = set(kw) - set(PARAMETER_NAMES)
        if unknown:
            raise ParameterError(f"unknown SCARA parameter(s) {sorted(unknown)}; known: {list(PARAMETER_NAMES)}")
        d = asdict(self)
        d.update(kw)
        return ScaraParameters(**d)


PARAMETER_NAMES = tuple(f.name for f in fields(ScaraParameters))
PARAMETER_KINDS = {n: ("nonnegative" if n.startswith("I") else "finite" if n in ("ag_m", "d1_m") else "positive")
                   for n in PARAMETER_NAMES}
"""Valid range of each parameter (as :class:`ScaraParameters` checks it): masses,
lengths and radii > 0, motor inertias >= 0, d1 and the tool offset any finite value."""


@dataclass(frozen=True)
class ScaraState:
    """Configuration and pre-impact joint velocities. Defaults (not in the paper):
    θ1 = 0, θ2 = 90°, d3 = 0.2 m (Table 2.2), θ4 = 0; the peg moves straight down at the
    insertion speed ḋ3 = 0.05 m/s (the 50 mm/s of the paper's bench, chapter 4) with the
    other joints at rest."""

    theta1_rad: float = 0.0
    theta2_rad: float = math.pi / 2
    d3_m: float = D3_NOMINAL_M
    theta4_rad: float = 0.0
    theta1_dot_rad_s: float = 0.0
    theta2_dot_rad_s: float = 0.0
    d3_dot_m_s: float = 0.05
    theta4_dot_rad_s: float = 0.0

    def __post_init__(self):
        for f in fields(self):
            object.__setattr__(self, f.name, _v.finite(f.name, getattr(self, f.name)))

    @property
    def q(self) -> np.ndarray:
        return np.array([self.theta1_rad, self.theta2_rad, self.d3_m, self.theta4_rad])

    @property
    def qd(self) -> np.ndarray:
        return np.array([self.theta1_dot_rad_s, self.theta2_dot_rad_s, self.d3_dot_m_s,
                         self.theta4_dot_rad_s])


def _half_disk_moments(r):
    """For a half disk of radius r, mass 1, flat edge on the y axis, x >= 0:
    (∫x, ∫x², ∫y²) per unit mass."""
    return 4 * r / (3 * math.pi), r * r / 4, r * r / 4


def link12_pseudo_inertia(a, r, h, mA, mB, mC):
    """Pseudo-inertia (frame at the distal joint axis, x along the link) of a box of
    length a, width 2r, height h (mass mA, x ∈ [−a, 0]) with a semicylinder of radius r
    around the distal axis (mB, x ≥ 0) and one around the proximal axis (mC, x ≤ −a).
    Works with numbers and ``casadi.SX``."""
    k = 4 * r / (3 * math.pi)
    m = mA + mB + mC
    Sx = -mA * a / 2 + mB * k + mC * (-a - k)
    Sxx = mA * a * a / 3 + mB * r * r / 4 + mC * (a * a + 2 * a * k + r * r / 4)
    Syy = mA * (2 * r) ** 2 / 12 + (mB + mC) * r * r / 4
    Szz = m * h * h / 12
    J = ca.SX.zeros(4, 4) if isinstance(a, ca.SX) or isinstance(mA, ca.SX) else np.zeros((4, 4))
    J[0, 0], J[1, 1], J[2, 2], J[3, 3] = Sxx, Syy, Szz, m
    J[0, 3] = Sx
    J[3, 0] = Sx
    return J


def cylinder_pseudo_inertia(m, r, length):
    """Solid cylinder along z ∈ [−length, 0] of its frame (Fig 2.7)."""
    J = ca.SX.zeros(4, 4) if isinstance(m, ca.SX) or isinstance(r, ca.SX) else np.zeros((4, 4))
    J[0, 0] = m * r * r / 4
    J[1, 1] = m * r * r / 4
    J[2, 2] = m * length * length / 3
    J[2, 3] = -m * length / 2
    J[3, 2] = -m * length / 2
    J[3, 3] = m
    return J


def _symbolic(p) -> SymbolicManipulator:
    P = {name: p[i] for i, name in enumerate(PARAMETER_NAMES)}
    dh = [(0.0, P["a1_m"], P["d1_m"], 0.0), (math.pi, P["a2_m"], 0.0, 0.0),
          (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0)]
    J = [link12_pseudo_inertia(P["a1_m"], P["r1_m"], P["h1_m"], P["m11_kg"], P["m12_kg"], P["m13_kg"]),
         link12_pseudo_inertia(P["a2_m"], P["r2_m"], P["h2_m"], P["m21_kg"], P["m22_kg"], P["m23_kg"]),
         cylinder_pseudo_inertia(P["m3_kg"], P["r3_m"], P["a3_m"]),
         cylinder_pseudo_inertia(P["m3_kg"], P["r3_m"], P["a3_m"])]
    tool = ca.SX.eye(4)
    tool[2, 3] = P["ag_m"]
    motor = [P["I1_kgm2"], P["I2_kgm2"], P["I3_kg"], P["I4_kgm2"]]
    return SymbolicManipulator("RRPR", dh, J, motor, tool=tool)


def scara_manipulator(params: ScaraParameters | None = None) -> SerialManipulator:
    """The SCARA as a numeric :class:`SerialManipulator` (e.g. for Pinocchio)."""
    prm = params or ScaraParameters()
    vals = prm.vector()
    P = dict(zip(PARAMETER_NAMES, vals, strict=False))
    J = [link12_pseudo_inertia(P["a1_m"], P["r1_m"], P["h1_m"], P["m11_kg"], P["m12_kg"], P["m13_kg"]),
         link12_pseudo_inertia(P["a2_m"], P["r2_m"], P["h2_m"], P["m21_kg"], P["m22_kg"], P["m23_kg"]),
         cylinder_pseudo_inertia(P["m3_kg"], P["r3_m"], P["a3_m"]),
         cylinder_pseudo_inertia(P["m3_kg"], P["r3_m"], P["a3_m"])]
    inert = [LinkInertia.from_pseudo_inertia(Ji) for Ji in J]
    dh = [("R", 0.0, P["a1_m"], P["d1_m"], 0.0), ("R", math.pi, P["a2_m"], 0.0, 0.0),
          ("P", 0.0, 0.0, 0.0, 0.0), ("R", 0.0, 0.0, 0.0, 0.0)]
    motor = [P["I1_kgm2"], P["I2_kgm2"], P["I3_kg"], P["I4_kgm2"]]
    joints = tuple(DHJoint(k, al, a, d, th, inert[i], motor[i]) for i, (k, al, a, d, th) in enumerate(dh))
    tool = np.eye(4)
    tool[2, 3] = P["ag_m"]
    return SerialManipulator(joints, tuple(map(tuple, tool)))


_MODEL: ImpactModel | None = None


def scara_impact_model(*, singularity_tol: float = 1e-6) -> ImpactModel:
    """The SCARA impact model with every entry of :class:`ScaraParameters` as a symbolic
    parameter ``p`` (nominal values from Table 2.2). Built once and cached."""
    global _MODEL
    if _MODEL is None or _MODEL.singularity_tol != singularity_tol:
        p = ca.SX.sym("p", len(PARAMETER_NAMES))
        _MODEL = ImpactModel(_symbolic(p), params=p, param_values=ScaraParameters().vector(),
                             param_names=PARAMETER_NAMES, singularity_tol=singularity_tol,
                             singularity_hint="stretched or folded SCARA arm, theta2 = 0 or pi",
                             param_kinds=PARAMETER_KINDS)
    return _MODEL


@dataclass(frozen=True)
class ScaraImpact:
    """Convenience front end: one SCARA impact with named inputs (radians and SI).
    Defaults: chamfer α = 45° (the bench of chapter 4), contact location φ = 45° (not in
    the paper; a generic, non-symmetric point), e = 0.3, μ = μ' = 0.2, d_x = d_y = 0."""

    params: ScaraParameters = ScaraParameters()
    state: ScaraState = ScaraState()
    alpha_rad: float = math.radians(45.0)
    phi_rad: float = math.radians(45.0)
    e: float = 0.3
    mu: float = 0.2
    mu_prime: float | None = None
    dx_m: float = 0.0
    dy_m: float = 0.0
    allow_energy_gain: bool = False

    @classmethod
    def from_chamfer(cls, chamfer, **kw) -> ScaraImpact:
        """The impact on ``chamfer`` (a :class:`~pegvib_opt.geometry.Chamfer`): α is its
        angle from the part face, the angle Eq 2.9 takes (the contact normal makes α
        with the hole axis)."""
        from ..geometry import Chamfer

        if not isinstance(chamfer, Chamfer):
            raise ParameterError(f"chamfer must be a Chamfer (got {chamfer!r})")
        return cls(alpha_rad=chamfer.angle_from_face_rad, **kw)

    def evaluate(self) -> ImpactResult:
        """The impact (:meth:`ImpactModel.evaluate`; an energy gain is an error unless
        ``allow_energy_gain``)."""
        m = scara_impact_model()
        return m.evaluate(self.state.q, self.state.qd, alpha_rad=self.alpha_rad, phi_rad=self.phi_rad,
                          e=self.e, mu=self.mu, mu_prime=self.mu_prime, dx_m=self.dx_m, dy_m=self.dy_m,
                          params=self.params.vector(), allow_energy_gain=self.allow_energy_gain)
