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
* **Contact** (:mod:`.contact`): the peg's bottom face (a disk of radius r, tilted
  by the initial angular error plus the mount's rotation), sampled at rim and
  interior points, against the piece's surfaces: the top surface, the 45° chamfer
  cone (width w, height from ``PegHole``) and the open bore. Each instant is a
  small linear complementarity problem (rigid unilateral contacts with a tiny local
  compliance, the mount in series with the piece's vertical spring
  ``contact_stiffness_n_m``), solved exactly by an active-set method; the normal is
  that of the surface touched, so on the chamfer the force pushes the peg towards
  the hole axis. Coulomb friction μ per contact acts along the table's velocity
  projected on that surface (regularised below ``friction_smoothing_m_s``);
  friction vanishes when the table stands still (static friction not modelled).
  Several contact points carry load when the face settles flat (high forces).
* **Table**: executes the sweep path c(τ) (a :class:`~pegvib_opt.paths.trajectories.LissajousPath`)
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
* **Robot limits**: a protective stop once the contact force exceeds
  ``force_limit_n`` (500 N), and the shutdown of the paper once it has stayed above
  ``shutdown_force_n`` (280 N) for ``shutdown_hold_s`` (5 s), both checked at every
  physics step, the 500 N crossing located inside its step (``stop_rule`` keeps
  either or both, see :class:`~.params.BenchParams`); search targets deeper than
  ``depth_limit_m`` below the nominal surface are clamped.
* **Contact models** (``contact_model``): the sampled rim-point LCP described above
  (default, fast) or the converged model of :mod:`.contact_step` (analytic contact
  points, iterated solve, stick–slip friction on the actual slip, steps bisected at
  contact events), the reference the study checks the sampled one against.

Engagement rule (how the bench decides)
---------------------------------------
When the controller commits (flowchart Step 10) and the table has stopped, the
robot moves down by the chamfer height plus ``insertion_overtravel_m`` at its
z speed. The trial is *engaged* when the peg's bottom face passes below the
chamfer's lower edge (by 0.1 mm), which it can only do inside the bore: the cone
pushes an off-centre peg sideways through the mount's compliance. It is a *false
insertion* when the insertion hits the force limit (the peg came down on the top
surface or jammed on the chamfer) or ends without entering. A crash is never counted
as engaged. The bore wall is not modelled: the trial ends at entry.

The old rule, |e| ≤ w + c (= 2.25 mm, the T1 circle of paper 3.6) with e the tip
offset including the mount's deflection at the commit, is kept as a documented
comparison (``TrialResult.engaged_by_circle_rule``).

The controller sees only :class:`~.protocol.Observation` objects (time, the noisy
wrench, its own robot height and move-done flag, and whether the table is moving);
the bench's ground truth (offset, deflection, true force) is only in the
:class:`~.params.TrialResult` for analysis.

Layout: the loop (:meth:`SimulatedBench.run_trial`) steps small state objects
(:mod:`.loop_state`: table, robot height, trial log); one compiled call per sensor
period (:func:`.contact_kernel.advance_period`) moves them and solves the contact
(:mod:`.contact`); the surface is in :mod:`.surface`, the mount in :mod:`.mount`,
the loop's steps (insertion, outcome, commands, result) in :mod:`.trial_steps`.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from . import contact_step as cstep
from .contact import (
    face_points,
    face_trig,
    geometry_vector,
    relative_compliance,
    support_height,
)
from .contact_kernel import advance_period, contact_batch
from .loop_state import Noise, PathCache, RobotZ, Table, TrialLog, z_substeps
from .mount import (
    DEFAULT_COMPLIANCE,
    DEFAULT_CONTACT_STIFFNESS_N_M,
    PAPER_VERTICAL_STIFFNESS_N_M,
    check_compliance,
    mount_compliance,
)
from .params import BenchParams, ContactForceRecord, TrialResult
from .protocol import Command, Controller, Event, Observation
from .surface import Surface
from .trial_steps import PeriodFlags, TrialSteps

__all__ = [
    "Surface",
    "mount_compliance",
    "check_compliance",
    "BenchParams",
    "Observation",
    "Command",
    "Controller",
    "Event",
    "TrialResult",
    "SimulatedBench",
    "ContactForceRecord",
    "DEFAULT_COMPLIANCE",
    "DEFAULT_CONTACT_STIFFNESS_N_M",
    "PAPER_VERTICAL_STIFFNESS_N_M",
    "calibrate_slope",
]


# ------------------------------------------------------------------------ bench
class SimulatedBench(TrialSteps):
    """The bench: geometry, contact mechanics, table, robot z, sensor, robot limits."""

    def __init__(self, params: BenchParams | None = None) -> None:
        self.p = p = params or BenchParams()
        self._tilt0 = np.asarray(p.peg_tilt_rad)
        ph, sf = p.peg_hole, p.surface
        #: height of the chamfer's lower edge at the hole (m), entry 0.1 mm below it
        self._entry_z = float(sf.height(np.zeros(1), np.zeros(1))[0]) \
            - ph.chamfer_height_m - 0.1e-3
        self._geo = cstep.geometry(sf.slope_x, sf.slope_y, sf.waviness_amplitude_m,
                                   sf.waviness_wavelength_m, sf.waviness_phase_x_rad,
                                   sf.waviness_phase_y_rad, ph.hole_radius_m,
                                   ph.chamfer_width_m, ph.chamfer_height_m,
                                   p.peg_tilt_rad[0], p.peg_tilt_rad[1], p.edge_radius_m,
                                   ph.peg_radius_m)
        n = p.n_rim_brackets
        # 0 mu, 1 c_loc, 2 tol, 3 max iterations, 4 d_max, 5 min fraction, 6 force limit,
        # 7 entry height, 8 min fraction at the force limit, 9 n_rim, 10 n_arc,
        # 11 gap cutoff, 12 window, 13 step control (0 move, 1 events_move, 2 events)
        self._cfg = np.array([p.friction_coefficient, p.local_compliance_m_per_n,
                              p.contact_tol_m, 30, p.max_step_move_m, 1.0 / 64,
                              p.force_limit_n, self._entry_z, 1.0 / 4096, n, 8, 2e-3, 5e-5,
                              {"move": 0, "events_move": 1, "events": 2}[p.step_control], 1.0])
        self._nslot = cstep.N_SLOT_FACTOR * n
        self._c = np.ascontiguousarray(p.compliance, dtype=float)
        self._crel = relative_compliance(p)
        self._stop_on_limit = p.stop_rule != "paper"
        self._converged = p.contact_model == "converged"
        # the sampled model (contact_model = "sampled", :mod:`.contact_kernel`)
        self._q = face_points(ph.peg_radius_m, p.n_rim_points)
        self._geo_s = geometry_vector(p)
        self._trig = face_trig(self._q, self._geo_s)
        self._cfg_s = np.array([p.friction_smoothing_m_s, p.friction_coefficient,
                                p.local_compliance_m_per_n, 1e-13, 60, 2e-5, p.force_limit_n,
                                self._entry_z])
        #: solves attempted and geometry iterations over this bench's trials (cost)
        self.stats = [0, 0]

    def _sequence(self, e_xy: np.ndarray, z: np.ndarray, e0, z0: float, v_table=None,
                  d0=None):
        """Contact along a sequence of instants from the state at (e0, z0) with no
        load: wrench (n, 6), mount deflection (n, 6), |f| (n,) and the summary. The
        converged model steps from (e0, z0) (:func:`.contact_step.run_steps`, friction
        on the actual slip); the sampled one solves each instant about the previous
        one's deflection (``d0`` the first's), friction along ``v_table``."""
        if not self._converged:
            v = np.zeros((len(z), 2)) if v_table is None else v_table
            wr, dm, _, fm, summ = contact_batch(
                self._q, self._trig, self._geo_s, self._cfg_s, self._c, self._crel,
                np.ascontiguousarray(e_xy, dtype=float), np.ascontiguousarray(z, dtype=float),
                np.ascontiguousarray(v, dtype=float), np.zeros(6) if d0 is None else d0)
            return wr, dm, fm, summ
        ex = np.concatenate([[e0[0]], e_xy[:, 0]])
        ey = np.concatenate([[e0[1]], e_xy[:, 1]])
        zz = np.concatenate([[z0], z])
        wr, dm, _, fm, summ = cstep.run_steps(
            self._geo, self._cfg, self._crel, self._c, np.ascontiguousarray(ex),
            np.ascontiguousarray(ey), np.ascontiguousarray(zz, dtype=float), np.zeros(6),
            np.zeros((self._nslot, 3)), False, -1.0)
        return wr, dm, fm, summ

    def static_wrench(self, e_xy: np.ndarray, z: np.ndarray) -> np.ndarray:
        """The wrench (n, 6) on the peg held still at each tip offset ``e_xy`` (n, 2)
        and robot height ``z`` (n,), each reached by a vertical move from above the
        piece (table still): the ground truth of a static press."""
        e_xy = np.atleast_2d(np.asarray(e_xy, float))
        z = np.atleast_1d(np.asarray(z, float))
        if not self._converged:
            return self._sequence(e_xy, z, e_xy[0], float(z[0]))[0]
        out = np.zeros((len(z), 6))
        for i in range(len(z)):
            e = np.vstack([e_xy[i], e_xy[i]])
            top = self.contact_height(tuple(e_xy[i]))
            top = z[i] + 0.1e-3 if not math.isfinite(top) else max(top, z[i]) + 0.05e-3
            out[i] = self._sequence(e, np.array([0.5 * (top + z[i]), z[i]]), e[0], top)[0][-1]
        return out

    def _tilt_of(self, defl: np.ndarray) -> np.ndarray:
        return np.hypot(self._tilt0[0] + defl[:, 3], self._tilt0[1] + defl[:, 4])

    def contact_height(self, offset_m: tuple[float, float]) -> float:
        """Ground truth for the experimenter: robot height at which the undeflected
        peg first touches the piece (top surface or chamfer) at hole-frame offset
        ``offset_m``; −inf when the whole face is over the bore."""
        e = np.asarray(offset_m, float)
        if not self._converged:
            q = self._q
            zs = support_height(self._geo_s, e[0] + q[:, 0], e[1] + q[:, 1])
            rel = self._tilt0[0] * q[:, 1] - self._tilt0[1] * q[:, 0]
            return float(np.max(zs - rel))
        g = cstep.min_vertical_gap(self._geo, self._cfg, float(e[0]), float(e[1]), 0.0,
                                   np.zeros(6))
        return -math.inf if not math.isfinite(g) else float(-g)

    # -------------------------------------------------------------- open-loop sweep
    def contact_force_sweep(
        self, path, *, depth_m: float = 0.2e-3, duration_s: float = 10.0,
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
            offset_m = (-(_path_extent_x(path, duration_s) + ph.hole_radius_m
                          + ph.chamfer_width_m + ph.peg_radius_m + 3e-3), 0.0)
        off = np.asarray([_v.finite("offset_m", x) for x in offset_m])
        rng = rng if rng is not None else np.random.default_rng(0)
        ts = np.arange(0.0, dur + 1e-12, self.p.sample_period_s)
        c0 = np.column_stack(path.position(0.0 * ts[:1]))[0]
        z0 = self.contact_height(tuple(off - c0)) - depth
        if not self._converged:
            cx, cy = path.position(ts)
            vx, vy = path.velocity(ts)
            e = off[None, :] - np.column_stack([cx, cy])
            wrench = self._sequence(e, np.full(len(ts), z0), e[0], z0,
                                    v_table=np.column_stack([vx, vy]))[0]
            return self._sweep_record(ts, wrench, rng)
        # physics steps of at most dt_max_s between samples (a settling press first)
        sub = max(1, int(math.ceil(self.p.sample_period_s / self.p.dt_max_s - 1e-9)))
        tf = np.arange(0, (len(ts) - 1) * sub + 1) * (self.p.sample_period_s / sub)
        cx, cy = path.position(tf)
        e = off[None, :] - np.column_stack([np.broadcast_to(cx, tf.shape),
                                            np.broadcast_to(cy, tf.shape)])
        e = np.vstack([e[:1], e])
        zz = np.full(len(e), z0)
        wrench = self._sequence(e, zz, e[0], z0 + depth + 0.2e-3)[0][1::sub]
        return self._sweep_record(ts, wrench, rng)

    def _sweep_record(self, ts, wrench, rng) -> ContactForceRecord:
        samples = np.column_stack([ts, wrench + self._noise(rng, len(ts))])
        fz = samples[:, 3]
        return ContactForceRecord(
            samples=samples, true_fz_n=wrench[:, 2],
            ptv_fz_n=float(fz.max() - fz.min()),
            ptv_true_fz_n=float(wrench[:, 2].max() - wrench[:, 2].min()),
            ptv_fx_n=float(np.ptp(samples[:, 1])), ptv_fy_n=float(np.ptp(samples[:, 2])),
            lost_contact=bool(np.any(wrench[:, 2] <= 0.0)),
        )

    def press_test(self, offset_m: tuple[float, float], depths_m: np.ndarray, *,
                   rng: np.random.Generator | None = None) -> np.ndarray:
        """Static press into the piece at ``offset_m``: the sensed f_z (N) at each
        depth below first contact (table still), as a user would record it."""
        d = np.asarray([_v.in_range("depths_m", x, 0.0, 2e-3, unit="m") for x in depths_m])
        rng = rng if rng is not None else np.random.default_rng(0)
        z0 = self.contact_height(offset_m)
        if not self._converged:
            e = np.broadcast_to(np.asarray(offset_m, float), (len(d), 2)).copy()
            w = self._sequence(e, z0 - d, e[0], z0)[0]
            return w[:, 2] + self._noise(rng, len(d))[:, 2]
        out = np.empty(len(d))
        for i, di in enumerate(d):  # each depth pressed from above the surface
            e = np.broadcast_to(np.asarray(offset_m, float), (2, 2)).copy()
            w = self._sequence(e, np.array([z0 - 0.5 * di, z0 - di]), e[0], z0 + 0.1e-3)[0]
            out[i] = w[-1, 2]
        return out + self._noise(rng, len(d))[:, 2]

    def _noise(self, rng: np.random.Generator, n: int) -> np.ndarray:
        sig = np.array([self.p.force_noise_n] * 3 + [self.p.moment_noise_nm] * 3)
        return rng.standard_normal((n, 6)) * sig

    # ------------------------------------------------------------------ closed loop
    def run_trial(
        self,
        controller: Controller,
        path,
        offset_m: tuple[float, float],
        *,
        rng: np.random.Generator | None = None,
        start_height_m: float = 0.5e-3,
        t_max_s: float = 60.0,
        keep_trace: bool = True,
    ) -> TrialResult:
        """Run ``controller`` against the bench until the Step-10 insertion ends
        (engaged / false insertion), the robot stops (shutdown), or the table clock
        passes ``t_max_s`` (timeout).

        ``path`` any object with ``position(t) -> (x, y)`` and ``velocity(t) ->
        (vx, vy)`` (arrays, m and m/s, t in s), e.g. a
        :class:`~pegvib_opt.paths.trajectories.LissajousPath`; ``offset_m`` the position error p
        of the peg from the sweep centre (hole frame, m); ``start_height_m`` the
        robot's initial tip height above the nominal surface.

        (About 80 lines: the loop reads top to bottom as physics, outcome, sensor,
        controller; the parts are already in ``_judge``, ``_apply``,
        ``_start_insertion`` and the compiled period.)
        """
        p = self.p
        off = np.asarray([_v.finite("offset_m", x) for x in offset_m], float)
        if off.shape != (2,):
            raise ParameterError("offset_m must be (x, y)")
        t_max = _v.positive("t_max_s", t_max_s)
        z0 = _v.finite("start_height_m", start_height_m)
        rng = rng if rng is not None else np.random.default_rng(0)
        # substeps: `base` (dt ≤ dt_max) while only the table moves or all is still,
        # up to `fine` = 8 base while the robot moves in z (z steps ≤ 0.1 mm)
        T = p.sample_period_s
        base = max(1, int(math.ceil(T / p.dt_max_s - 1e-9)))
        fine = 8 * base
        bench_t_max = t_max + 200.0 * T + 30.0
        table, robot, log = Table(T / fine), RobotZ(z0, z0, p.z_speed_m_s), TrialLog()
        cache = PathCache(path, T / fine)
        noise = Noise(rng, p.force_noise_n, p.moment_noise_nm)
        t, d_rel, flags = 0.0, np.zeros(6), PeriodFlags()
        lt = np.zeros((self._nslot, 3))
        sig = -1.0  # contact signature of the converged model's state (-1: unknown)
        e_prev = off - np.column_stack(path.position(np.zeros(1)))[0]
        outcome = None
        while outcome is None:
            # ---- physics over one sample period (compiled: table, robot z, contact)
            nsub = base if robot.done else z_substeps(robot, T, base, fine)
            dt = T / nsub
            if self._converged:
                (tt, idx, e, zs, wrench, defl, drel, summ, table.m, table.moving,
                 table.stop_at, robot.z, log.over_s) = cstep.advance_period(
                    self._geo, self._cfg, self._crel, self._c, cache.upto(table.m + fine),
                    off, d_rel, lt, t, table.m, table.moving, table.stop_at, robot.z,
                    robot.target, robot.speed, nsub, fine // nsub, dt, table.dt_fine,
                    log.over_s, p.shutdown_force_n, p.shutdown_hold_s, e_prev,
                    self._stop_on_limit, sig)
                summ = summ.tolist()
                sig = summ[14]
            else:
                z_start = robot.z
                (tt, idx, e, zs, wrench, defl, drel, summ, table.m, table.moving,
                 table.stop_at, robot.z, log.over_s) = advance_period(
                    self._q, self._trig, self._geo_s, self._cfg_s, self._c, self._crel,
                    cache.upto(table.m + fine), off, d_rel, t, table.m, table.moving,
                    table.stop_at, robot.z, robot.target, robot.speed, nsub, fine // nsub,
                    dt, table.dt_fine, log.over_s, p.shutdown_force_n, p.shutdown_hold_s)
                summ = self._sampled_summary(summ.tolist(), nsub, e, zs, drel, wrench,
                                             e_prev, z_start, d_rel, robot)
            if summ[4] < nsub:  # the robot stopped at the force limit
                robot.target = robot.z
            if p.stop_rule == "force_limit":
                summ[cstep.SUMMARY_LEN + 2] = 0.0
            if not flags.inserting:
                top = nsub if summ[4] >= nsub else int(summ[4]) + 1
                log.peak_search_fz = max(log.peak_search_fz, float(wrench[:top, 2].max()))
            d_rel = drel[-1]
            e_prev = e[-1]
            t = t + nsub * dt
            log.track(summ)
            self.stats[0] += summ[12]
            self.stats[1] += summ[13]
            if summ[8] > 0:
                log.event(t, (Event.CONTACT_UNCONVERGED,),
                          f"contact solve not converged in {int(summ[8])} step(s) of this "
                          f"period (residual {summ[0]:.2e} m > tolerance "
                          f"{p.contact_tol_m:.0e} m)")
            if keep_trace:
                log.traces.append(np.column_stack([tt, idx * table.dt_fine, e + defl[:, :2],
                                                   zs, wrench, self._tilt_of(defl)]))
            eoff = summ[cstep.SUMMARY_LEN:cstep.SUMMARY_LEN + 2]
            outcome = self._close_period(controller, flags, log, robot, table, noise,
                                         wrench[-1], t, t_max, bench_t_max, nsub, summ, eoff)
        return self._result(log, outcome, off, table, t, keep_trace)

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


def _path_extent_x(path, duration_s: float) -> float:
    """Largest |x| the path reaches (its ``a_m`` when it has one, else sampled)."""
    a = getattr(path, "a_m", None)
    if a is not None:
        return float(a)
    cx, _ = path.position(np.linspace(0.0, duration_s, 4001))
    return float(np.max(np.abs(cx)))


def calibrate_slope(
    params: BenchParams,
    path,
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
