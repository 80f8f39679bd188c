"""Reference kernels kept as oracles: the implementations the library used before the
on-demand paper kernel and the streamed polyline kernel replaced them (verbatim), and the
first on-demand paper kernel (one libm sine and a union update per crossing), which the
bucketed, rotated one replaced (``paper_on_demand_sines``; the bench's same-run baseline)."""

import numpy as np
from numba import njit

_INF = np.inf


@njit(cache=False)
def earliest_cover(lo, hi, count, target_lo, target_hi):
    """Index of the first interval after which the union of intervals
    ``[lo[0..i], hi[0..i]]`` covers ``[target_lo, target_hi]``; -1 if never.

    Intervals arrive in time order; the union is kept as sorted disjoint pieces.
    """
    if target_lo >= target_hi:
        return 0 if count > 0 else -1
    starts = np.empty(count + 1)
    ends = np.empty(count + 1)
    m = 0
    for i in range(count):
        a = lo[i]
        b = hi[i]
        if b < target_lo or a > target_hi:
            continue
        # find pieces overlapping or touching [a, b]
        j = 0
        while j < m and ends[j] < a:
            j += 1
        k = j
        while k < m and starts[k] <= b:
            if starts[k] < a:
                a = starts[k]
            if ends[k] > b:
                b = ends[k]
            k += 1
        # replace pieces j..k-1 by [a, b]
        removed = k - j
        if removed == 0:
            for q in range(m, j, -1):
                starts[q] = starts[q - 1]
                ends[q] = ends[q - 1]
            m += 1
        elif removed > 1:
            shift = removed - 1
            for q in range(j + 1, m - shift):
                starts[q] = starts[q + shift]
                ends[q] = ends[q + shift]
            m -= shift
        starts[j] = a
        ends[j] = b
        if starts[0] <= target_lo and ends[0] >= target_hi:
            return i
    return -1


@njit(cache=False)
def paper_batch(tau, y_all, line_of, n_lines, half_ty, lo_b, hi_b):
    """Paper criterion for many paths sharing the same crossing times.

    ``tau``: crossing phases sorted per line (concatenated); ``line_of``: offsets
    (n_lines + 1) into ``tau``; ``y_all[p, c]``: y at crossing c for path p. For
    each path, returns the phase at which every line's consecutive gaps (with
    boundary values ``lo_b``, ``hi_b``) are <= 2*half_ty, or inf.
    """
    n_paths = y_all.shape[0]
    out = np.empty(n_paths)
    tl = lo_b + half_ty
    th = hi_b - half_ty
    for p in range(n_paths):
        worst = 0.0
        for li in range(n_lines):
            s = line_of[li]
            e = line_of[li + 1]
            cnt = e - s
            lo = np.empty(cnt)
            hi = np.empty(cnt)
            for c in range(cnt):
                y = y_all[p, s + c]
                lo[c] = y - half_ty
                hi[c] = y + half_ty
            if tl >= th:
                idx_t = 0.0
            else:
                idx = earliest_cover(lo, hi, cnt, tl, th)
                if idx < 0:
                    worst = _INF
                    break
                idx_t = tau[s + idx]
            if idx_t > worst:
                worst = idx_t
        out[p] = worst
    return out


@njit(cache=False)
def first_event_per_point(ev_lo, ev_hi, ev_count, rows):
    """For each column c and row r, the first event j with ev_lo[c, j] <= rows[r] <= ev_hi[c, j]
    (-1 if none)."""
    ncol = ev_lo.shape[0]
    nrow = rows.shape[0]
    out = np.full((ncol, nrow), -1, dtype=np.int64)
    for c in range(ncol):
        n = ev_count[c]
        for r in range(nrow):
            y = rows[r]
            for j in range(n):
                if ev_lo[c, j] <= y and y <= ev_hi[c, j]:
                    out[c, r] = j
                    break
    return out


@njit(cache=False)
def polyline_events(t, x, y, cols, half_tx):
    """Column events of a polyline: for each column c, the pieces of segments
    lying in the band |x - cols[c]| <= half_tx, in time order, as
    (t_start, t_end, y_start, y_end). Returns arrays padded to the max count."""
    nseg = t.shape[0] - 1
    ncol = cols.shape[0]
    counts = np.zeros(ncol, dtype=np.int64)
    xmin = np.minimum(x[:-1], x[1:])
    xmax = np.maximum(x[:-1], x[1:])
    for c in range(ncol):
        lo = cols[c] - half_tx
        hi = cols[c] + half_tx
        n = 0
        for s in range(nseg):
            if xmax[s] >= lo and xmin[s] <= hi:
                n += 1
        counts[c] = n
    nmax = 1
    for c in range(ncol):
        if counts[c] > nmax:
            nmax = counts[c]
    ts = np.zeros((ncol, nmax))
    te = np.zeros((ncol, nmax))
    ys = np.zeros((ncol, nmax))
    ye = np.zeros((ncol, nmax))
    for c in range(ncol):
        lo = cols[c] - half_tx
        hi = cols[c] + half_tx
        n = 0
        for s in range(nseg):
            if xmax[s] < lo or xmin[s] > hi:
                continue
            x0 = x[s]
            dx = x[s + 1] - x0
            if dx == 0.0:
                s0 = 0.0
                s1 = 1.0
            else:
                a = (lo - x0) / dx
                b = (hi - x0) / dx
                if a > b:
                    a, b = b, a
                s0 = max(a, 0.0)
                s1 = min(b, 1.0)
            if s0 > s1:
                continue
            dt = t[s + 1] - t[s]
            dy = y[s + 1] - y[s]
            ts[c, n] = t[s] + s0 * dt
            te[c, n] = t[s] + s1 * dt
            ys[c, n] = y[s] + s0 * dy
            ye[c, n] = y[s] + s1 * dy
            n += 1
        counts[c] = n
    return ts, te, ys, ye, counts




def sampled_first_hit(t, x, y, cols, rows, tol_x, tol_y):
    """The previous ``coverage._sampled_first_hit`` after the t_max cut (padded events)."""
    ts, te, ys, ye, counts = polyline_events(t, x, y, cols, tol_x)
    lo = np.minimum(ys, ye) - tol_y
    hi = np.maximum(ys, ye) + tol_y
    idx = first_event_per_point(lo, hi, counts, rows)
    ci, ri = np.nonzero(idx >= 0)
    ev = idx[ci, ri]
    py = rows[ri]
    y0, y1 = ys[ci, ev], ye[ci, ev]
    t0, t1 = ts[ci, ev], te[ci, ev]
    target = np.where(y0 < py - tol_y, py - tol_y, np.where(y0 > py + tol_y, py + tol_y, y0))
    dy = y1 - y0
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.where(dy != 0.0, (target - y0) / dy, 0.0)
    out = np.full(idx.shape, np.inf)
    out[ci, ri] = t0 + np.clip(frac, 0.0, 1.0) * (t1 - t0)
    return out


@njit(cache=False)
def cover_line_sines(tau, s, e, k, theta, b, half_ty, tl, th, starts, ends):
    """Phase of the crossing of one line (crossings ``tau[s:e]``, time order) after which
    the intervals [y - half_ty, y + half_ty], y = b sin(k tau + theta) computed crossing by
    crossing, cover [tl, th]; inf if they never do. Same arithmetic and the same union
    update as :func:`earliest_cover`, stopped at the covering crossing; ``starts``/``ends``
    are scratch of size >= e - s + 1 (the union's pieces)."""
    m = 0
    for c in range(s, e):
        y = b * np.sin(k * tau[c] + theta)
        a = y - half_ty
        bb = y + half_ty
        if bb < tl or a > th:
            continue
        j = 0
        while j < m and ends[j] < a:
            j += 1
        q = j
        while q < m and starts[q] <= bb:
            if starts[q] < a:
                a = starts[q]
            if ends[q] > bb:
                bb = ends[q]
            q += 1
        removed = q - j
        if removed == 0:
            for r in range(m, j, -1):
                starts[r] = starts[r - 1]
                ends[r] = ends[r - 1]
            m += 1
        elif removed > 1:
            shift = removed - 1
            for r in range(j + 1, m - shift):
                starts[r] = starts[r + shift]
                ends[r] = ends[r + shift]
            m -= shift
        starts[j] = a
        ends[j] = bb
        if starts[0] <= tl and ends[0] >= th:
            return tau[c]
    return _INF


@njit(cache=False)
def paper_on_demand_sines(tau, line_of, n_lines, k_arr, theta_arr, b, half_ty, lo_b, hi_b):
    """Paper criterion for many (k, θ) sharing the crossing phases ``tau`` (sorted per
    line, offsets ``line_of``): y is computed at each crossing when it is needed and
    each line stops at its covering crossing, so the cost does not grow with t_max once
    the path covers, and memory per evaluation is O(1) (one scratch buffer reused).
    Gives the same phases as the full-matrix kernel it replaced (the answer is a crossing phase; tested
    bit for bit); an uncovered line ends the evaluation (inf)."""
    n = k_arr.shape[0]
    out = np.empty(n)
    tl = lo_b + half_ty
    th = hi_b - half_ty
    longest = 0
    for li in range(n_lines):
        if line_of[li + 1] - line_of[li] > longest:
            longest = line_of[li + 1] - line_of[li]
    starts = np.empty(longest + 1)
    ends = np.empty(longest + 1)
    for p in range(n):
        if tl >= th:  # the boundary values alone meet the gap test (see sweep.py)
            out[p] = 0.0
            continue
        worst = 0.0
        for li in range(n_lines):
            t = cover_line_sines(tau, line_of[li], line_of[li + 1], k_arr[p],
                                      theta_arr[p], b, half_ty, tl, th, starts, ends)
            if t > worst:
                worst = t
            if worst == _INF:
                break
        out[p] = worst
    return out
