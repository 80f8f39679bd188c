"""Adaptive partition of U into square-ish cells for guaranteed brackets to a stated
precision (private; used by :mod:`.coverage`).

Every cell C (centre z, sides h_x × h_y) carries three exact first-hit times:

* ``lower`` = F of z for the box grown by h/2: the first time T touches C, i.e. min_C F;
* ``upper`` = F of z for the box shrunk by h/2: the first time T contains C, ≥ max_C F;
* ``centre`` = F(z) itself (z is a point of U).

So the covered fraction C(t) of U lies between Σ_{upper ≤ t} w and Σ_{lower ≤ t} w (w the
cells' area shares), and the time t_q to cover a fraction q between the weighted
q-quantiles of ``lower`` and ``upper`` (for q = 1 also above the largest F of any point
evaluated). A cell can move a bracket [lo, hi] only if its interval straddles it
(lower < hi and upper > lo); those cells, and only those, are split in four (children
have lower ≥ the parent's, upper ≤ the parent's, so the bracket only tightens) until
every bracket meets ``max(atol, rtol × midpoint)`` in width, or the work budget (cells
evaluated, plus for a polyline the scan of each distinct column) or the finest level
ends it; the stop is reported in words.

Horizon: a cell split while every pending bracket has a finite upper end hi only needs its
times up to hi (a time beyond it can move no quantile that is ≤ hi, and refining never
raises hi), so with ``truncate`` its fields are computed up to the largest pending hi
(the work of a Lissajous column is proportional to the horizon); a time beyond it reads
``inf``; such a cell keeps its parent's full-horizon times for the covered fractions at
t_max (the parent's lower ≤ the child's, its upper ≥ the child's), which stay guaranteed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

#: finest level (cell side = initial side / 2**MAX_LEVEL): below it the cells are at the
#: scale of the edge slack and rounding, where further splitting decides nothing
MAX_LEVEL = 20


class SortedWeights:
    """Values sorted once with their cumulative weights, for any number of quantiles."""

    def __init__(self, values: np.ndarray, weights: np.ndarray, total: float) -> None:
        order = np.argsort(values, kind="stable")
        self.v = values[order]
        self.cw = np.cumsum(weights[order])
        self.total = total

    def quantile(self, q: float) -> float:
        """Smallest value v with weight(values ≤ v) ≥ q × total (tolerance 1e-9 cell)."""
        i = int(np.searchsorted(self.cw, q * self.total - 1e-9, side="left"))
        return float(self.v[min(i, self.v.size - 1)])

    def weight_at_most(self, t: float) -> float:
        i = int(np.searchsorted(self.v, t, side="right"))
        return float(self.cw[i - 1]) if i > 0 else 0.0


def weighted_quantile(values: np.ndarray, weights: np.ndarray, total: float, q: float,
                      floor: float = -math.inf) -> float:
    """``SortedWeights(values, weights, total).quantile(q)``, knowing it is ≥ ``floor``,
    without sorting every value: the values below a floor (``floor`` itself, else the
    largest of three pivots found by one partial sort that leaves weight < q × total
    below it) are counted, not sorted; only the values above it are (the same reduction
    as a known floor; all values are sorted when no pivot qualifies)."""
    thr = q * total - 1e-9
    n = values.size
    floors = [floor] if math.isfinite(floor) else []
    if n > 2048 and not floors:
        ks = [n - m for m in (64, 512, 4096) if n - m > 0]
        part = np.partition(values, ks)
        floors = [float(part[k]) for k in ks]
    for f in floors:
        below = values < f
        base = float(np.sum(weights[below]))
        if base < thr and not below.all():
            keep = ~below
            return SortedWeights(values[keep], weights[keep], total).quantile(q - base / total)
    return SortedWeights(values, weights, total).quantile(q)


def _children_sorted(pi: np.ndarray, pj: np.ndarray, ny: int):
    """The four children (2i + a, 2j + b) of the cells (pi, pj) (``ny`` rows at their
    level), sorted by column then row: the parents are sorted (a sort of n keys, not 4n),
    and each parent column i gives child columns 2i and 2i + 1 in its parents' row order."""
    order = np.argsort(pi * ny + pj, kind="stable")
    pi, pj = pi[order], pj[order]
    parent = np.empty(4 * pi.size, dtype=np.int64)
    n = pi.size
    start = np.flatnonzero(np.diff(pi, prepend=-1))
    size = np.diff(np.append(start, n))
    grp = np.repeat(np.arange(start.size), size)
    r = np.arange(n) - start[grp]  # rank within the parent column
    base = 4 * start[grp]
    ci = np.empty(4 * n, dtype=np.int64)
    cj = np.empty(4 * n, dtype=np.int64)
    for col, off in ((0, 0), (1, 2 * size[grp])):
        for b in (0, 1):
            pos = base + off + 2 * r + b
            ci[pos] = 2 * pi + col
            cj[pos] = 2 * pj + b
            parent[pos] = order
    return ci, cj, parent


def precise(lo: float, hi: float, rtol: float, atol: float) -> bool:
    """Whether the bracket [lo, hi] meets the precision: equal ends (also both ``inf``) or
    a finite width ≤ max(atol, rtol × midpoint)."""
    if lo == hi:
        return True
    if not math.isfinite(hi) or not math.isfinite(lo):
        return False
    return hi - lo <= max(atol, rtol * 0.5 * (lo + hi))


class Partition:
    """Leaf cells of U = [x0, x1] × [y0, y1], level-0 grid n0x × n0y; ``field(cols, ptr,
    rows, grow_m)`` gives the exact first-hit times (s) at the points (cols[c],
    rows[ptr[c]:ptr[c+1]]) for the box half-widths grown by ``grow_m`` up to the time
    ``horizon`` (s, ``inf`` beyond)."""

    def __init__(self, field: Callable, bounds: tuple[float, float, float, float], n0x: int,
                 n0y: int, t_max: float, column_cost: float = 0.0) -> None:
        self.field = field
        #: work (in cells) of each distinct column evaluated, beyond its cells (a polyline
        #: is scanned once per column: its segments / 32 cells' worth)
        self.column_cost = column_cost
        self.t_max = t_max
        self.x0, self.x1, self.y0, self.y1 = bounds
        self.n0x, self.n0y = n0x, n0y
        self.total = float(n0x * n0y)
        self.work = 0
        ii, jj = np.meshgrid(np.arange(n0x), np.arange(n0y), indexing="ij")
        lv = np.zeros(n0x * n0y, dtype=np.int64)
        self.level, self.i, self.j = lv, ii.ravel().astype(np.int64), jj.ravel().astype(np.int64)
        self.centre_max = -math.inf
        self.lower, self.upper, self.centre = self._evaluate(0, self.i, self.j, t_max, True)
        self.weights = np.ones(lv.size)
        # times for the fractions at t_max, valid bounds whatever the split horizons
        self.lower_full, self.upper_full = self.lower, self.upper
        self.max_level = 0
        self._prev: dict[float, tuple[float, float]] = {}

    # -- geometry ---------------------------------------------------------------------------
    def side(self, level: int) -> tuple[float, float]:
        return ((self.x1 - self.x0) / (self.n0x << level),
                (self.y1 - self.y0) / (self.n0y << level))

    def _centres(self, level: int, i: np.ndarray, j: np.ndarray):
        # mirror-symmetric about the middle of U, as the coverage module's grid
        nx, ny = self.n0x << level, self.n0y << level
        hx, hy = self.side(level)
        return (0.5 * (self.x0 + self.x1) + (i - 0.5 * (nx - 1)) * hx,
                0.5 * (self.y0 + self.y1) + (j - 0.5 * (ny - 1)) * hy)

    def _evaluate(self, level: int, i: np.ndarray, j: np.ndarray, horizon: float,
                  presorted: bool = False):
        order = slice(None) if presorted else np.lexsort((j, i))
        i_s, j_s = i[order], j[order]
        start = np.flatnonzero(np.diff(i_s, prepend=-1))
        ucol = i_s[start]
        ptr = np.append(start, i_s.size).astype(np.int64)
        cols, _ = self._centres(level, ucol, np.zeros(1, dtype=np.int64))
        _, rows = self._centres(level, np.zeros(1, dtype=np.int64), j_s)
        hx, hy = self.side(level)
        out = []
        for grow in ((hx / 2.0, hy / 2.0), (-hx / 2.0, -hy / 2.0), (0.0, 0.0)):
            f = np.empty(i.size)
            f[order] = self.field(cols, ptr, rows, grow, horizon)
            out.append(f)
        self.work += int(i.size) + int(round(self.column_cost * ucol.size))
        lo, up, ce = out
        # F of a centre is a lower bound of sup_U F; beyond the horizon, the horizon is
        fin = ce[np.isfinite(ce)]
        cmax = float(fin.max()) if fin.size else -math.inf
        if fin.size < ce.size:
            cmax = max(cmax, horizon) if horizon < self.t_max else math.inf
        self.centre_max = max(self.centre_max, cmax)
        # rounding aside, min_C F <= F(z) <= max_C F
        return np.minimum(lo, ce), np.maximum(up, ce), ce

    # -- refinement -------------------------------------------------------------------------
    def split(self, sel: np.ndarray, horizon: float) -> None:
        """Replace the selected leaves by their four children (times up to ``horizon``)."""
        keep = ~sel
        new = [(self.level[keep], self.i[keep], self.j[keep], self.lower[keep],
                self.upper[keep], self.centre[keep], self.lower_full[keep],
                self.upper_full[keep])]
        new_w = [self.weights[keep]]
        for lv in np.unique(self.level[sel]):
            m = sel & (self.level == lv)
            ci, cj, par = _children_sorted(self.i[m], self.j[m], self.n0y << int(lv))
            lo, up, ce = self._evaluate(int(lv) + 1, ci, cj, horizon, True)
            lo_f, up_f = lo, up
            if horizon < self.t_max:  # inf may mean "after the horizon": parent's bound
                lo_f = np.where(np.isfinite(lo), lo, self.lower_full[m][par])
                up_f = np.where(np.isfinite(up), up, self.upper_full[m][par])
            new.append((np.full(ci.size, lv + 1, dtype=np.int64), ci, cj, lo, up, ce, lo_f,
                        up_f))
            new_w.append(np.full(ci.size, math.ldexp(1.0, -2 * (int(lv) + 1))))
            self.max_level = max(self.max_level, int(lv) + 1)
        (self.level, self.i, self.j, self.lower, self.upper, self.centre, self.lower_full,
         self.upper_full) = (np.concatenate(parts) for parts in zip(*new, strict=True))
        self.weights = np.concatenate(new_w)

    def fractions_at(self, t: float) -> tuple[float, float]:
        """Guaranteed (lower, upper) covered fraction of U at time t ≤ t_max."""
        w = self.weights
        lo = float(np.sum(w[self.upper_full <= t])) / self.total
        hi = float(np.sum(w[self.lower_full <= t])) / self.total
        return lo, min(hi, 1.0)

    def brackets(self, qs: Sequence[float], point_max: float):
        """{q: (lo, hi)}: weighted quantiles of lower/upper, lo raised to ``point_max``
        (the largest exact F of any point evaluated) for q = 1."""
        out = {}
        for q in qs:
            floor = self._prev.get(q, (-math.inf, math.inf))[0]
            lo = self._quantile(self.lower, q, floor)
            if q >= 1.0:
                lo = max(lo, point_max)
            out[q] = (lo, max(lo, self._quantile(self.upper, q, floor)))
        self._prev = dict(out)
        return out

    def _quantile(self, values: np.ndarray, q: float, floor: float) -> float:
        """Weighted q-quantile of ``values``, knowing it is ≥ ``floor`` (the previous
        lower end: lower ends only rise and upper ends only fall as cells split), so only
        the values ≥ floor are sorted."""
        return weighted_quantile(values, self.weights, self.total, q, floor)

    def refine(self, qs: Sequence[float], *, rtol: float, atol: float, max_work: int,
               point_max: Callable[[], float], truncate: bool = True
               ) -> tuple[dict, bool, str]:
        """Split straddling cells until every bracket of ``qs`` is precise; returns
        (brackets, precision_met, stop reason in words)."""
        while True:
            br = self.brackets(qs, point_max())
            pending = [q for q in qs if not precise(*br[q], rtol, atol)]
            if not pending:
                return br, True, "precision met"
            sel = np.zeros(self.level.size, dtype=bool)
            for q in pending:
                lo, hi = br[q]
                sel |= (self.lower < hi) & (self.upper > lo)
            sel &= self.level < MAX_LEVEL
            n = int(np.count_nonzero(sel))
            if n == 0:
                return br, False, (f"precision not met: no cell left to split at the finest "
                                   f"level ({MAX_LEVEL} halvings)")
            room = (max_work - self.work) // 4
            if room <= 0:
                return br, False, (f"precision not met: work budget max_work = {max_work} "
                                   f"cells reached ({self.work} evaluated)")
            if n > room:  # the coarsest straddling cells first, then the widest intervals
                idx = np.nonzero(sel)[0]
                width = np.minimum(self.upper[idx], 1e300) - self.lower[idx]
                pick = idx[np.lexsort((-width, self.level[idx]))[:room]]
                sel = np.zeros_like(sel)
                sel[pick] = True
            his = [br[q][1] for q in pending]
            horizon = self.t_max
            if truncate and all(math.isfinite(h) for h in his):
                horizon = min(self.t_max, max(his) * (1.0 + 1e-9))
            self.split(sel, horizon)
