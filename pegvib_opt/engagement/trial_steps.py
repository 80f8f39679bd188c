"""The parts of :meth:`.bench.SimulatedBench.run_trial`'s loop (a mixin of the bench):
the sampled model's period summary with the force-limit crossing inside its step,
the Step-10 insertion, the outcome of a sample period, the controller's commands and
the trial's result."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..units import MM as _MM
from . import contact_step as cstep
from .loop_state import RobotZ, Table, TrialLog
from .params import TrialResult
from .protocol import Command, Controller, Event, Observation


@dataclass
class PeriodFlags:
    """What a trial carries from one sensor period to the next besides the table, the
    robot and the log: the insertion running, an insertion asked for, and (after an
    accepted stop, until the table is still) whether the stop began over T1."""

    inserting: bool = False
    insert_pending: bool = False
    inside_at_stop: bool | None = None


class TrialSteps:
    """The steps of a trial (mixed into :class:`.bench.SimulatedBench`, whose
    ``p``, ``_stop_on_limit`` and ``_sequence`` they use)."""

    def _sampled_summary(self, summ, nsub, e, zs, drel, wrench, e_prev, z_prev, d_rel,
                         robot) -> list:
        """The sampled model's period summary in the converged model's layout, with the
        force-limit crossing located inside its step (the robot stops there)."""
        out = [0.0] * (cstep.SUMMARY_LEN + 3)
        out[:6] = summ[:6]
        out[cstep.SUMMARY_LEN:] = summ[6:9]
        out[9] = nsub
        if not self._stop_on_limit:
            out[4] = nsub
        elif out[4] < nsub:
            k = int(out[4])
            out[1], zs[k] = self._limit_crossing(
                e[k - 1] if k else e_prev, e[k], zs[k - 1] if k else z_prev, zs[k],
                drel[k - 1] if k else d_rel, wrench[:k])
            robot.z = zs[k]
        return out

    def _limit_crossing(self, e0, e1, z0, z1, d0, before) -> tuple[float, float]:
        """The protective stop inside a physics step (sampled model): the step re-solved
        at 64 sub-instants; returns the peak force up to the first sub-instant above the
        force limit (with ``before``, the period's earlier wrenches) and the height."""
        s = np.linspace(0.0, 1.0, 65)[1:]
        ee = np.asarray(e0)[None, :] + s[:, None] * (np.asarray(e1) - np.asarray(e0))[None, :]
        zz = z0 + s * (z1 - z0)
        fm, summ = self._sequence(ee, zz, ee[0], z0, d0=np.asarray(d0, float))[2:]
        j = min(int(summ[4]), 63)
        prior = float(np.linalg.norm(before[:, :3], axis=1).max()) if len(before) else 0.0
        return max(prior, float(fm[:j + 1].max())), float(zz[j])

    def _close_period(self, controller: Controller, flags: PeriodFlags, log: TrialLog,
                      robot: RobotZ, table: Table, noise, wrench_now, t: float, t_max: float,
                      bench_t_max: float, nsub: int, summ, eoff):
        """Everything after a sensor period's physics, the same on every engine: the
        overshoot count of a finished stop, the verdict, the start of a pending insertion,
        the sensor sample (``wrench_now``, the contact wrench at the period's end, plus
        the next noise draw) and the controller's
        command. Returns the trial's outcome, or None to go on."""
        p = self.p
        if flags.inside_at_stop is not None and not table.moving:
            if flags.inside_at_stop and math.hypot(eoff[0], eoff[1]) > p.capture_radius_m:
                log.n_over += 1
            flags.inside_at_stop = None
        outcome = self._judge(log, flags.inserting, nsub, summ, robot, table, t, t_max,
                              bench_t_max)
        if outcome is not None:
            return outcome
        if flags.insert_pending and not flags.inserting and not table.moving:
            flags.inserting = self._start_insertion(log, robot, t, eoff)
        # the sensor sample and the controller (silent once the insertion runs)
        meas = wrench_now + noise.next()
        mz = float(meas[2])
        log.samples.append((t, *meas.tolist()))
        log.peak_sensor = max(log.peak_sensor, mz)
        if flags.inserting:
            return None
        cmd = controller.on_sample(Observation(t, meas.copy(), robot.target, robot.done,
                                               table.moving))
        if cmd is None:
            return None
        if self._apply(cmd, t, mz, table, robot, log):  # a stop accepted
            flags.inside_at_stop = math.hypot(eoff[0], eoff[1]) <= p.capture_radius_m
            if not flags.inside_at_stop:
                log.n_outside += 1
        flags.insert_pending = flags.insert_pending or cmd.insert
        return None

    def _start_insertion(self, log: TrialLog, robot: RobotZ, t: float, eoff) -> bool:
        """Step 10: record the circle rule and move down by chamfer height + overtravel."""
        ph = self.p.peg_hole
        dist = float(np.hypot(eoff[0], eoff[1]))
        log.commit_offset = dist
        log.circle = dist <= self.p.capture_radius_m
        robot.target = robot.z - ph.chamfer_height_m - self.p.insertion_overtravel_m
        log.event(t, (Event.INSERT,), f"step 10: insert (|e| = {dist / _MM:.3f} mm, circle "
                  f"rule: {'inside' if log.circle else 'outside'})")
        return True

    def _judge(self, log: TrialLog, inserting: bool, nsub: int, summ, robot: RobotZ,
               table: Table, t: float, t_max: float, bench_t_max: float):
        """The trial's outcome after this sample period, or None to go on. Within the
        period the first of force limit and entry wins."""
        first_over, first_in = summ[4], summ[5]
        if inserting and first_in < first_over:
            log.event(t, (Event.OUTCOME,), "step 10: the peg entered the bore -> engaged")
            return "engaged"
        if first_over < nsub:
            if inserting:
                log.event(t, (Event.OUTCOME,), "step 10: insertion stopped at the force "
                          "limit (the peg came down on the piece) -> false_insert")
                return "false_insert"
            log.shutdown_cause = "force_limit"
            log.event(t, (Event.SHUTDOWN,), "robot protective stop: force above the limit")
            return "shutdown"
        if summ[cstep.SUMMARY_LEN + 2]:  # above the shutdown force for the hold time
            log.shutdown_cause = "force_hold"
            log.event(t, (Event.SHUTDOWN,),
                      "robot shutdown: force above limit for the hold time")
            return "shutdown"
        if inserting and robot.done:
            log.event(t, (Event.OUTCOME,), "step 10: insertion depth reached without "
                      "entering -> false_insert")
            return "false_insert"
        if table.tau >= t_max or t >= bench_t_max:
            log.event(t, (Event.TIMEOUT,), "timeout")
            return "timeout"
        return None

    def _apply(self, cmd: Command, t: float, fz_sensed: float, table: Table, robot: RobotZ,
               log: TrialLog) -> bool:
        """Carry out one command; returns True when it issued an accepted table stop."""
        if cmd.note or cmd.events:
            log.event(t, cmd.events, cmd.note)
            if Event.FIRST_CONTACT in cmd.events and math.isnan(log.first_fz):
                log.first_fz = fz_sensed
            if Event.FALSE_DETECTION in cmd.events:
                log.n_false += 1
            if Event.MOVE_UP in cmd.events:
                log.lifted = True
            elif Event.START_TABLE in cmd.events and log.lifted \
                    and math.isnan(log.fz_after_lift):
                log.fz_after_lift = fz_sensed
        if cmd.z_target_m is not None:
            zt = _v.finite("z_target_m", cmd.z_target_m)
            if zt < -self.p.depth_limit_m:
                zt = -self.p.depth_limit_m
                log.n_depth += 1
                log.event(t, (Event.DEPTH_LIMIT,), "robot depth limit: target clamped")
            robot.target = zt
        if cmd.table == "start":
            log.n_moves += table.start()
        elif cmd.table == "stop" and table.stop(t, self.p.stop_delay_s):
            log.search_time = table.tau
            return True
        return False

    def _result(self, log: TrialLog, outcome: str, off: np.ndarray, table: Table,
                t: float, keep_trace: bool) -> TrialResult:
        committed = outcome in ("engaged", "false_insert")
        return TrialResult(
            outcome=outcome, offset_m=(float(off[0]), float(off[1])),
            search_time_s=float(log.search_time if log.n_moves else 0.0),
            table_time_s=float(table.tau),
            engagement_time_s=float(t) if committed else math.nan,
            n_search_movements=log.n_moves, n_false_detections=log.n_false,
            n_lost_contact_outside=log.n_outside, n_overshoots=log.n_over,
            first_contact_fz_n=log.first_fz,
            peak_force_n=log.peak_f, peak_sensor_fz_n=log.peak_sensor,
            max_lateral_deflection_m=log.max_lat, max_tilt_rad=log.max_tilt,
            final_offset_m=log.commit_offset if committed else math.nan,
            samples=np.array(log.samples, float).reshape(-1, 7),
            trace=np.vstack(log.traces) if log.traces else np.zeros((0, 12)),
            events=tuple((ev.t_s, ev.note) for ev in log.entries),
            event_log=tuple(log.entries),
            engaged_by_circle_rule=log.circle, shutdown_cause=log.shutdown_cause,
            fz_after_lift_n=log.fz_after_lift, n_depth_limited=log.n_depth,
            max_contact_residual_m=log.residual, peak_search_fz_n=log.peak_search_fz,
            friction_work_j=log.friction_work, max_step_friction_work_j=log.max_step_work,
            n_unconverged_steps=log.n_unconverged, n_physics_steps=log.n_substeps,
        )
