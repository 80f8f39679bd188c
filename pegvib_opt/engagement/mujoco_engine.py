"""A second engine for the chapter-4 bench: the same bench on MuJoCo (PyPI ``mujoco``,
imported only when a :class:`MujocoBench` is built).

It runs the same controllers (:mod:`.protocol`: one :class:`~.protocol.Observation`
per sensor sample in, a :class:`~.protocol.Command` out) with the same bench rules as
:class:`~.bench.SimulatedBench` — they are shared, not copied (:class:`~.trial_steps.TrialSteps`:
commands, Step-10 insertion, outcome, result): the table's path clock that advances
only while it moves, the stop that takes effect ``stop_delay_s`` (t_d = 0.19 s) after
it is issued, the robot z moving at ``z_speed_m_s`` to each target with the depth
limit, the sensor sampled at ``sample_rate_hz`` (25 Hz) as the instantaneous value
plus the same seeded noise stream, the force limit and the paper's 280 N / 5 s
shutdown (``stop_rule``), the bore entry as the engagement test. What differs is the
physics: MuJoCo integrates the peg's dynamics (its mass and the compliant mount's
springs and dampers, :mod:`.mujoco_scene`) with MuJoCo's soft contacts and elliptic
Coulomb friction cone against a convex-box decomposition of the piece, where the
quasi-static bench solves a complementarity problem per step.

Time stepping: the model's step is ``MujocoOptions.timestep_s`` (0.5 ms) rounded so
a sensor period is a whole number of steps. While the robot's z moves, one step per
MuJoCo call (force limit and bore entry checked at every step); otherwise calls of
``block_steps`` steps, the table's motion given to the carriage's velocity servos so
that it is on the path at the end of each call.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from . import contact_step as cstep
from .bench import SimulatedBench, _path_extent_x
from .loop_state import Noise, RobotZ, Table, TrialLog
from .mujoco_scene import MujocoOptions, build_mjcf
from .params import BenchParams, ContactForceRecord, TrialResult
from .protocol import Controller
from .trial_steps import PeriodFlags, TrialSteps

__all__ = ["MujocoBench", "MujocoOptions", "ENGINES", "make_bench"]

#: the bench engines (``pegvib-opt engage --engine``)
ENGINES = ("ours", "mujoco")

_S = cstep.SUMMARY_LEN


def make_bench(params: BenchParams, engine: str = "ours", options: MujocoOptions | None = None):
    """The bench of ``engine``: "ours" (:class:`~.bench.SimulatedBench`) or "mujoco"."""
    if engine == "ours":
        return SimulatedBench(params)
    if engine == "mujoco":
        return MujocoBench(params, options)
    raise ParameterError(f"engine must be one of {', '.join(ENGINES)} (got {engine!r})")


class MujocoBench(TrialSteps):
    """The bench of :class:`~.bench.SimulatedBench` with MuJoCo physics (same public
    methods: ``run_trial``, ``press_test``, ``contact_force_sweep``,
    ``contact_height``, ``static_wrench``)."""

    _noise = SimulatedBench._noise
    _sweep_record = SimulatedBench._sweep_record

    def __init__(self, params: BenchParams | None = None,
                 options: MujocoOptions | None = None) -> None:
        import mujoco

        self._mj = mujoco
        self.p = p = params or BenchParams()
        self.o = o = options or MujocoOptions()
        T = p.sample_period_s
        self.steps_per_period = max(1, int(math.ceil(T / o.timestep_s - 1e-9)))
        self.dt = T / self.steps_per_period
        self.model = mujoco.MjModel.from_xml_string(build_mjcf(p, o, self.dt))
        self.data = mujoco.MjData(self.model)
        self._site = self.model.site("tip").id
        ph, sf = p.peg_hole, p.surface
        self._entry_z = float(sf.height(np.zeros(1), np.zeros(1))[0]) \
            - ph.chamfer_height_m - 0.1e-3
        self._stop_on_limit = p.stop_rule != "paper"
        self._r = ph.peg_radius_m
        self.stats = [0, 0]  # physics steps, MuJoCo calls over this bench's life
        # a contact's force (in its frame) is the one geom1 exerts on geom2: the force on
        # the rim is minus it when the rim is geom1 (rim geoms are the peg body's)
        self._peg_body = self.model.body("peg").id

    # ------------------------------------------------------------------ state
    def _reset(self, e_xy, z: float) -> None:
        d = self.data
        self._mj.mj_resetData(self.model, d)
        d.qpos[:3] = (float(e_xy[0]), float(e_xy[1]), float(z))
        self._mj.mj_forward(self.model, d)

    def _step(self, n: int, target_xyz) -> None:
        """``n`` steps with the carriage's servos set to reach ``target_xyz`` (x, y, z;
        tip offset from the hole centre and robot height) at the end."""
        d = self.data
        d.ctrl[:] = (np.asarray(target_xyz, float) - d.qpos[:3]) / (n * self.dt)
        self._mj.mj_step(self.model, d, n)
        self.stats[0] += n
        self.stats[1] += 1

    def wrench(self) -> np.ndarray:
        """The contact wrench on the peg (fx, fy, fz, mx, my, mz; N, N·m, hole frame,
        moments about the tip centre): MuJoCo's contact forces (elliptic cone: normal
        and two friction components in each contact frame) summed over the contacts."""
        d = self.data
        out = np.zeros(6)
        if d.ncon == 0:
            return out
        con = d.contact
        adr = np.asarray(con.efc_address)
        ok = adr >= 0
        if not ok.any():
            return out
        adr = adr[ok]
        fr = np.asarray(con.frame)[ok].reshape(-1, 3, 3)
        ef = d.efc_force
        loc = np.column_stack([ef[adr], ef[adr + 1], ef[adr + 2]])
        f = np.einsum("ci,cij->cj", loc, fr)
        g1 = np.asarray(con.geom1)[ok]
        f *= np.where(self.model.geom_bodyid[g1] == self._peg_body, -1.0, 1.0)[:, None]
        arm = np.asarray(con.pos)[ok] - d.site_xpos[self._site]
        out[:3] = f.sum(axis=0)
        out[3:] = np.cross(arm, f).sum(axis=0)
        return out

    def sensor_wrench(self) -> np.ndarray:
        """The MuJoCo force/torque sensor between mount and peg, turned to the hole
        frame and signed as :meth:`wrench` (equal to it at rest; it also carries the
        peg's inertial forces)."""
        d = self.data
        rot = d.site_xmat[self._site].reshape(3, 3)
        s = d.sensordata
        return -np.concatenate([rot @ s[:3], rot @ s[3:6]])

    def _face(self) -> tuple[np.ndarray, float, float]:
        """Tip centre (hole frame), the face's highest point and its tilt (rad)."""
        d = self.data
        tip = d.site_xpos[self._site]
        n = d.site_xmat[self._site].reshape(3, 3)[:, 2]
        lat = math.hypot(n[0], n[1])
        return tip, float(tip[2] + self._r * lat), math.asin(min(1.0, lat))

    def _settle(self, target_xyz, seconds: float) -> None:
        n = int(round(seconds / self.dt))
        while n > 0:
            k = min(n, 64)
            self._step(k, target_xyz)
            n -= k

    def _move_z(self, e_xy, z_from: float, z_to: float, speed: float) -> None:
        """Robot z from ``z_from`` to ``z_to`` at ``speed`` (one step per call)."""
        z = z_from
        while abs(z - z_to) > 1e-12:
            z = min(z + speed * self.dt, z_to) if z_to > z else max(z - speed * self.dt, z_to)
            self._step(1, (e_xy[0], e_xy[1], z))

    # ----------------------------------------------------------- experiments
    def contact_height(self, offset_m: tuple[float, float]) -> float:
        """Robot height (m) at which the undeflected peg first touches the piece at
        hole-frame offset ``offset_m`` (MuJoCo's collision test, bisected to 1 nm);
        −inf when it passes the bore entry height without touching."""
        mj, m, d = self._mj, self.model, self.data
        e = [float(x) for x in offset_m]

        def touching(z: float) -> bool:
            mj.mj_resetData(m, d)
            d.qpos[:3] = (e[0], e[1], z)
            mj.mj_kinematics(m, d)
            mj.mj_collision(m, d)
            return any(d.contact[i].dist < 0.0 for i in range(d.ncon))

        # scan down in 50 µm steps (below the bore edge the chamfer boxes undercut the
        # bore, so "touching" is not monotonic in z there), then bisect
        hi, lo = 3e-3, None
        z = hi
        while z > self._entry_z:
            z -= 50e-6
            if touching(z):
                lo = z
                break
            hi = z
        if lo is None:
            return -math.inf
        while hi - lo > 1e-9:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if touching(mid) else (lo, mid)
        return hi

    def static_wrench(self, e_xy: np.ndarray, z: np.ndarray, *,
                      speed_m_s: float | None = None) -> np.ndarray:
        """The wrench (n, 6) after moving, in order, to each tip offset ``e_xy`` (n, 2)
        and robot height ``z`` (n,) from above the first (a vertical move at
        ``speed_m_s``, default the robot's z speed), each followed by ``settle_s``."""
        e_xy = _v.finite_array("e_xy", e_xy).reshape(-1, 2)
        z = _v.finite_array("z", z).reshape(-1)
        v = self.p.z_speed_m_s if speed_m_s is None else _v.positive("speed_m_s", speed_m_s)
        top = self.contact_height(tuple(e_xy[0]))
        z_now = (float(z[0]) if not math.isfinite(top) else max(top, float(z[0]))) + 0.1e-3
        self._reset(e_xy[0], z_now)
        out = np.zeros((len(z), 6))
        for i in range(len(z)):
            self._settle((e_xy[i, 0], e_xy[i, 1], z_now), 0.0 if i == 0 else self.o.settle_s)
            self._move_z(e_xy[i], z_now, float(z[i]), v)
            z_now = float(z[i])
            self._settle((e_xy[i, 0], e_xy[i, 1], z_now), self.o.settle_s)
            out[i] = self.wrench()
        return out

    def press_test(self, offset_m: tuple[float, float], depths_m: np.ndarray, *,
                   rng: np.random.Generator | None = None) -> np.ndarray:
        """Static press at ``offset_m``: the sensed f_z (N) at each depth below first
        contact, each pressed from 0.1 mm above it (table still)."""
        d = np.asarray([_v.in_range("depths_m", x, 0.0, 2e-3, unit="m") for x in depths_m])
        rng = rng if rng is not None else np.random.default_rng(0)
        z0 = self.contact_height(offset_m)
        out = np.empty(len(d))
        for i, di in enumerate(d):
            out[i] = self.static_wrench(np.asarray([offset_m]), np.array([z0 - di]))[0, 2]
        return out + self._noise(rng, len(d))[:, 2]

    def contact_force_sweep(
        self, path, *, depth_m: float = 0.2e-3, duration_s: float = 10.0,
        offset_m: tuple[float, float] | None = None, rng: np.random.Generator | None = None,
    ) -> ContactForceRecord:
        """The open-loop contact-force experiment (paper 4.6) as in
        :meth:`~.bench.SimulatedBench.contact_force_sweep` (same default offset)."""
        depth = _v.in_range("depth_m", depth_m, 0.0, 2e-3, lo_open=True, unit="m")
        dur = _v.positive("duration_s", duration_s)
        ph = self.p.peg_hole
        if offset_m is None:
            offset_m = (-(_path_extent_x(path, duration_s) + ph.hole_radius_m
                          + ph.chamfer_width_m + ph.peg_radius_m + 3e-3), 0.0)
        off = np.asarray([_v.finite("offset_m", x) for x in offset_m])
        rng = rng if rng is not None else np.random.default_rng(0)
        T = self.p.sample_period_s
        ts = np.arange(0.0, dur + 1e-12, T)
        cx, cy = path.position(ts)
        e = off[None, :] - np.column_stack([np.broadcast_to(cx, ts.shape),
                                            np.broadcast_to(cy, ts.shape)])
        z0 = self.contact_height(tuple(e[0])) - depth
        self.static_wrench(e[:1], np.array([z0]))
        nb = self.steps_per_period // max(1, self.steps_per_period // self.o.block_steps)
        wr = np.zeros((len(ts), 6))
        wr[0] = self.wrench()
        for i in range(1, len(ts)):
            for j in range(1, self.steps_per_period // nb + 1):
                tj = ts[i - 1] + j * nb * self.dt
                x, y = path.position(np.array([tj]))
                self._step(nb, (off[0] - float(np.ravel(x)[0]), off[1] - float(np.ravel(y)[0]),
                                z0))
            wr[i] = self.wrench()
        return self._sweep_record(ts, wr, rng)

    # ------------------------------------------------------------ closed loop
    def run_trial(self, controller: Controller, path, offset_m: tuple[float, float], *,
                  rng: np.random.Generator | None = None, start_height_m: float = 0.5e-3,
                  t_max_s: float = 60.0, keep_trace: bool = True) -> TrialResult:
        """One trial, as :meth:`~.bench.SimulatedBench.run_trial` (same arguments,
        outcomes and result; ``friction_work_j`` is NaN: not measured here)."""
        p = self.p
        off = np.asarray([_v.finite("offset_m", x) for x in offset_m], float)
        if off.shape != (2,):
            raise ParameterError("offset_m must be (x, y)")
        t_max = _v.positive("t_max_s", t_max_s)
        z0 = _v.finite("start_height_m", start_height_m)
        rng = rng if rng is not None else np.random.default_rng(0)
        n_per, dt = self.steps_per_period, self.dt
        bench_t_max = t_max + 200.0 * p.sample_period_s + 30.0
        table, robot, log = Table(dt), RobotZ(z0, z0, p.z_speed_m_s), TrialLog()
        noise = Noise(rng, p.force_noise_n, p.moment_noise_nm)
        c0 = np.column_stack(path.position(np.zeros(1)))[0]
        self._reset(off - c0, z0)
        t, k_glob, flags = 0.0, 0, PeriodFlags()
        outcome = None
        while outcome is None:
            # ---- physics over one sample period
            k, first_over, first_in, held, nsub = 0, None, None, 0.0, 0
            peak_fz = -math.inf
            rows = []
            while k < n_per:
                n = 1 if not robot.done else min(self.o.block_steps, n_per - k)
                if table.moving and math.isfinite(table.stop_at):
                    n = max(1, min(n, int(math.ceil((table.stop_at - (t + k * dt)) / dt - 1e-9))))
                if table.moving:
                    table.m += n
                    if t + (k + n) * dt >= table.stop_at - 1e-12:
                        table.moving, table.stop_at = False, math.inf
                c = np.column_stack(path.position(np.array([table.tau])))[0]
                robot.z = (min(robot.z + robot.speed * n * dt, robot.target)
                           if robot.target >= robot.z
                           else max(robot.z - robot.speed * n * dt, robot.target))
                self._step(n, (off[0] - c[0], off[1] - c[1], robot.z))
                k += n
                nsub += 1
                w = self.wrench()
                fm = float(np.linalg.norm(w[:3]))
                tip, face_top, tilt = self._face()
                log.peak_f = max(log.peak_f, fm)
                log.max_lat = max(log.max_lat, math.hypot(*self.data.qpos[3:5]))
                log.max_tilt = max(log.max_tilt, tilt)
                log.n_substeps += n
                peak_fz = max(peak_fz, float(w[2]))
                log.over_s = log.over_s + n * dt if fm > p.shutdown_force_n else 0.0
                if log.over_s >= p.shutdown_hold_s and p.stop_rule != "force_limit":
                    held = 1.0
                if keep_trace:
                    rows.append([t + k * dt, table.tau, tip[0], tip[1], robot.z, *w, tilt])
                if first_in is None and face_top < self._entry_z:
                    first_in = nsub - 1
                if first_over is None and self._stop_on_limit and fm > p.force_limit_n:
                    first_over = nsub - 1
                    robot.target = robot.z
                if first_over is not None or first_in is not None or held:
                    break
            k_glob += k
            t = k_glob * dt
            summ = [0.0] * (_S + 3)
            summ[4] = nsub if first_over is None else first_over
            summ[5] = nsub if first_in is None else first_in
            tip = self._face()[0]
            summ[_S], summ[_S + 1] = float(tip[0]), float(tip[1])
            summ[_S + 2] = 0.0 if p.stop_rule == "force_limit" else held
            if not flags.inserting:
                log.peak_search_fz = max(log.peak_search_fz, peak_fz)
            if keep_trace and rows:
                log.traces.append(np.asarray(rows, float))
            eoff = summ[_S:_S + 2]
            outcome = self._close_period(controller, flags, log, robot, table, noise,
                                         self.wrench(), t, t_max, bench_t_max, nsub, summ,
                                         eoff)
        log.friction_work = math.nan
        log.max_step_work = math.nan
        return self._result(log, outcome, off, table, t, keep_trace)
