"""The table's path clock, the robot's z move and the shutdown hold time over one
sensor period: shared by both contact models' ``advance_period``
(:mod:`.contact_kernel`, :mod:`.contact_step`), inlined into each (numba)."""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit


@njit(cache=True, inline="always")
def clock_step(ti, t_prev, dt_fine, stride, m, moving, stop_at):
    """Advance the path index m over the physics step (t_prev, ti]: ``stride`` fine
    steps while moving, in the step where the stop takes effect the whole fine steps
    up to ``stop_at``. Returns (m, moving, stop_at, whether a full stride was made)."""
    full = False
    if moving:
        if ti <= stop_at + 1e-12:
            m += stride
            full = True
        else:
            part = int(math.floor((stop_at - t_prev) / dt_fine + 1e-9))
            m += min(max(part, 0), stride)
            moving = False
            stop_at = np.inf
    return m, moving, stop_at, full


@njit(cache=True, inline="always")
def z_toward(z0, target, speed, dt, i):
    """Robot height after physics step i (0-based) moving at ``speed`` from z0 to target."""
    step = speed * dt * (i + 1)
    return min(z0 + step, target) if target >= z0 else max(z0 - step, target)


@njit(cache=True, inline="always")
def hold_time(fmag, nsub, dt, over_s0, hold_force, hold_s):
    """Time above ``hold_force`` after the period (from ``over_s0``) and 1.0 if it reached
    ``hold_s`` (then counted no further), else 0.0."""
    over_s = over_s0
    held = 0.0
    for i in range(nsub):
        over_s = over_s + dt if fmag[i] > hold_force else 0.0
        if over_s >= hold_s:
            held = 1.0
            break
    return over_s, held
