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

The controller sees only :class:`~.protocol.Observation` objects (time, the noisy
wrench, its own robot height and move-done flag, and whether the table is moving);
the bench's ground truth (offset, deflection, true force) is only in the
:class:`~.params.TrialResult` for analysis.

Layout: the loop (:meth:`SimulatedBench.run_trial`) steps three small state objects,
the table (:class:`_Table`), the robot height (:class:`_RobotZ`) and the trial log
(:class:`_TrialLog`); the contact solve is in :mod:`.contact`, the surface in
:mod:`.surface`, the mount in :mod:`.mount`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..units import MM as _MM
from .contact import face_points, solve_contact
from .mount import (
    DEFAULT_COMPLIANCE,
    DEFAULT_CONTACT_STIFFNESS_N_M,
    PAPER_VERTICAL_STIFFNESS_N_M,
    check_compliance,
    mount_compliance,
)
from .params import BenchParams, ContactForceRecord, TrialResult
from .protocol import Command, Controller, Event, Observation, TrialEvent
from .surface import Surface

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


# ------------------------------------------------------------------- loop state
@dataclass
class _Table:
    """The x-y table: path clock τ (advances only while moving), stop delay."""

    tau: float = 0.0
    moving: bool = False
    stop_at: float = math.inf

    def advance(self, tt: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Path times τ and 'moving' flags at the physics instants ``tt``."""
        if not self.moving:
            return np.full(len(tt), self.tau), np.zeros(len(tt), bool)
        mv = tt <= self.stop_at + 1e-12
        taus = self.tau + np.cumsum(mv) * dt
        if not mv[-1]:
            self.moving = False
            self.stop_at = math.inf
        self.tau = float(taus[-1])
        return taus, mv

    def start(self) -> bool:
        if self.moving:
            return False
        self.moving = True
        self.stop_at = math.inf
        return True

    def stop(self, t: float, delay_s: float) -> bool:
        if not self.moving or math.isfinite(self.stop_at):
            return False
        self.stop_at = t + delay_s
        return True


@dataclass
class _RobotZ:
    """Position-controlled robot height (m) moving at ``speed`` to ``target``."""

    z: float
    target: float
    speed: float

    def advance(self, k: np.ndarray, dt: float) -> np.ndarray:
        step = self.speed * dt * k
        if self.target >= self.z:
            zs = np.minimum(self.z + step, self.target)
        else:
            zs = np.maximum(self.z - step, self.target)
        self.z = float(zs[-1])
        return zs

    @property
    def done(self) -> bool:
        return abs(self.z - self.target) < 1e-12


@dataclass
class _TrialLog:
    """What the bench records during a trial (sensor samples, traces, events, counts)."""

    samples: list = field(default_factory=list)
    traces: list = field(default_factory=list)
    entries: list = field(default_factory=list)
    n_moves: int = 0
    n_false: int = 0
    n_outside: int = 0
    n_over: int = 0
    search_time: float = 0.0
    first_fz: float = math.nan
    peak_sensor: float = 0.0
    over_s: float = 0.0  # contiguous time above the shutdown force

    def event(self, t: float, events: tuple[Event, ...], note: str) -> None:
        self.entries.append(TrialEvent(t, tuple(events), note))

    def over_force(self, fmag: np.ndarray, limit: float, hold: float, dt: float) -> bool:
        for fm in fmag:
            self.over_s = self.over_s + dt if fm > limit else 0.0
            if self.over_s >= hold:
                return True
        return False


# ------------------------------------------------------------------------ bench
class SimulatedBench:
    """The bench: geometry, contact mechanics, table, robot z, sensor, shutdown."""

    def __init__(self, params: BenchParams | None = None) -> None:
        self.p = params or BenchParams()
        self._q = face_points(self.p.peg_hole.peg_radius_m, self.p.n_rim_points)
        self._mouth_r2 = (self.p.peg_hole.hole_radius_m + self.p.peg_hole.chamfer_width_m) ** 2
        self._c = np.asarray(self.p.compliance)
        self._tilt0 = np.asarray(self.p.peg_tilt_rad)

    def _contact(self, e_xy: np.ndarray, z: np.ndarray, v_table: np.ndarray,
                 defl0: np.ndarray | None = None, iterations: int = 3):
        """Wrench (n, 6) and deflection (n, 6) for a batch of instants
        (see :func:`.contact.solve_contact`)."""
        return solve_contact(self.p, self._q, e_xy, z, v_table, defl0=defl0,
                             iterations=iterations)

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
            offset_m = (-(_path_extent_x(path, duration_s) + ph.hole_radius_m + ph.chamfer_width_m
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
        path,
        offset_m: tuple[float, float],
        *,
        rng: np.random.Generator | None = None,
        start_height_m: float = 0.5e-3,
        t_max_s: float = 60.0,
        keep_trace: bool = True,
    ) -> TrialResult:
        """Run ``controller`` against the bench until it commits (Step 10), the robot
        shuts down, or the table clock passes ``t_max_s`` (timeout).

        ``path`` any object with ``position(t) -> (x, y)`` and ``velocity(t) ->
        (vx, vy)`` (arrays, m and m/s, t in s), e.g. a
        :class:`~pegvib_opt.path.LissajousPath`; ``offset_m`` the position error p
        of the peg from the sweep centre (hole frame, m); ``start_height_m`` the
        robot's initial tip height above the nominal surface.
        """
        p = self.p
        off = np.asarray([_v.finite("offset_m", x) for x in offset_m], float)
        if off.shape != (2,):
            raise ParameterError("offset_m must be (x, y)")
        t_max = _v.positive("t_max_s", t_max_s)
        z0 = _v.finite("start_height_m", start_height_m)
        rng = rng if rng is not None else np.random.default_rng(0)
        nsub = max(1, int(math.ceil(p.sample_period_s / p.dt_max_s - 1e-9)))
        dt = p.sample_period_s / nsub
        k = np.arange(1, nsub + 1)
        bench_t_max = t_max + 200.0 * p.sample_period_s + 30.0
        table, robot, log = _Table(), _RobotZ(z0, z0, p.z_speed_m_s), _TrialLog()
        t, defl_last, inside_at_stop, insert_pending = 0.0, np.zeros(6), None, False
        while True:
            # ---- physics over one sample period (nsub steps)
            tt = t + k * dt
            taus, vel_on = table.advance(tt, dt)
            zs = robot.advance(k, dt)
            cx, cy = path.position(taus)
            vx, vy = path.velocity(taus)
            e = off[None, :] - np.column_stack([cx, cy])
            wrench, defl = self._contact(e, zs, np.column_stack([vx, vy]) * vel_on[:, None],
                                         defl0=defl_last)
            defl_last = defl[-1]
            fmag = np.sqrt(np.sum(wrench[:, :3] ** 2, axis=1))
            shutdown = log.over_force(fmag, p.shutdown_force_n, p.shutdown_hold_s, dt)
            t = float(tt[-1])
            self._record(log, keep_trace, tt, taus, e, defl, zs, wrench, fmag)
            eoff = e[-1] + defl_last[:2]
            dist = float(np.hypot(eoff[0], eoff[1]))
            if inside_at_stop is not None and not table.moving:
                if inside_at_stop and math.hypot(eoff[0], eoff[1]) > p.capture_radius_m:
                    log.n_over += 1
                inside_at_stop = None
            # ---- end of the trial?
            outcome = None
            if shutdown:
                outcome = "shutdown"
                log.event(t, (Event.SHUTDOWN,),
                          "robot shutdown: force above limit for the hold time")
            elif table.tau >= t_max or t >= bench_t_max:
                outcome = "timeout"
                log.event(t, (Event.TIMEOUT,), "timeout")
            elif insert_pending and not table.moving:
                outcome = "engaged" if dist <= p.capture_radius_m else "false_insert"
                log.event(t, (Event.OUTCOME,),
                          f"step 10: insert ({outcome}, |e| = {dist / _MM:.3f} mm)")
            if outcome is not None:
                break
            # ---- sensor sample and controller
            meas = wrench[-1] + self._noise(rng, 1)[0]
            log.samples.append(np.concatenate([[t], meas]))
            log.peak_sensor = max(log.peak_sensor, float(meas[2]))
            cmd = controller.on_sample(Observation(t, meas.copy(), robot.target, robot.done,
                                                   table.moving))
            if cmd is None:
                continue
            if self._apply(cmd, t, float(meas[2]), table, robot, log):  # a stop accepted
                inside_at_stop = math.hypot(eoff[0], eoff[1]) <= p.capture_radius_m
                if not inside_at_stop:
                    log.n_outside += 1
            insert_pending = insert_pending or cmd.insert
        return self._result(log, outcome, off, path, table, t, keep_trace,
                            final=dist if outcome in ("engaged", "false_insert") else math.nan)

    def _apply(self, cmd: Command, t: float, fz_sensed: float, table: _Table, robot: _RobotZ,
               log: _TrialLog) -> bool:
        """Carry out one command; returns True when it issued an accepted table stop."""
        if cmd.note or cmd.events:
            log.event(t, cmd.events, cmd.note)
            if Event.FIRST_CONTACT in cmd.events and math.isnan(log.first_fz):
                log.first_fz = fz_sensed
            if Event.FALSE_DETECTION in cmd.events:
                log.n_false += 1
        if cmd.z_target_m is not None:
            robot.target = _v.finite("z_target_m", cmd.z_target_m)
        if cmd.table == "start":
            log.n_moves += table.start()
        elif cmd.table == "stop" and table.stop(t, self.p.stop_delay_s):
            log.search_time = table.tau
            return True
        return False

    def _record(self, log: _TrialLog, keep_trace: bool, tt, taus, e, defl, zs, wrench,
                fmag) -> None:
        if keep_trace:
            log.traces.append(np.column_stack([tt, taus, e + defl[:, :2], zs, wrench,
                                               self._tilt_of(defl)]))
        else:
            log.traces.append(np.column_stack([fmag, np.hypot(defl[:, 0], defl[:, 1]),
                                               self._tilt_of(defl)]))

    def _result(self, log: _TrialLog, outcome: str, off: np.ndarray, path, table: _Table,
                t: float, keep_trace: bool, final: float) -> TrialResult:
        tr = np.vstack(log.traces) if log.traces else np.zeros((0, 12))
        if keep_trace:
            fmag = np.sqrt(np.sum(tr[:, 5:8] ** 2, axis=1))
            defl_lat = np.hypot(*_defl_xy(tr, off, path))
            tilt = tr[:, 11]
        else:
            fmag, defl_lat, tilt = tr[:, 0], tr[:, 1], tr[:, 2]
        committed = outcome in ("engaged", "false_insert")
        return TrialResult(
            outcome=outcome, offset_m=(float(off[0]), float(off[1])),
            search_time_s=float(log.search_time if log.n_moves else 0.0),
            table_time_s=float(table.tau),
            engagement_time_s=float(t) if committed else math.nan,
            n_search_movements=log.n_moves, n_false_detections=log.n_false,
            n_lost_contact_outside=log.n_outside, n_overshoots=log.n_over,
            first_contact_fz_n=log.first_fz,
            peak_force_n=float(fmag.max()) if len(fmag) else 0.0,
            peak_sensor_fz_n=log.peak_sensor,
            max_lateral_deflection_m=float(defl_lat.max()) if len(defl_lat) else 0.0,
            max_tilt_rad=float(tilt.max()) if len(tilt) else 0.0,
            final_offset_m=final,
            samples=np.vstack(log.samples) if log.samples else np.zeros((0, 7)),
            trace=tr if keep_trace else np.zeros((0, 12)),
            events=tuple((ev.t_s, ev.note) for ev in log.entries),
            event_log=tuple(log.entries),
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


def _path_extent_x(path, duration_s: float) -> float:
    """Largest |x| the path reaches (its ``a_m`` when it has one, else sampled)."""
    a = getattr(path, "a_m", None)
    if a is not None:
        return float(a)
    cx, _ = path.position(np.linspace(0.0, duration_s, 4001))
    return float(np.max(np.abs(cx)))


def _defl_xy(tr: np.ndarray, off: np.ndarray, path):
    cx, cy = path.position(tr[:, 1])
    return tr[:, 2] - (off[0] - cx), tr[:, 3] - (off[1] - cy)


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
