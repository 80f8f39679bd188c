"""The MJCF scene of the MuJoCo bench (:mod:`.mujoco_engine`), built from
:class:`~.params.BenchParams` (SI, hole frame = MuJoCo world: origin at the hole
centre, z = 0 the nominal surface level there).

What the scene holds and why (every collision pair is one of MuJoCo's analytic
capsule–box tests, so a physics step costs microseconds):

* **Hole piece** (static, in the world body) as a union of convex boxes:
  ``n_sectors`` *lip boxes* whose top faces lie in the top surface
  z = s_x x + s_y y and whose inner edges are tangent to the mouth circle (the mouth
  is the regular polygon with apothem R + w; no box reaches inside it); ``n_sectors``
  *chamfer boxes* whose top faces lie in the planes tangent to the 45° cone along its
  generators, from the bore edge (apothem R) to the mouth (their union is the
  pyramid inscribed in the cone: at most R_m (1 − cos(π/n)) below it, 3 µm at 128);
  four *plate boxes* for the rest of the top surface. The chamfer boxes' bodies lie
  outward of their top faces, so nothing protrudes into the bore, which is open as
  in the quasi-static bench. The top surface's µm waviness is not represented.
* **Peg**: its bottom rim as a closed ring of ``n_rim_capsules`` capsules (radius
  ``rim_capsule_radius_m``) along the rim circle, bottoms on the face plane, the
  ring's outer extent at the peg radius at the polygon's vertices (the polygon's
  sagitta, r (1 − cos(π/n)), is 7 µm at 96). The rim is continuous here, not
  sampled at points; as in the quasi-static bench only the rim can touch (the face
  is a rigid disk over a plane or a cone). Initial angular error ``peg_tilt_rad``
  as a fixed rotation of the peg body.
* **Compliant mount** between a carriage and the peg: three slide and three hinge
  joints at the tip centre (small deflections: the joint coordinates are the tip
  deflection δ of Eq 4.1), coupled by six fixed tendons whose springs sum to the
  stiffness K = C_rel⁻¹ exactly (eigen-decomposition K = Σ λ_j v_j v_jᵀ, tendon j has
  coefficients v_j and stiffness λ_j), C_rel = C + e_z e_zᵀ/k_c (the mount in series
  with the piece's vertical spring, which is folded into the mount because the
  piece's spring only moves it vertically). Damping D = β K (tendon damping, implicit
  in MuJoCo's ``implicitfast`` integrator), β set for ``damping_ratio`` on the
  stiffest (axial) mode with the peg's mass.
* **Carriage** (the robot's z and, kinematically, the table's x-y: the peg is moved
  by −c(τ) instead of moving the piece by +c(τ); only the relative motion enters the
  contact and friction): three slide joints driven by stiff velocity servos.
* **Sensor**: MuJoCo ``force`` and ``torque`` sensors at a site at the tip centre on
  the peg (the wrench between peg and mount, referred to the tip centre).
* **Contact**: Coulomb friction μ on an elliptic cone (``impratio`` to limit the
  soft-constraint creep in stick), solref time constant 2 steps (MuJoCo's stiffest
  stable setting), solimp 0.99: the residual contact softness appears in the press
  test, which the engines table reports.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from .contact import relative_compliance
from .params import BenchParams

__all__ = ["MujocoOptions", "build_mjcf", "JOINTS"]

#: length of the peg body (m): only its mass distribution matters (the rim touches)
PEG_LENGTH_M = 40e-3
#: the mount's joints, in the order of the compliance matrix (fx, fy, fz, mx, my, mz)
JOINTS = ("dx", "dy", "dz", "rx", "ry", "rz")


@dataclass(frozen=True)
class MujocoOptions:
    """Numerical and modelling choices of the MuJoCo bench (SI).

    ``timestep_s`` 0.125 ms (rounded down so a sensor period is a whole number of
    steps): the step at which a static press settles to the quasi-static equilibrium
    (f_z within 0.1 % of the quasi-static bench without friction, for either peg
    mass); at 0.25 ms and above the face keeps rocking on MuJoCo's soft contacts in a
    limit cycle (measured: 0.5 ms gives 19–43 N instead of 42 N at 0.1 mm).
    ``peg_mass_kg`` 0.5 (peg and the moving half of the compliant device; the
    quasi-static bench has none); ``damping_ratio`` 1 on the axial mode;
    ``n_sectors`` 128 lip and chamfer boxes; ``n_rim_capsules`` 96,
    ``rim_capsule_radius_m`` 20 µm; ``impratio`` 10; ``solimp`` 0.999 and
    ``solref_steps`` 2 (the contact time constant in steps: MuJoCo's stiffest stable);
    ``block_steps`` 40: steps per MuJoCo call while the robot's z is still (while it
    moves: one step per call, so the force limit and the bore entry are checked at
    every step); ``settle_s`` 0.2 s of settling before a static reading; the joint
    ``*_armature`` 0 (armature is joint-space inertia: under the carriage's
    accelerations it throws the peg against the piece; kept only as an option)."""

    timestep_s: float = 1.25e-4
    peg_mass_kg: float = 0.5
    damping_ratio: float = 1.0
    n_sectors: int = 128
    n_rim_capsules: int = 96
    rim_capsule_radius_m: float = 2e-5
    impratio: float = 10.0
    block_steps: int = 40
    settle_s: float = 0.2
    solimp: float = 0.999
    solref_steps: float = 2.0
    slide_armature_kg: float = 0.0
    hinge_armature_kgm2: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "timestep_s", _v.in_range(
            "timestep_s", self.timestep_s, 0.0, 5e-3, lo_open=True, unit="s"))
        object.__setattr__(self, "peg_mass_kg", _v.in_range(
            "peg_mass_kg", self.peg_mass_kg, 1e-3, 100.0, unit="kg"))
        object.__setattr__(self, "damping_ratio", _v.in_range(
            "damping_ratio", self.damping_ratio, 0.05, 10.0))
        for name, lo in (("n_sectors", 16), ("n_rim_capsules", 16), ("block_steps", 1)):
            n = _v.positive_int(name, getattr(self, name))
            if n < lo:
                from ..errors import ParameterError
                raise ParameterError(f"{name} must be >= {lo} (got {n})")
        object.__setattr__(self, "rim_capsule_radius_m", _v.in_range(
            "rim_capsule_radius_m", self.rim_capsule_radius_m, 1e-6, 1e-3, unit="m"))
        object.__setattr__(self, "impratio", _v.in_range("impratio", self.impratio, 1.0, 1e3))
        object.__setattr__(self, "settle_s", _v.in_range("settle_s", self.settle_s, 0.0, 10.0,
                                                          unit="s"))


def _quat(rot: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a proper rotation matrix (columns: body axes)."""
    m = rot
    w = math.sqrt(max(0.0, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2.0
    x = math.copysign(math.sqrt(max(0.0, 1.0 + m[0, 0] - m[1, 1] - m[2, 2])) / 2.0, m[2, 1] - m[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1.0 - m[0, 0] + m[1, 1] - m[2, 2])) / 2.0, m[0, 2] - m[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1.0 - m[0, 0] - m[1, 1] + m[2, 2])) / 2.0, m[1, 0] - m[0, 1])
    q = np.array([w, x, y, z])
    return q / np.linalg.norm(q)


def _plane_box(origin: np.ndarray, along: np.ndarray, grad: np.ndarray, half_len: float,
               half_w: float, thick: float) -> str:
    """A box whose top face is the rectangle centred at ``origin`` (x, y) in the plane
    z = z0 + grad · (x, y) − z0 offset (``origin`` is (x, y, z) on that plane), with
    half-length ``half_len`` along the horizontal direction ``along`` and half-width
    ``half_w`` across it (both measured in the horizontal projection)."""
    a = np.array([along[0], along[1], grad @ along])       # along the plane, above `along`
    c2 = np.array([-along[1], along[0]])
    b = np.array([c2[0], c2[1], grad @ c2])
    n = np.cross(a, b)
    ea, eb = a / np.linalg.norm(a), b / np.linalg.norm(b)
    # the plane's two directions are not orthogonal when it slopes both ways: make the
    # box frame orthonormal (a, n x a, n); the footprint error is second order in slope
    en = n / np.linalg.norm(n)
    eb = np.cross(en, ea)
    ha, hb = half_len * np.linalg.norm(a), half_w * np.linalg.norm(b)
    centre = origin - 0.5 * thick * en
    q = _quat(np.column_stack([ea, eb, en]))
    return (f'<geom type="box" size="{ha:.9g} {hb:.9g} {0.5 * thick:.9g}" '
            f'pos="{centre[0]:.12g} {centre[1]:.12g} {centre[2]:.12g}" '
            f'quat="{q[0]:.15g} {q[1]:.15g} {q[2]:.15g} {q[3]:.15g}" class="piece"/>')


def _piece(p: BenchParams, o: MujocoOptions) -> list[str]:
    ph, sf = p.peg_hole, p.surface
    r_b, w = ph.hole_radius_m, ph.chamfer_width_m
    r_m = r_b + w
    tan_a = ph.chamfer_height_m / w
    g = np.array([sf.slope_x, sf.slope_y])
    n = o.n_sectors
    half_ang = math.pi / n
    sq = r_m + 0.3e-3    # plate boxes outside the square |x|, |y| <= sq
    out_r = sq * math.sqrt(2.0) + 0.5e-3  # lip boxes reach past the square's corners
    far = 120e-3
    thick = 6e-3
    geoms = []
    for k in range(n):
        th = 2 * math.pi * k / n
        u = np.array([math.cos(th), math.sin(th)])
        # lip box: inner edge tangent to the mouth circle, wide enough to overlap its
        # neighbours out to out_r
        s_c = 0.5 * (r_m + out_r)
        xy = s_c * u
        geoms.append(_plane_box(np.array([*xy, g @ xy]), u, g, 0.5 * (out_r - r_m),
                                1.05 * out_r * math.tan(half_ang), thick))
        # chamfer box: top face in the plane tangent to the cone along generator th,
        # z = g.(x, y) + tan_a (u.(x, y) - r_m), from s = r_b to s = r_m
        gc = g + tan_a * u
        s_c = 0.5 * (r_b + r_m)
        xy = s_c * u
        geoms.append(_plane_box(np.array([*xy, gc @ xy - tan_a * r_m]), u, gc,
                                0.5 * (r_m - r_b), 1.02 * r_m * math.tan(half_ang), thick))
    for cx, cy, hx, hy in ((0.5 * (sq + far), 0.0, 0.5 * (far - sq), far),
                           (-0.5 * (sq + far), 0.0, 0.5 * (far - sq), far),
                           (0.0, 0.5 * (sq + far), sq, 0.5 * (far - sq)),
                           (0.0, -0.5 * (sq + far), sq, 0.5 * (far - sq))):
        xy = np.array([cx, cy])
        geoms.append(_plane_box(np.array([cx, cy, g @ xy]), np.array([1.0, 0.0]), g, hx, hy,
                                thick))
    return geoms


def _peg(p: BenchParams, o: MujocoOptions) -> list[str]:
    r, rc, n = p.peg_hole.peg_radius_m, o.rim_capsule_radius_m, o.n_rim_capsules
    rv = r - rc  # capsule axes' polygon vertices: outer extent r at the vertices
    geoms = []
    for k in range(n):
        a0, a1 = 2 * math.pi * k / n, 2 * math.pi * (k + 1) / n
        geoms.append(f'<geom type="capsule" size="{rc:.9g}" fromto="{rv * math.cos(a0):.12g} '
                     f'{rv * math.sin(a0):.12g} {rc:.9g} {rv * math.cos(a1):.12g} '
                     f'{rv * math.sin(a1):.12g} {rc:.9g}" class="rim"/>')
    return geoms


def mount_tendons(p: BenchParams, beta_s: float) -> list[str]:
    """Six fixed tendons whose springs sum to K = C_rel⁻¹ (and dampers to β K)."""
    k = np.linalg.inv(relative_compliance(p))
    k = 0.5 * (k + k.T)
    lam, vec = np.linalg.eigh(k)
    out = []
    for j in range(6):
        coefs = "".join(f'<joint joint="{JOINTS[i]}" coef="{vec[i, j]:.15g}"/>'
                        for i in range(6))
        out.append(f'<fixed name="k{j}" stiffness="{lam[j]:.15g}" '
                   f'damping="{beta_s * lam[j]:.15g}">{coefs}</fixed>')
    return out


def peg_inertia(p: BenchParams, o: MujocoOptions) -> tuple[float, float, float]:
    """Mass (kg) and inertia about the centre of mass (kg m², about x = y, about z) of
    the peg modelled as a solid cylinder of the peg radius and ``PEG_LENGTH_M``."""
    m, r, length = o.peg_mass_kg, p.peg_hole.peg_radius_m, PEG_LENGTH_M
    return m, m * (3 * r * r + length * length) / 12, 0.5 * m * r * r


def damping_beta(p: BenchParams, o: MujocoOptions) -> float:
    """β (s) of D = β K giving ``damping_ratio`` on the axial mode k_zz/m."""
    k = np.linalg.inv(relative_compliance(p))
    omega = math.sqrt(float(k[2, 2]) / o.peg_mass_kg)
    return 2.0 * o.damping_ratio / omega


def build_mjcf(p: BenchParams, o: MujocoOptions, timestep_s: float) -> str:
    """The scene's MJCF text (see the module docstring)."""
    m, ixx, izz = peg_inertia(p, o)
    tx, ty = p.peg_tilt_rad
    ang = math.hypot(tx, ty)
    if ang > 0:
        s = math.sin(ang / 2) / ang
        q = (math.cos(ang / 2), tx * s, ty * s, 0.0)
    else:
        q = (1.0, 0.0, 0.0, 0.0)
    # the carriage: heavy, on stiff velocity servos (implicit in implicitfast)
    car_mass, kv = 1.0e3, 1.0e8
    tendons = "".join(mount_tendons(p, damping_beta(p, o)))
    joints = "".join(
        f'<joint name="{nm}" type="{"slide" if i < 3 else "hinge"}" '
        f'axis="{" ".join("1" if j == i % 3 else "0" for j in range(3))}" pos="0 0 0" '
        f'armature="{o.slide_armature_kg if i < 3 else o.hinge_armature_kgm2:.9g}"/>'
        for i, nm in enumerate(JOINTS))
    dt = timestep_s
    SOLIMP = f"{o.solimp:.9g}"
    return f"""<mujoco model="pegvib_opt bench">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{dt:.12g}" gravity="0 0 0" integrator="implicitfast" cone="elliptic"
          impratio="{o.impratio:.9g}"/>
  <default>
    <default class="piece"><geom contype="0" conaffinity="1" friction="{p.friction_coefficient:.9g} 0 0"
      solref="{o.solref_steps * dt:.9g} 1" solimp="{SOLIMP} {SOLIMP} 0.0001" margin="0"/></default>
    <default class="rim"><geom contype="1" conaffinity="0" friction="{p.friction_coefficient:.9g} 0 0"
      solref="{o.solref_steps * dt:.9g} 1" solimp="{SOLIMP} {SOLIMP} 0.0001" margin="0" mass="0"/></default>
  </default>
  <worldbody>
    {"".join(_piece(p, o))}
    <body name="carriage">
      <joint name="cx" type="slide" axis="1 0 0"/>
      <joint name="cy" type="slide" axis="0 1 0"/>
      <joint name="cz" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{car_mass:.9g}" diaginertia="1 1 1"/>
      <body name="mount">
        {joints}
        <inertial pos="0 0 0" mass="1e-4" diaginertia="1e-10 1e-10 1e-10"/>
        <body name="peg" quat="{q[0]:.15g} {q[1]:.15g} {q[2]:.15g} {q[3]:.15g}">
          <inertial pos="0 0 {0.5 * PEG_LENGTH_M:.9g}" mass="{m:.9g}" diaginertia="{ixx:.9g} {ixx:.9g} {izz:.9g}"/>
          {"".join(_peg(p, o))}
          <site name="tip" pos="0 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>{tendons}</tendon>
  <actuator>
    <velocity name="vx" joint="cx" kv="{kv:.9g}"/>
    <velocity name="vy" joint="cy" kv="{kv:.9g}"/>
    <velocity name="vz" joint="cz" kv="{kv:.9g}"/>
  </actuator>
  <sensor>
    <force name="force" site="tip"/>
    <torque name="torque" site="tip"/>
  </sensor>
</mujoco>"""
