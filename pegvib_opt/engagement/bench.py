"""A simulated engagement bench (paper ch. 4, Figs 4.1–4.3): what the controller of
:mod:`pegvib_opt.strategy` runs against instead of the Adept One + x-y table.

What is modelled (quasi-static, SI units inside)
-----------------------------------------------
* **Hole piece** on the x-y table: the Table 3.1 chamfered hole (``PegHole``) in a
  top surface that is not level, z_s(x, y) = s_x x + s_y y + a_w sin(2πx/λ + φ_x)
  sin(2πy/λ + φ_y) in the hole frame (origin at the hole centre, z = 0 the nominal
  surface level there). See :class:`Surface` for the defaults and why.
* **Peg** on a compliant mount: deflection δ = C f (Eq 4.1) with a 6×6 symmetric
  positive semidefinite compliance C at the peg tip (forces N, moments N·m about
  the centre of the peg's bottom face; deflections m and rad).
  :func:`mount_compliance` builds C from a remote-centre-style device whose
  compliance centre sits ``center_height_m`` above the tip, so a lateral friction
  force both shifts and tilts the tip (the paper's Problem 2, Fig 4.3).
* **Contact**: the peg's bottom face (a disk of radius r, tilted by the initial
  angular error plus the mount's rotation) is sampled at rim and interior points.
  Points over the chamfer mouth (closer than R + w to the hole centre) have no
  support; elsewhere the interference with the top surface is computed and the
  deepest point carries a single-point contact force through a contact spring
  ``contact_stiffness_n_m`` in series with the mount. Coulomb friction μ f_z acts
  along the table's velocity (regularised below ``friction_smoothing_m_s``);
  friction vanishes when the table stands still (static friction not modelled).
  Validity: a single contact point is right while the mount's load-induced tilt,
  ≈ c44 r f_z, stays below the relative angle of face and surface (about 0.4° with
  the defaults, i.e. f_z ≲ 300 N). Beyond that a real peg would settle flat on the
  surface (distributed contact); here the contact point flips between rim points
  and forces are only indicative (it happens only in the no-move-up ablation,
  whose forces run away anyway).
* **Table**: executes the sweep path c(τ) (a :class:`~pegvib_opt.path.LissajousPath`)
  on its own clock τ, which advances only while it moves. The peg's position error
  ``p`` is measured from the sweep centre, so the tip's offset from the hole centre
  is e(τ) = p − c(τ) + (δx, δy). A stop command takes effect ``stop_delay_s``
  (t_d = 0.19 s) after it is issued; a start command is immediate; resuming
  continues the path from where it stopped.
* **Robot z**: position controlled, moves at ``z_speed_m_s`` (the 50 mm/s insertion
  speed) to each commanded height; heights are world z of the undeflected tip.
* **Sensor**: the six-axis wrench on the peg (referred to the tip centre), sampled
  at ``sample_rate_hz`` with independent Gaussian noise ``force_noise_n`` and
  ``moment_noise_nm``; each sample is the instantaneous value at the sample time.
* **Shutdown**: the robot stops the trial (a failure) once the magnitude of the true
  contact force has stayed above ``shutdown_force_n`` for ``shutdown_hold_s``.

Engagement rule (how the bench decides)
---------------------------------------
When the controller commits to the final insertion (flowchart Step 10), the
trial is a success if and only if the peg's bottom face lies entirely inside the
chamfer mouth, i.e. |e| + r ≤ R + w, equivalently |e| ≤ w + cR (= 2.25 mm for
Table 3.1; the T1 circle of paper 3.6), with e the tip offset including the
mount's deflection at that instant. Inside that circle the chamfer guides the
peg in (paper 4.4: "the insertion ... can be successfully performed once the peg
is in contact with the chamfer because of the use of a compliant device");
chamfer reaction forces are therefore not modelled. Committing anywhere else is
a *false insertion* (the failure Problem 1 produces).

The controller sees only :class:`Observation` objects (time, the noisy wrench,
its own robot height and move-done flag, and whether the table is moving); the
bench's ground truth (offset, deflection, true force) is only in the
:class:`TrialResult` for analysis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..geometry import PegHole
from ..path import LissajousPath
from ..units import MM as _MM

__all__ = [
    "Surface",
    "mount_compliance",
    "check_compliance",
    "BenchParams",
    "Observation",
    "Command",
    "Controller",
    "TrialResult",
    "SimulatedBench",
    "ContactForceRecord",
    "DEFAULT_COMPLIANCE",
    "DEFAULT_CONTACT_STIFFNESS_N_M",
    "PAPER_VERTICAL_STIFFNESS_N_M",
    "calibrate_slope",
]


#: "moving the peg down 0.1 mm will produce around 42 Newtons" (paper 4.4).
PAPER_VERTICAL_STIFFNESS_N_M = 42.0 / 0.1e-3


# --------------------------------------------------------------------------- surface
@dataclass(frozen=True)
class Surface:
    """The hole piece's top surface in the hole frame (m).

    z_s = slope_x·x + slope_y·y + a_w·sin(2πx/λ + φ_x)·sin(2πy/λ + φ_y).

    Defaults and why:
    * ``slope_y`` = 0.00758 (0.43°), ``slope_x`` = 0: the tilt is the input
      calibration the issue asks for. It was chosen (``calibrate_slope`` in the
      engagement workflow reproduces it) so that the noise-free 25 Hz peak-to-valley
      f_z of the paper's contact-force experiment (A = B = 4 mm, ω = 4 rad/s, 0.2 mm
      deep, 10 s) is 42 N. It runs along y because the paper finds the largest f_z
      swing together with the largest f_y swing ("the peg is moving more in the y
      direction", 4.6). The A = 8 mm and ω results are then predictions.
    * waviness amplitude 3 µm, wavelength 25 mm (about one peg diameter): the
      flatness of a milled plate, small next to the tilt.
    """

    slope_x: float = 0.0
    slope_y: float = 0.00758
    waviness_amplitude_m: float = 3e-6
    waviness_wavelength_m: float = 25e-3
    waviness_phase_x_rad: float = 0.3
    waviness_phase_y_rad: float = 1.1

    def __post_init__(self) -> None:
        for name in ("slope_x", "slope_y"):
            object.__setattr__(self, name, _v.in_range(name, getattr(self, name), -0.2, 0.2))
        object.__setattr__(self, "waviness_amplitude_m",
                           _v.in_range("waviness_amplitude_m", self.waviness_amplitude_m, 0.0,
                                       1e-3, unit="m"))
        object.__setattr__(self, "waviness_wavelength_m",
                           _v.positive("waviness_wavelength_m", self.waviness_wavelength_m))
        for name in ("waviness_phase_x_rad", "waviness_phase_y_rad"):
            object.__setattr__(self, name, _v.finite(name, getattr(self, name)))

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Surface height (m) at hole-frame points (m)."""
        z = self.slope_x * x + self.slope_y * y
        if self.waviness_amplitude_m > 0.0:
            kw = 2.0 * math.pi / self.waviness_wavelength_m
            z = z + self.waviness_amplitude_m * np.sin(kw * x + self.waviness_phase_x_rad) \
                * np.sin(kw * y + self.waviness_phase_y_rad)
        return z

    def with_slope(self, slope_x: float, slope_y: float) -> Surface:
        return Surface(slope_x, slope_y, self.waviness_amplitude_m, self.waviness_wavelength_m,
                       self.waviness_phase_x_rad, self.waviness_phase_y_rad)


# ------------------------------------------------------------------------ compliance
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


# ----------------------------------------------------------------------------- params
@dataclass(frozen=True, eq=False)
class BenchParams:
    """Everything the bench needs (SI). Defaults are the paper's where it gives them
    (Table 3.1, t_d = 0.19 s, 25 Hz, 280 N / ~5 s, 50 mm/s) and otherwise stated:

    ``friction_coefficient`` 0.2 (the paper's μ of chapter 2); ``peg_tilt_rad``
    (0, 1.75e-3): a 0.1° initial angular error of the peg about y;
    ``force_noise_n`` 1 N and ``moment_noise_nm`` 0.02 N·m per sample (a strain-gauge
    wrist sensor of the period with robot vibration; the controller's zero-force
    threshold of 5 N is 5σ); ``dt_max_s`` 2 ms physics step (the table moves at most
    0.05 mm per step).
    """

    peg_hole: PegHole = field(default_factory=PegHole)
    surface: Surface = field(default_factory=Surface)
    compliance: np.ndarray = field(default_factory=lambda: DEFAULT_COMPLIANCE)
    contact_stiffness_n_m: float = DEFAULT_CONTACT_STIFFNESS_N_M
    friction_coefficient: float = 0.2
    peg_tilt_rad: tuple[float, float] = (0.0, 1.75e-3)
    stop_delay_s: float = 0.19
    sample_rate_hz: float = 25.0
    force_noise_n: float = 1.0
    moment_noise_nm: float = 0.02
    shutdown_force_n: float = 280.0
    shutdown_hold_s: float = 5.0
    z_speed_m_s: float = 0.05
    dt_max_s: float = 2e-3
    friction_smoothing_m_s: float = 1e-3
    n_rim_points: int = 64

    def __post_init__(self) -> None:
        if not isinstance(self.peg_hole, PegHole):
            raise ParameterError("peg_hole must be a PegHole")
        if not isinstance(self.surface, Surface):
            raise ParameterError("surface must be a Surface")
        object.__setattr__(self, "compliance", check_compliance("compliance", self.compliance))
        object.__setattr__(self, "contact_stiffness_n_m",
                           _v.positive("contact_stiffness_n_m", self.contact_stiffness_n_m))
        object.__setattr__(self, "friction_coefficient",
                           _v.in_range("friction_coefficient", self.friction_coefficient, 0.0, 2.0))
        tilt = tuple(_v.in_range("peg_tilt_rad", x, -0.1, 0.1, unit="rad")
                     for x in self.peg_tilt_rad)
        if len(tilt) != 2:
            raise ParameterError("peg_tilt_rad must be (about x, about y)")
        object.__setattr__(self, "peg_tilt_rad", tilt)
        object.__setattr__(self, "stop_delay_s", _v.nonnegative("stop_delay_s", self.stop_delay_s))
        object.__setattr__(self, "sample_rate_hz", _v.positive("sample_rate_hz", self.sample_rate_hz))
        for name in ("force_noise_n", "moment_noise_nm"):
            object.__setattr__(self, name, _v.nonnegative(name, getattr(self, name)))
        for name in ("shutdown_force_n", "shutdown_hold_s", "z_speed_m_s",
                     "friction_smoothing_m_s"):
            object.__setattr__(self, name, _v.positive(name, getattr(self, name)))
        object.__setattr__(self, "dt_max_s",
                           _v.in_range("dt_max_s", self.dt_max_s, 0.0, 0.02, lo_open=True,
                                       unit="s"))
        n = _v.positive_int("n_rim_points", self.n_rim_points)
        if n < 16:
            raise ParameterError(f"n_rim_points must be >= 16 (got {n})")

    @property
    def sample_period_s(self) -> float:
        return 1.0 / self.sample_rate_hz

    @property
    def rim_stiffness_n_m(self) -> float:
        """Force per depth at a rim contact: 1/(1/k_c + c33 + r² c44) (≈ 42 N per 0.1 mm)."""
        r = self.peg_hole.peg_radius_m
        return 1.0 / (1.0 / self.contact_stiffness_n_m + _rim_compliance(self.compliance, r))

    @property
    def capture_radius_m(self) -> float:
        """w + cR: the largest tip offset with the bottom face inside the chamfer mouth."""
        return self.peg_hole.chamfer_width_m + self.peg_hole.clearance_m

    def replace(self, **changes) -> BenchParams:
        kw = {f: getattr(self, f) for f in self.__dataclass_fields__}
        kw.update(changes)
        return BenchParams(**kw)


# ----------------------------------------------------------------- controller protocol
@dataclass(frozen=True)
class Observation:
    """What the controller sees at each sensor sample.

    ``wrench`` (fx, fy, fz, mx, my, mz) in N and N·m on the peg (noisy);
    ``z_m`` the robot's commanded tip height; ``z_done`` whether the last z move is
    complete; ``table_moving`` the table controller's status.
    """

    t_s: float
    wrench: np.ndarray
    z_m: float
    z_done: bool
    table_moving: bool


@dataclass(frozen=True)
class Command:
    """Controller output for one sample (all optional). ``z_target_m`` a new robot
    height; ``table`` "start" or "stop"; ``insert`` commit to Step 10; ``note`` a
    label recorded in the event log (e.g. "step 4: move up")."""

    z_target_m: float | None = None
    table: str | None = None
    insert: bool = False
    note: str = ""


class Controller(Protocol):
    def on_sample(self, obs: Observation) -> Command | None: ...


# ------------------------------------------------------------------------------ result
@dataclass(frozen=True, eq=False)
class TrialResult:
    """One simulated trial. Times in s, forces N, lengths m.

    ``outcome``: "engaged", "false_insert" (committed outside the mouth),
    "shutdown" (> shutdown force for the hold time) or "timeout".
    ``search_time_s``: table clock at the last stop command (the table's moving time
    up to the detection that ended the search, paper's "search time");
    ``table_time_s``: total table moving time including stop delays;
    ``engagement_time_s``: bench time from the first sample to Step 10.
    Ground-truth diagnosis of every zero-force stop: ``n_lost_contact_outside`` the
    peg was *not* inside the mouth when the controller saw zero force (Problem 1);
    ``n_overshoots`` it was inside but the table carried it out during the stop
    delay t_d. ``n_false_detections`` counts the controller's own Step-9 rejections.
    ``samples``: (t, fx, fy, fz, mx, my, mz) sensor samples as an (n, 7) array;
    ``trace``: ground truth per physics step, columns ``TRACE_COLUMNS``.
    """

    outcome: str
    offset_m: tuple[float, float]
    search_time_s: float
    table_time_s: float
    engagement_time_s: float
    n_search_movements: int
    n_false_detections: int
    n_lost_contact_outside: int
    n_overshoots: int
    first_contact_fz_n: float
    peak_force_n: float
    peak_sensor_fz_n: float
    max_lateral_deflection_m: float
    max_tilt_rad: float
    final_offset_m: float
    samples: np.ndarray = field(repr=False)
    trace: np.ndarray = field(repr=False)
    events: tuple[tuple[float, str], ...] = field(repr=False, default=())

    TRACE_COLUMNS = ("t_s", "tau_s", "ex_m", "ey_m", "z_m", "fx_n", "fy_n", "fz_n",
                     "mx_nm", "my_nm", "mz_nm", "tilt_rad")

    @property
    def success(self) -> bool:
        return self.outcome == "engaged"

    def summary(self) -> dict:
        return {
            "outcome": self.outcome, "success": self.success,
            "offset_x_mm": self.offset_m[0] / _MM, "offset_y_mm": self.offset_m[1] / _MM,
            "search_time_s": self.search_time_s, "table_time_s": self.table_time_s,
            "engagement_time_s": self.engagement_time_s,
            "n_search_movements": self.n_search_movements,
            "n_false_detections": self.n_false_detections,
            "n_lost_contact_outside": self.n_lost_contact_outside,
            "n_overshoots": self.n_overshoots,
            "first_contact_fz_n": self.first_contact_fz_n,
            "peak_force_n": self.peak_force_n, "peak_sensor_fz_n": self.peak_sensor_fz_n,
            "max_lateral_deflection_mm": self.max_lateral_deflection_m / _MM,
            "max_tilt_deg": math.degrees(self.max_tilt_rad),
            "final_offset_mm": self.final_offset_m / _MM,
        }


@dataclass(frozen=True, eq=False)
class ContactForceRecord:
    """Open-loop contact-force experiment (Figs 4.13–4.18): sensor samples
    (t, fx, fy, fz, mx, my, mz), the noise-free f_z at the same sample times, and
    peak-to-valley values (N)."""

    samples: np.ndarray = field(repr=False)
    true_fz_n: np.ndarray = field(repr=False)
    ptv_fz_n: float
    ptv_true_fz_n: float
    ptv_fx_n: float
    ptv_fy_n: float
    lost_contact: bool


# ------------------------------------------------------------------------------- bench
class SimulatedBench:
    """The bench: geometry, contact mechanics, table, robot z, sensor, shutdown."""

    def __init__(self, params: BenchParams | None = None) -> None:
        self.p = params or BenchParams()
        r = self.p.peg_hole.peg_radius_m
        n = self.p.n_rim_points
        pts = []
        for frac, m in ((1.0, n), (0.75, n // 2), (0.45, n // 4)):
            ang = 2 * math.pi * (np.arange(m) + (0.5 if frac < 1 else 0.0)) / m
            pts.append(np.column_stack([frac * r * np.cos(ang), frac * r * np.sin(ang)]))
        pts.append(np.zeros((1, 2)))
        self._q = np.vstack(pts)  # (N, 2) bottom-face points, tip frame
        self._mouth_r2 = (self.p.peg_hole.hole_radius_m + self.p.peg_hole.chamfer_width_m) ** 2
        self._c = np.asarray(self.p.compliance)
        self._tilt0 = np.asarray(self.p.peg_tilt_rad)

    # ---------------------------------------------------------------- contact physics
    def _contact(self, e_xy: np.ndarray, z: np.ndarray, v_table: np.ndarray,
                 defl0: np.ndarray | None = None, iterations: int = 3):
        """Quasi-static contact for a batch of instants.

        ``e_xy`` (n, 2) undeflected tip offset from the hole centre; ``z`` (n,) robot
        height; ``v_table`` (n, 2) table velocity. Returns the wrench (n, 6) on the
        peg and the deflection (n, 6).
        """
        p = self.p
        n = len(z)
        q = self._q
        c = self._c
        defl = np.zeros((n, 6)) if defl0 is None else np.broadcast_to(defl0, (n, 6)).copy()
        vn = np.sqrt(np.sum(v_table**2, axis=1) + p.friction_smoothing_m_s**2)
        u = v_table / vn[:, None]
        mu = p.friction_coefficient
        fz = np.zeros(n)
        g = np.zeros((n, 6))
        for _ in range(iterations):
            ex = e_xy[:, 0:1] + defl[:, 0:1] + q[None, :, 0]
            ey = e_xy[:, 1:2] + defl[:, 1:2] + q[None, :, 1]
            zs = p.surface.height(ex, ey)
            thx = self._tilt0[0] + defl[:, 3:4]
            thy = self._tilt0[1] + defl[:, 4:5]
            zb = (z[:, None] + defl[:, 2:3]) + thx * q[None, :, 1] - thy * q[None, :, 0]
            interf = zs - zb
            interf[ex * ex + ey * ey < self._mouth_r2] = -np.inf
            j = np.argmax(interf, axis=1)
            ival = interf[np.arange(n), j]
            qx = q[j, 0]
            qy = q[j, 1]
            g = np.column_stack([mu * u[:, 0], mu * u[:, 1], np.ones(n), qy, -qx,
                                 mu * (qx * u[:, 1] - qy * u[:, 0])])
            cg = g @ c  # C symmetric: (C g)^T = g^T C
            a = cg[:, 2] + qy * cg[:, 3] - qx * cg[:, 4]  # vertical compliance at contact
            # ival already contains the deflection of the previous iterate (fz a);
            # solve the fixed-contact linear problem exactly
            rigid = np.where(np.isfinite(ival), ival + fz * a, -np.inf)
            fz = np.maximum(rigid, 0.0) / (1.0 / p.contact_stiffness_n_m + a)
            defl = fz[:, None] * cg
        return fz[:, None] * g, defl

    def _tilt_of(self, defl: np.ndarray) -> np.ndarray:
        return np.hypot(self._tilt0[0] + defl[:, 3], self._tilt0[1] + defl[:, 4])

    def contact_height(self, offset_m: tuple[float, float]) -> float:
        """Ground truth for the experimenter: robot height at which the undeflected
        peg first touches the surface at hole-frame offset ``offset_m``."""
        e = np.asarray(offset_m, float)
        q = self._q
        ex, ey = e[0] + q[:, 0], e[1] + q[:, 1]
        zs = self.p.surface.height(ex, ey)
        rel = self._tilt0[0] * q[:, 1] - self._tilt0[1] * q[:, 0]
        ok = ex * ex + ey * ey >= self._mouth_r2
        if not np.any(ok):
            return -math.inf
        return float(np.max((zs - rel)[ok]))

    # -------------------------------------------------------------- open-loop sweep
    def contact_force_sweep(
        self, path: LissajousPath, *, depth_m: float = 0.2e-3, duration_s: float = 10.0,
        offset_m: tuple[float, float] | None = None, rng: np.random.Generator | None = None,
    ) -> ContactForceRecord:
        """The contact-force experiment of paper 4.6: the peg is lowered ``depth_m``
        below first contact at ``offset_m`` (default: (−(A + R + w + r + 3 mm), 0), so
        that the whole bottom face stays on the flat part of the surface, clear of the
        chamfer mouth, for the whole sweep) and the table runs
        ``path`` for ``duration_s`` while the sensor records at its sample rate."""
        depth = _v.in_range("depth_m", depth_m, 0.0, 2e-3, lo_open=True, unit="m")
        dur = _v.positive("duration_s", duration_s)
        if offset_m is None:
            ph = self.p.peg_hole
            offset_m = (-(path.a_m + ph.hole_radius_m + ph.chamfer_width_m
                          + ph.peg_radius_m + 3e-3), 0.0)
        off = np.asarray([_v.finite("offset_m", x) for x in offset_m])
        rng = rng if rng is not None else np.random.default_rng(0)
        p = self.p
        ts = np.arange(0.0, dur + 1e-12, p.sample_period_s)
        c0 = np.column_stack(path.position(0.0 * ts[:1]))[0]
        z0 = self.contact_height(tuple(off - c0)) - depth
        cx, cy = path.position(ts)
        vx, vy = path.velocity(ts)
        e = off[None, :] - np.column_stack([cx, cy])
        # per-sample quasi-static solve, warm-started sequentially in chunks
        wrench = np.empty((len(ts), 6))
        defl = None
        for s in range(0, len(ts), 256):
            sl = slice(s, s + 256)
            w, d = self._contact(e[sl], np.full(len(ts[sl]), z0), np.column_stack([vx, vy])[sl],
                                 defl0=defl, iterations=4)
            # a second pass with each sample's own deflection as a start
            w, d = self._contact(e[sl], np.full(len(ts[sl]), z0), np.column_stack([vx, vy])[sl],
                                 defl0=d, iterations=2)
            wrench[sl] = w
            defl = d[-1]
        noise = self._noise(rng, len(ts))
        samples = np.column_stack([ts, wrench + noise])
        fz = samples[:, 3]
        return ContactForceRecord(
            samples=samples, true_fz_n=wrench[:, 2],
            ptv_fz_n=float(fz.max() - fz.min()),
            ptv_true_fz_n=float(wrench[:, 2].max() - wrench[:, 2].min()),
            ptv_fx_n=float(np.ptp(samples[:, 1])), ptv_fy_n=float(np.ptp(samples[:, 2])),
            lost_contact=bool(np.any(wrench[:, 2] <= 0.0)),
        )

    def _noise(self, rng: np.random.Generator, n: int) -> np.ndarray:
        sig = np.array([self.p.force_noise_n] * 3 + [self.p.moment_noise_nm] * 3)
        return rng.standard_normal((n, 6)) * sig

    # ------------------------------------------------------------------ closed loop
    def run_trial(
        self,
        controller: Controller,
        path: LissajousPath,
        offset_m: tuple[float, float],
        *,
        rng: np.random.Generator | None = None,
        start_height_m: float = 0.5e-3,
        t_max_s: float = 60.0,
        keep_trace: bool = True,
    ) -> TrialResult:
        """Run ``controller`` against the bench until it commits (Step 10), the robot
        shuts down, or the table clock passes ``t_max_s`` (timeout).

        ``offset_m`` is the position error p of the peg from the sweep centre
        (hole frame, m); ``start_height_m`` the robot's initial tip height above the
        nominal surface.
        """
        p = self.p
        off = np.asarray([_v.finite("offset_m", x) for x in offset_m], float)
        if off.shape != (2,):
            raise ParameterError("offset_m must be (x, y)")
        t_max = _v.positive("t_max_s", t_max_s)
        z = _v.finite("start_height_m", start_height_m)
        rng = rng if rng is not None else np.random.default_rng(0)
        ts_period = p.sample_period_s
        nsub = max(1, int(math.ceil(ts_period / p.dt_max_s - 1e-9)))
        dt = ts_period / nsub
        t = 0.0
        tau = 0.0
        moving = False
        stop_at = math.inf
        z_target = z
        over_s = 0.0
        defl_last = np.zeros(6)
        samples, traces, events = [], [], []
        n_moves = 0
        n_false = 0
        search_time = 0.0
        first_fz = math.nan
        peak_sensor = 0.0
        outcome = None
        insert_pending = False
        n_outside = 0
        n_over = 0
        inside_at_stop = None
        k = np.arange(1, nsub + 1)
        bench_t_max = t_max + 200.0 * ts_period + 30.0
        while outcome is None:
            # ---- advance physics over one sample period (nsub steps)
            tt = t + k * dt
            if moving:
                mv = tt <= stop_at + 1e-12
                taus = tau + np.cumsum(mv) * dt
                if not mv[-1]:
                    moving = False
                    stop_at = math.inf
                tau = float(taus[-1])
                vel_on = mv
            else:
                taus = np.full(nsub, tau)
                vel_on = np.zeros(nsub, bool)
            step = p.z_speed_m_s * dt * k
            if z_target >= z:
                zs = np.minimum(z + step, z_target)
            else:
                zs = np.maximum(z - step, z_target)
            z = float(zs[-1])
            cx, cy = path.position(taus)
            vx, vy = path.velocity(taus)
            v = np.column_stack([vx, vy]) * vel_on[:, None]
            e = off[None, :] - np.column_stack([cx, cy])
            wrench, defl = self._contact(e, zs, v, defl0=defl_last)
            defl_last = defl[-1]
            fmag = np.sqrt(np.sum(wrench[:, :3] ** 2, axis=1))
            for fm in fmag:  # contiguous time above the shutdown force
                over_s = over_s + dt if fm > p.shutdown_force_n else 0.0
                if over_s >= p.shutdown_hold_s:
                    break
            t = float(tt[-1])
            if keep_trace:
                traces.append(np.column_stack([tt, taus, e + defl[:, :2], zs, wrench,
                                               self._tilt_of(defl)]))
            else:
                traces.append(np.column_stack([fmag, np.hypot(defl[:, 0], defl[:, 1]),
                                               self._tilt_of(defl)]))
            if inside_at_stop is not None and not moving:
                eoff = e[-1] + defl_last[:2]
                if inside_at_stop and math.hypot(eoff[0], eoff[1]) > p.capture_radius_m:
                    n_over += 1
                inside_at_stop = None
            if over_s >= p.shutdown_hold_s:
                outcome = "shutdown"
                events.append((t, "robot shutdown: force above limit for the hold time"))
                break
            if tau >= t_max or t >= bench_t_max:
                outcome = "timeout"
                events.append((t, "timeout"))
                break
            if insert_pending and not moving:
                eoff = e[-1] + defl_last[:2]
                dist = float(np.hypot(eoff[0], eoff[1]))
                outcome = "engaged" if dist <= p.capture_radius_m else "false_insert"
                events.append((t, f"step 10: insert ({outcome}, |e| = {dist / _MM:.3f} mm)"))
                break
            # ---- sensor sample and controller
            meas = wrench[-1] + self._noise(rng, 1)[0]
            samples.append(np.concatenate([[t], meas]))
            peak_sensor = max(peak_sensor, float(meas[2]))
            obs = Observation(t, meas.copy(), z_target, abs(z - z_target) < 1e-12, moving)
            cmd = controller.on_sample(obs)
            if cmd is None:
                continue
            if cmd.note:
                events.append((t, cmd.note))
                if "first contact" in cmd.note and math.isnan(first_fz):
                    first_fz = float(meas[2])
                if "false detection" in cmd.note:
                    n_false += 1
            if cmd.z_target_m is not None:
                z_target = _v.finite("z_target_m", cmd.z_target_m)
            if cmd.table == "start" and not moving:
                moving = True
                stop_at = math.inf
                n_moves += 1
            elif cmd.table == "stop" and moving and not math.isfinite(stop_at):
                stop_at = t + p.stop_delay_s
                search_time = tau
                eoff = e[-1] + defl_last[:2]
                inside_at_stop = math.hypot(eoff[0], eoff[1]) <= p.capture_radius_m
                if not inside_at_stop:
                    n_outside += 1
            if cmd.insert:
                insert_pending = True
        tr = np.vstack(traces) if traces else np.zeros((0, 12))
        if keep_trace:
            fmag = np.sqrt(np.sum(tr[:, 5:8] ** 2, axis=1))
            defl_lat = np.hypot(*_defl_xy(tr, off, path))
            tilt = tr[:, 11]
        else:
            fmag, defl_lat, tilt = tr[:, 0], tr[:, 1], tr[:, 2]
        final = math.nan
        if outcome in ("engaged", "false_insert"):
            final = float(np.hypot(*(e[-1] + defl_last[:2])))
        if n_moves == 0:
            search_time = 0.0
        return TrialResult(
            outcome=outcome, offset_m=(float(off[0]), float(off[1])),
            search_time_s=float(search_time), table_time_s=float(tau),
            engagement_time_s=float(t) if outcome in ("engaged", "false_insert") else math.nan,
            n_search_movements=n_moves, n_false_detections=n_false,
            n_lost_contact_outside=n_outside, n_overshoots=n_over,
            first_contact_fz_n=first_fz,
            peak_force_n=float(fmag.max()) if len(fmag) else 0.0,
            peak_sensor_fz_n=peak_sensor,
            max_lateral_deflection_m=float(defl_lat.max()) if len(defl_lat) else 0.0,
            max_tilt_rad=float(tilt.max()) if len(tilt) else 0.0,
            final_offset_m=final,
            samples=np.vstack(samples) if samples else np.zeros((0, 7)),
            trace=tr if keep_trace else np.zeros((0, 12)),
            events=tuple(events),
        )

    # ------------------------------------------------------------- identification
    def compliance_record(
        self, n: int, rng: np.random.Generator, *, force_rms_n: float = 20.0,
        moment_rms_nm: float = 1.0, deflection_noise_m: float = 2e-6,
        rotation_noise_rad: float = 2e-5,
    ) -> tuple[np.ndarray, np.ndarray]:
        """A calibration record: ``n`` random static wrenches applied to the peg tip
        (the tip clamped in a fixture through a loading rig) and the measured tip
        deflections δ = C f + noise. Returns (W, D), each (n, 6), SI."""
        n = _v.positive_int("n", n)
        fr = _v.positive("force_rms_n", force_rms_n)
        mr = _v.positive("moment_rms_nm", moment_rms_nm)
        dn = _v.nonnegative("deflection_noise_m", deflection_noise_m)
        rn = _v.nonnegative("rotation_noise_rad", rotation_noise_rad)
        w = rng.standard_normal((n, 6)) * np.array([fr] * 3 + [mr] * 3)
        d = w @ self._c + rng.standard_normal((n, 6)) * np.array([dn] * 3 + [rn] * 3)
        return w, d


def _defl_xy(tr: np.ndarray, off: np.ndarray, path: LissajousPath):
    cx, cy = path.position(tr[:, 1])
    return tr[:, 2] - (off[0] - cx), tr[:, 3] - (off[1] - cy)


def calibrate_slope(
    params: BenchParams,
    path: LissajousPath,
    *,
    target_ptv_n: float = 42.0,
    depth_m: float = 0.2e-3,
    duration_s: float = 10.0,
    direction_rad: float = math.pi / 2,
) -> float:
    """The surface slope (along ``direction_rad``, default +y) at which the noise-free
    peak-to-valley f_z of :meth:`SimulatedBench.contact_force_sweep` equals
    ``target_ptv_n``: the input calibration of the unlevel hole piece."""
    from scipy.optimize import brentq

    target = _v.positive("target_ptv_n", target_ptv_n)

    def ptv(slope: float) -> float:
        surf = params.surface.with_slope(slope * math.cos(direction_rad),
                                         slope * math.sin(direction_rad))
        bench = SimulatedBench(params.replace(surface=surf, force_noise_n=0.0,
                                              moment_noise_nm=0.0))
        rec = bench.contact_force_sweep(path, depth_m=depth_m, duration_s=duration_s)
        return rec.ptv_true_fz_n - target

    lo, hi = 0.0, 0.02
    if ptv(lo) > 0:
        raise ParameterError(f"target_ptv_n = {target:g} N is below the level-surface "
                             f"peak-to-valley {ptv(lo) + target:.3g} N")
    while ptv(hi) < 0:
        hi *= 2
        if hi > 0.2:
            raise ParameterError(f"target_ptv_n = {target:g} N needs a slope above 0.2")
    return float(brentq(ptv, lo, hi, xtol=1e-7))
