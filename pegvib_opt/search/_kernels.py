"""Compiled inner loops (numba) for the sweep criteria. Private.

All kernels work in the phase variable tau = omega * t for Lissajous paths (so
times scale exactly as 1/omega) or in seconds for sampled paths; they never see
units beyond "length" and "time".
"""

from __future__ import annotations

import numpy as np

from .._jit import njit

# the paper criterion's kernel lives in its own module (length); its names stay here
from ._paper_kernel import SINCOS_ERR as SINCOS_ERR
from ._paper_kernel import _sincos as _sincos
from ._paper_kernel import paper_on_demand as paper_on_demand


@njit(cache=True)
def _first_passage(u0, level, rising):
    """First u >= u0 with sin(u) = level (|level| <= 1), reached from below if rising."""
    if level > 1.0:
        level = 1.0
    elif level < -1.0:
        level = -1.0
    s = np.arcsin(level)
    base = s if rising else np.pi - s
    m = np.ceil((u0 - base) / (2.0 * np.pi) - 1e-12)
    return base + 2.0 * np.pi * m


def lissajous_first_hit(t0, t1, counts, b, k, theta, y0, rows, tol_y, eps_y):
    """First-hit phase at every (column, row) of a grid (``rows`` shared by every column),
    shape (n_columns, n_rows): :func:`lissajous_first_hit_csr` with each column's rows."""
    ncol = t0.shape[0]
    ptr = np.arange(ncol + 1, dtype=np.int64) * rows.size
    flat = lissajous_first_hit_csr(t0, t1, counts, b, k, theta, y0, ptr,
                                   np.tile(rows, ncol), tol_y, eps_y)
    return flat.reshape(ncol, rows.size)


@njit(cache=True)
def lissajous_first_hit_csr(t0, t1, counts, b, k, theta, y0, ptr, rows, tol_y, eps_y):
    """First-hit phase of the points (column c, ``rows[ptr[c]:ptr[c + 1]]``) for the
    Lissajous y-motion y0 + b sin(k tau + theta) during the column events [t0, t1] (time
    order); inf where never hit. Flat, in the order of ``rows`` (compressed-row layout, so
    a refined set of cells scattered over U costs only its own points).

    Per event the y range is found in closed form; a row is first hit during the first
    event whose range, grown by tol_y (and by ``eps_y`` for rounding at the edges of U),
    contains it, at the first passage of the sinusoid into [row - tol_y, row + tol_y].
    """
    ncol, nev = t0.shape
    out = np.full(rows.shape[0], np.inf)
    two_pi = 2.0 * np.pi
    lo = np.empty(nev)
    hi = np.empty(nev)
    for c in range(ncol):
        n = counts[c]
        if ptr[c + 1] == ptr[c]:
            continue
        for j in range(n):
            u0 = k * t0[c, j] + theta
            u1 = k * t1[c, j] + theta
            s0 = np.sin(u0)
            s1 = np.sin(u1)
            smax = max(s0, s1)
            smin = min(s0, s1)
            if np.ceil((u0 - 0.5 * np.pi) / two_pi) <= np.floor((u1 - 0.5 * np.pi) / two_pi):
                smax = 1.0
            if np.ceil((u0 + 0.5 * np.pi) / two_pi) <= np.floor((u1 + 0.5 * np.pi) / two_pi):
                smin = -1.0
            lo[j] = y0 + b * smin - tol_y
            hi[j] = y0 + b * smax + tol_y
        for r in range(ptr[c], ptr[c + 1]):
            py = rows[r]
            for j in range(n):
                if lo[j] - eps_y <= py and py <= hi[j] + eps_y:
                    tau0 = t0[c, j]
                    u0 = k * tau0 + theta
                    yv = y0 + b * np.sin(u0)
                    if b == 0.0 or abs(yv - py) <= tol_y:
                        out[r] = tau0
                    else:
                        below = yv < py - tol_y
                        level = (py - tol_y - y0) / b if below else (py + tol_y - y0) / b
                        u = _first_passage(u0, level, below)
                        tau = (u - theta) / k
                        if tau < tau0:
                            tau = tau0
                        if tau > t1[c, j]:
                            tau = t1[c, j]
                        out[r] = tau
                    break
    return out


@njit(cache=True)
def lissajous_first_hit_arcs(arcs, state, n_per, tau_max, b, k, theta, y0, ptr, rows, tol_y,
                             eps_y):
    """:func:`lissajous_first_hit_csr` with each column's events made here and the rows
    found per event instead of the events scanned per row (the same answer bit for bit:
    ``tests/search/test_coverage_kernels.py`` against the scan, kept as the oracle).

    ``arcs[c]`` = (start, end) of the two arcs of one period [-pi/2, 3pi/2) in which
    |x(tau) - cols[c]| <= half_tx (NaN where absent), ``state[c]`` 1 if the band holds
    the whole x range (one event [0, tau_max]), -1 if it is never reached, else 0; the
    events are the arcs shifted by 2 pi m, m = -1 .. n_per - 1, clipped to [0, tau_max]
    (the events of :func:`pegvib_opt.search.coverage_field._lissajous_events`, in the
    same order and arithmetic). Rows ascending within each column: per event the rows in
    its y range grown by tol_y (and eps_y) are found by bisection, those not yet hit get
    their first passage, a union-find "next unhit row" skips the others, and a column
    stops at its last row hit, so the work is O(events x log rows + points)."""
    ncol = ptr.shape[0] - 1
    out = np.full(rows.shape[0], np.inf)
    two_pi = 2.0 * np.pi
    nmax = 2 * (n_per + 1)
    es = np.empty(nmax)
    ee = np.empty(nmax)
    width = 0
    for c in range(ncol):
        width = max(width, ptr[c + 1] - ptr[c])
    nxt = np.empty(width + 1, dtype=np.int64)
    for c in range(ncol):
        base = ptr[c]
        nrow = ptr[c + 1] - base
        if nrow == 0 or state[c] < 0:
            continue
        n = 0
        if state[c] > 0:
            es[0] = 0.0
            ee[0] = tau_max
            n = 1
        else:
            for m in range(-1, n_per):
                shift = two_pi * m
                for a in range(2):
                    s0 = arcs[c, 2 * a] + shift
                    s1 = arcs[c, 2 * a + 1] + shift
                    if not (np.isfinite(s0) and np.isfinite(s1)):
                        continue
                    if s0 < 0.0:
                        s0 = 0.0
                    if s1 > tau_max:
                        s1 = tau_max
                    if s1 >= s0:
                        es[n] = s0
                        ee[n] = s1
                        n += 1
        crow = rows[base:base + nrow]
        for r in range(nrow + 1):
            nxt[r] = r
        remaining = nrow
        for j in range(n):
            tau0 = es[j]
            u0 = k * tau0 + theta
            u1 = k * ee[j] + theta
            s0 = np.sin(u0)
            s1 = np.sin(u1)
            smax = max(s0, s1)
            smin = min(s0, s1)
            if np.ceil((u0 - 0.5 * np.pi) / two_pi) <= np.floor((u1 - 0.5 * np.pi) / two_pi):
                smax = 1.0
            if np.ceil((u0 + 0.5 * np.pi) / two_pi) <= np.floor((u1 + 0.5 * np.pi) / two_pi):
                smin = -1.0
            lo = y0 + b * smin - tol_y
            hi = y0 + b * smax + tol_y
            r = _next_free(nxt, np.searchsorted(crow, lo - eps_y))
            if r >= nrow or crow[r] > hi + eps_y:
                continue
            yv = y0 + b * s0
            while r < nrow and crow[r] <= hi + eps_y:
                py = crow[r]
                if b == 0.0 or abs(yv - py) <= tol_y:
                    out[base + r] = tau0
                else:
                    below = yv < py - tol_y
                    level = (py - tol_y - y0) / b if below else (py + tol_y - y0) / b
                    u = _first_passage(u0, level, below)
                    tau = (u - theta) / k
                    if tau < tau0:
                        tau = tau0
                    if tau > ee[j]:
                        tau = ee[j]
                    out[base + r] = tau
                nxt[r] = r + 1
                remaining -= 1
                r = _next_free(nxt, r + 1)
            if remaining == 0:
                break
    return out


@njit(cache=True, inline="always")
def row_reach_fraction(y0, y1, py, tol_y):
    """Fraction in [0, 1] along a piece from y0 to y1 at which it first comes within
    ``tol_y`` of the row ``py`` (0 if it starts there or does not move in y). Shared by
    both polyline kernels (this module's and :mod:`pegvib_opt.strategies.field`'s);
    scalars only, inlined into their loops."""
    if y0 < py - tol_y:
        target = py - tol_y
    elif y0 > py + tol_y:
        target = py + tol_y
    else:
        target = y0
    d = y1 - y0
    frac = (target - y0) / d if d != 0.0 else 0.0
    if frac < 0.0:
        frac = 0.0
    elif frac > 1.0:
        frac = 1.0
    return frac


@njit(cache=True)
def _next_free(nxt, r):
    """Smallest unassigned row >= r (union-find with path compression; nxt[n] = n)."""
    root = r
    while nxt[root] != root:
        root = nxt[root]
    while nxt[r] != root:
        q = nxt[r]
        nxt[r] = root
        r = q
    return root


def polyline_first_hit(t, x, y, cols, rows, half_tx, tol_y, eps_x, eps_y):
    """First-hit time at every (column, row) of a grid (ascending ``rows`` shared by every
    column), shape (n_columns, n_rows): :func:`polyline_first_hit_csr` with each
    column's rows."""
    ncol = cols.shape[0]
    ptr = np.arange(ncol + 1, dtype=np.int64) * rows.size
    flat = polyline_first_hit_csr(t, x, y, cols, ptr, np.tile(rows, ncol), half_tx, tol_y,
                                  eps_x, eps_y)
    return flat.reshape(ncol, rows.size)


@njit(cache=True)
def polyline_first_hit_csr(t, x, y, cols, ptr, rows, half_tx, tol_y, eps_x, eps_y):
    """First-hit time of the points (cols[c], ``rows[ptr[c]:ptr[c + 1]]``, ascending within
    each column) of a polyline (t, x, y); flat, in the order of ``rows``. For each column
    the segment pieces inside the band |x - cols[c]| <= half_tx are visited in time order
    (streamed, never stored), and each row in a piece's y range grown by tol_y that is
    not yet hit gets the time of first passage (linear in the piece). A union-find
    "next unhit row" keeps the work per piece proportional to the rows it hits, so time
    is O(columns x samples + points) and memory O(points). Same arithmetic as the padded
    per-segment event tables it replaces (tested bit for bit with ``eps_x = eps_y = 0``).
    ``eps_x``/``eps_y`` (length) let a piece that reaches a band or a row to within
    rounding count as touching it (the equality cases at the edges of U), the same on
    every edge.
    """
    nseg = t.shape[0] - 1
    ncol = cols.shape[0]
    out = np.full(rows.shape[0], np.inf)
    width = 0
    for c in range(ncol):
        width = max(width, ptr[c + 1] - ptr[c])
    nxt = np.empty(width + 1, dtype=np.int64)
    for c in range(ncol):
        base = ptr[c]
        nrow = ptr[c + 1] - base
        if nrow == 0:
            continue
        crow = rows[base:base + nrow]
        lo = cols[c] - half_tx
        hi = cols[c] + half_tx
        for r in range(nrow + 1):
            nxt[r] = r
        remaining = nrow
        for s in range(nseg):
            xa = x[s]
            xb = x[s + 1]
            if max(xa, xb) < lo - eps_x or min(xa, xb) > hi + eps_x:
                continue
            dx = xb - xa
            if dx == 0.0:
                s0 = 0.0
                s1 = 1.0
            else:
                a = (lo - xa) / dx
                b = (hi - xa) / dx
                if a > b:
                    a, b = b, a
                s0 = max(a, 0.0)
                s1 = min(b, 1.0)
            if s0 > s1:
                if eps_x == 0.0:
                    continue
                # touches the band only within eps_x: at the nearer end of the segment
                s0 = 1.0 if s0 >= 1.0 else 0.0
                s1 = s0
            dt = t[s + 1] - t[s]
            dy = y[s + 1] - y[s]
            t0 = t[s] + s0 * dt
            t1 = t[s] + s1 * dt
            y0 = y[s] + s0 * dy
            y1 = y[s] + s1 * dy
            ylo = min(y0, y1) - tol_y
            yhi = max(y0, y1) + tol_y
            r = _next_free(nxt, np.searchsorted(crow, ylo - eps_y))
            while r < nrow and crow[r] <= yhi + eps_y:
                frac = row_reach_fraction(y0, y1, crow[r], tol_y)
                out[base + r] = t0 + frac * (t1 - t0)
                nxt[r] = r + 1
                remaining -= 1
                r = _next_free(nxt, r + 1)
            if remaining == 0:
                break
    return out
