"""The state the bench's loop steps (one small object each): the table's path clock
and stop (:class:`Table`), the robot height (:class:`RobotZ`), the trial log
(:class:`TrialLog`), the path sampled on the clock grid (:class:`PathCache`) and the
sensor noise (:class:`Noise`). :func:`.contact_kernel.advance_period` advances
table and robot over a sensor period; the bench applies commands to them."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .protocol import Event, TrialEvent

__all__ = ["Table", "RobotZ", "TrialLog", "PathCache", "Noise", "z_substeps"]


@dataclass
class Table:
    """The x-y table: path clock τ = m·dt_fine (advances only while moving), stop delay.
    :func:`.contact_kernel.advance_period` steps it; start/stop are the commands."""

    dt_fine: float
    m: int = 0
    moving: bool = False
    stop_at: float = math.inf

    @property
    def tau(self) -> float:
        return self.m * self.dt_fine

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


class PathCache:
    """The path (any object with position(t), velocity(t)) evaluated on the fine
    clock grid in blocks, so the loop indexes arrays instead of calling it."""

    def __init__(self, path, dt_fine: float, block: int = 8192) -> None:
        self.path, self.dt, self.block = path, dt_fine, block
        self.xyv = np.zeros((0, 4))

    def upto(self, top: int) -> np.ndarray:
        """The (n, 4) rows (x, y, vx, vy), n > ``top``."""
        if top >= len(self.xyv):
            n0 = len(self.xyv)
            t = np.arange(n0, max(top + 1, n0 + self.block)) * self.dt
            x, y = self.path.position(t)
            vx, vy = self.path.velocity(t)
            new = np.column_stack([np.broadcast_to(a, t.shape) for a in (x, y, vx, vy)])
            self.xyv = np.ascontiguousarray(np.vstack([self.xyv, new]), dtype=float)
        return self.xyv


@dataclass
class RobotZ:
    """Position-controlled robot height (m) moving at ``speed`` to ``target``
    (stepped by :func:`.contact_kernel.advance_period`)."""

    z: float
    target: float
    speed: float

    @property
    def done(self) -> bool:
        return abs(self.z - self.target) < 1e-12


@dataclass
class TrialLog:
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
    lifted: bool = False
    fz_after_lift: float = math.nan
    n_depth: int = 0
    residual: float = 0.0
    commit_offset: float = math.nan
    circle: bool | None = None
    shutdown_cause: str = ""

    peak_f: float = 0.0
    peak_search_fz: float = 0.0
    friction_work: float = 0.0
    max_step_work: float = -math.inf
    n_unconverged: int = 0
    n_substeps: int = 0
    max_lat: float = 0.0
    max_tilt: float = 0.0

    def track(self, summ) -> None:
        """Running maxima of the contact residual, force, lateral deflection, tilt; the
        friction work and the steps whose contact solve did not converge (summary of
        :func:`.contact_step.run_steps`)."""
        self.residual = max(self.residual, summ[0])
        self.peak_f = max(self.peak_f, summ[1])
        self.max_lat = max(self.max_lat, summ[2])
        self.max_tilt = max(self.max_tilt, summ[3])
        self.friction_work += summ[6]
        self.max_step_work = max(self.max_step_work, summ[7])
        self.n_unconverged += int(summ[8])
        self.n_substeps += int(summ[9])

    def event(self, t: float, events: tuple[Event, ...], note: str) -> None:
        self.entries.append(TrialEvent(t, tuple(events), note))


def z_substeps(robot: RobotZ, T: float, base: int, fine: int) -> int:
    """Substeps for a period in which the robot moves in z: the fewest of base·2^j
    (≤ fine) that keep each z step ≤ 0.1 mm."""
    travel = min(abs(robot.target - robot.z), robot.speed * T)
    n = base
    while n < fine and travel / n > 1e-4:
        n *= 2
    return n


class Noise:
    """Sensor noise drawn in blocks (the same stream as one draw per sample)."""

    def __init__(self, rng: np.random.Generator, force_n: float, moment_nm: float) -> None:
        self.rng = rng
        self.sig = np.array([force_n] * 3 + [moment_nm] * 3)
        self.block = np.zeros((0, 6))
        self.i = 0

    def next(self) -> np.ndarray:
        if self.i >= len(self.block):
            self.block = self.rng.standard_normal((64, 6)) * self.sig
            self.i = 0
        self.i += 1
        return self.block[self.i - 1]
