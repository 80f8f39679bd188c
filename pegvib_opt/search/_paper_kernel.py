"""The paper criterion's compiled kernel (numba), batched over (k, θ). Private; imported
back into :mod:`._kernels`, split out only to keep modules short.

Works in the phase variable tau = omega * t (see :mod:`._kernels`).
"""

from __future__ import annotations

import numpy as np

from .._jit import njit

_INF = np.inf


@njit(cache=True)
def _cover_line_on_demand(tau, s, e, k, theta, b, half_ty, tl, th, starts, ends):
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


_PIO2_1 = 1.57079632673412561417e+00  # first 33 bits of pi/2 (fdlibm)
_PIO2_1T = 6.07710050650619224932e-11  # pi/2 - _PIO2_1
_TWO_OVER_PI = 6.36619772367581382433e-01
# Taylor coefficients of sin and cos (to x^15 and x^16: truncation < 5e-17 on |r| <= pi/4,
# (pi/4)^17/17! and (pi/4)^18/18!, far inside SINCOS_ERR)
_S = (-1.0 / 6, 1.0 / 120, -1.0 / 5040, 1.0 / 362880, -1.0 / 39916800, 1.0 / 6227020800,
      -1.0 / 1307674368000)
_C = (-0.5, 1.0 / 24, -1.0 / 720, 1.0 / 40320, -1.0 / 3628800, 1.0 / 479001600,
      -1.0 / 87178291200, 1.0 / 20922789888000)
SINCOS_ERR = 8.0 * 2.0 ** -52  # bound on |error| of _sincos for |x| < 2**20 (with margin)
_MAX_BUCKETS = 512  # more y buckets per line than this (U >> T): sines and unions only


@njit(cache=True, inline="always")
def _sincos(x):
    """(sin x, cos x) to within SINCOS_ERR for |x| < 2**20 (Cody-Waite reduction by pi/2,
    Taylor polynomials): not libm's bits, only for values checked against that bound."""
    n = np.floor(x * _TWO_OVER_PI + 0.5)
    r = (x - n * _PIO2_1) - n * _PIO2_1T
    z = r * r
    ps = _S[6]
    for i in range(5, -1, -1):
        ps = ps * z + _S[i]
    sr = r + r * z * ps
    pc = _C[7]
    for i in range(6, -1, -1):
        pc = pc * z + _C[i]
    cr = 1.0 + z * pc
    q = int(n)
    odd = (q & 1) == 1
    sv = cr if odd else sr
    cv = sr if odd else cr
    sgn_s = -1.0 if (q & 2) else 1.0
    sgn_c = -1.0 if ((q + 1) & 2) else 1.0
    return sgn_s * sv, sgn_c * cv


@njit(cache=True, inline="always")
def _rotate(nf, s_a, c_a, s_b, c_b, cd, sd):
    """One crossing of the rotation recurrence: ``(sin, cos)`` of this crossing's phase
    (``s_a, c_a``) out, the family's next phase rotated by k 2π (``cd, sd``) in; with two
    families (``nf`` = 2) they alternate, so ``s_a`` is always the next one. Returns
    ``(sin now, s_a, c_a, s_b, c_b)``. Scalars only: inlined at no cost (a helper taking
    arrays costs numba a reference count per array and call)."""
    sv = s_a
    cv = c_a
    s_a = sv * cd + cv * sd
    c_a = cv * cd - sv * sd
    if nf > 1:
        s_a, s_b = s_b, s_a
        c_a, c_b = c_b, c_a
    return sv, s_a, c_a, s_b, c_b


@njit(cache=True, inline="always")
def _near(x, y, tol):
    """True when x and y (each known to within tol/4) are too close to order for sure;
    never with tol = 0 (exact values)."""
    return abs(x - y) < tol


@njit(cache=True)
def paper_on_demand(tau, line_of, n_lines, families, dev_tau, seed_from, seed_turn, dev_seed,
                    k_arr, theta_arr, b, half_ty, lo_b, hi_b):
    """Paper criterion for many (k, θ) sharing the crossing phases ``tau`` (sorted per
    line, offsets ``line_of``): y is computed at each crossing when it is needed and
    each line stops at its covering crossing, so the cost does not grow with t_max once
    the path covers, and memory per evaluation is O(1) (scratch buffers reused).

    ``families[li]`` (1 or 2) says that line li's crossings are that many arithmetic
    progressions of step 2 pi (to within ``dev_tau``, phase); such a line gets y by a
    rotation recurrence checked against its error bound (the bucket test below), and is
    rerun with one sine per crossing (:func:`_cover_line_on_demand`) whenever a
    comparison falls within the bound; ``families[li] = 0`` always uses the sines.
    Gives the same phases as the full-matrix kernel it replaced (the answer is a
    crossing phase; tested bit for bit); an uncovered line ends the evaluation (inf).

    The bucket test of one line, O(1) work per crossing and no sine per crossing. Why it
    is the same answer: the kept intervals [a, b] = [y - h, y + h] (floats) all meet
    [tl, th], so their union contains [tl, th] exactly when, taken in y order (a and b
    are monotone in y), the first has a <= tl, each starts at or before the largest end
    so far, and the largest end reaches th: the union kernel's final test. Points go in
    buckets of y of width ``w`` < 2h (two points of one bucket always chain, so only a
    bucket's smallest a, ``amin``, and largest b, ``bmax``, matter); ``reach`` is the
    largest b of the part chained to tl, ``top`` its highest bucket.

    y: with ``nf`` = 1 or 2 (the crossings are ``nf`` progressions of step 2π, see
    sweep._families), by a rotation by k 2π (``cd``, ``sd``) from each family's first
    crossing; its error after j steps is at most b (err0 + j err_step) + err_abs
    (length), every deciding comparison is checked
    against ``tol``, 4x that (min/max updates need no check: a min of values each within
    the bound is within it; a larger tol is as rigorous), and the line is not ``sure``
    when one falls inside: it is rerun with libm sines. When ``sure``, each comparison
    decided as it would on the exact values, so the covering crossing is the same one.
    With ``nf = 0``, one libm sine per crossing (the union kernel's own y, tolerance 0).

    Seeds and rotation. ``(sp, cp)`` = :func:`_sincos` (k π), each within E = SINCOS_ERR;
    the k 2π rotation is its double angle, ``sd = 2 sp cp``, ``cd = cp² - sp²``, entries
    within 4 E + 3 eps, so one step errs by at most 2 (4 E + 3 eps) + 4 eps (the step's
    own rounding) + 2 eps δ (δ = k 2π's rounding): ``err_step``. Family f of line li
    has seed j = 2 li + f, (sin, cos)(k τ_j + θ): from :func:`_sincos` when
    ``seed_from[j] < 0``, else the seed m = ``seed_from[j]`` (itself from _sincos, m < j)
    turned by ``seed_turn[j]`` k π: the mirror lines of sweep._mirrors, whose first
    crossings are τ_m ± π to within ``dev_seed``. Such a seed errs by at most the
    source's err0 plus one step (2 E + 4 eps + 2 eps k π <= err_step) plus k
    ``dev_seed``: added to err0 for every line (a larger bound is as rigorous). All
    seeds of an evaluation are made before its lines, 5 sines instead of 9 on the
    default case (they were 15 % of the time).

    Where the time goes, and the order of work. The answer is the max over lines, so a
    line only needs its own covering crossing when that is after the max so far,
    ``t_skip``. Its crossings before ``t_skip`` (phase 1) only fill the buckets, a chunk
    at a time with one chain over the buckets after each chunk (the union only grows:
    once it covers, the covering crossing is before ``t_skip`` and the line is done);
    no unpredictable branch per crossing. The crossings after (phase 2) extend
    ``reach`` one at a time from the last chain and stop at the covering one. ``t_skip``
    starts at ``t_lb``, a lower bound of every answer (below), not at 0. Lines with
    the fewest crossings go first (on a Lissajous path the boundary lines x = ±A,
    touched once per period, usually cover last), and a line found uncovered is moved
    to the front for the next evaluations; the answer, a max over lines that stops at
    inf, does not depend on the order. Everything is in this one function: a call, or
    numba's inlining, of a helper taking arrays costs two atomic reference counts per
    array, which were a third of the time."""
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
    two_pi = 2.0 * np.pi
    eps = 2.0 ** -52
    tau_max = 0.0
    for i in range(tau.shape[0]):
        if abs(tau[i]) > tau_max:
            tau_max = abs(tau[i])
    err_abs = 4.0 * eps * (b + half_ty + abs(lo_b) + abs(hi_b))
    # y buckets narrower than 2h by a margin far above rounding, spanning the kept y
    w = 2.0 * half_ty * (1.0 - 1e-6)
    inv_w = 1.0 / w
    y_ref = tl - half_ty - 1e-3 * w
    span = (th + half_ty + 1e-3 * w - y_ref) * inv_w
    nb = int(np.floor(span)) + 1 if span < _MAX_BUCKETS else 0  # 0: sines and unions only
    amin = np.empty(max(nb, 1))
    bmax = np.empty(max(nb, 1))
    # one chain (nb steps and a few unpredictable branches) per chunk of crossings; a
    # line covered before t_skip reads half a chunk too many on average: 8 is the best
    # measured for a few buckets
    chunk = max(2 * nb, 8)
    # the seeds (see above): which are made, and from what (a source not itself made by
    # _sincos, e.g. families given as 0, makes its seed use _sincos instead)
    n_seed = 2 * n_lines
    seed_on = np.zeros(n_seed, dtype=np.bool_)
    seed_tau = np.zeros(n_seed)
    for li in range(n_lines):
        for f in range(min(families[li], line_of[li + 1] - line_of[li], 2)):
            seed_on[2 * li + f] = True
            seed_tau[2 * li + f] = tau[line_of[li] + f]
    src = np.full(n_seed, -1, dtype=np.int64)
    for j in range(n_seed):
        m = seed_from[j]
        if seed_on[j] and 0 <= m < j and seed_on[m] and seed_from[m] < 0:
            src[j] = m
    seed_s = np.zeros(n_seed)
    seed_c = np.zeros(n_seed)
    order = np.argsort(line_of[1:n_lines + 1] - line_of[:n_lines], kind="mergesort")
    # no line covers before its m-th crossing: m intervals, each at most len_max long
    # (2h and the rounding of y -/+ h), are needed for th - tl; so the answer is at least
    # t_lb and crossings before it need no test (phase 1 from the first line on)
    t_lb = 0.0
    if tl < th:
        len_max = 2.0 * half_ty + 4.0 * eps * (b + half_ty)
        m_min = int(np.ceil((th - tl) / len_max * (1.0 - 1e-9)))
        for li in range(n_lines):
            if m_min >= 1 and line_of[li + 1] - line_of[li] >= m_min:
                t_lb = max(t_lb, tau[line_of[li] + m_min - 1])
    for p in range(n):
        if tl >= th:  # the boundary values alone meet the gap test (see sweep.py)
            out[p] = 0.0
            continue
        k = k_arr[p]
        theta = theta_arr[p]
        delta = k * two_pi
        sp, cp = _sincos(k * np.pi)
        sd = 2.0 * sp * cp
        cd = cp * cp - sp * sp
        # error of the seeds and of the rotation (_sincos, double angle, mirror turn),
        # angle rounding, tau's deviation from exact progressions: see above
        err_step = 8.0 * SINCOS_ERR + 10.0 * eps + 2.0 * eps * delta
        err0 = (SINCOS_ERR + k * (dev_tau + dev_seed) + 4.0 * eps * (k * tau_max + abs(theta) + 1.0)
                + err_step)
        rotate = k * tau_max + abs(theta) + delta < 1e6  # _sincos's range
        if rotate and nb > 0:
            for j in range(n_seed):
                m = src[j]
                if m >= 0:  # turned by +-k pi from its mirror's (made before: m < j)
                    spm = seed_turn[j] * sp
                    seed_s[j] = seed_s[m] * cp + seed_c[m] * spm
                    seed_c[j] = seed_c[m] * cp - seed_s[m] * spm
                elif seed_on[j]:
                    seed_s[j], seed_c[j] = _sincos(k * seed_tau[j] + theta)
        # the max over the lines so far, t_skip of the next line: t_lb at first (the
        # line that sets t_lb covers at or after it, so the max is a line's phase)
        worst = t_lb
        for i in range(n_lines):
            li = order[i]
            s = line_of[li]
            e = line_of[li + 1]
            nf = families[li] if rotate else 0
            t = _INF
            sure = nb > 0
            if sure:  # the bucket test (see above): t, and sure = no comparison too close
                for j in range(nb):
                    amin[j] = _INF
                    bmax[j] = -_INF
                s_a = c_a = s_b = c_b = 0.0  # (sin, cos) of the next crossing, families 0, 1
                if nf > 0 and s < e:
                    s_a = seed_s[2 * li]
                    c_a = seed_c[2 * li]
                if nf > 1 and s + 1 < e:
                    s_b = seed_s[2 * li + 1]
                    c_b = seed_c[2 * li + 1]
                reach = tl  # tl itself while nothing is chained
                top = -1
                done = False
                tol = 0.0
                c = s
                while c < e and tau[c] < worst:  # phase 1, a chunk at a time
                    c_end = min(c + chunk, e)
                    if nf > 0:  # the bound at the chunk's last crossing, the largest
                        tol = 4.0 * (b * (err0 + (c_end - 1 - s) * err_step) + err_abs)
                    lo_cut = tl + tol
                    hi_cut = th - tol
                    while c < c_end and tau[c] < worst:
                        if nf > 0:
                            sv, s_a, c_a, s_b, c_b = _rotate(nf, s_a, c_a, s_b, c_b, cd, sd)
                            y = b * sv
                        else:
                            y = b * np.sin(k * tau[c] + theta)
                        c += 1
                        a = y - half_ty
                        bb = y + half_ty
                        if bb < lo_cut or a > hi_cut:  # rare: outside [tl, th] or near its ends
                            if _near(bb, tl, tol) or _near(a, th, tol):
                                sure = False
                                break
                            if bb < tl or a > th:
                                continue
                        q = int(np.floor((y - y_ref) * inv_w))
                        if q < 0 or q >= nb:
                            sure = False
                            break
                        amin[q] = min(amin[q], a)
                        bmax[q] = max(bmax[q], bb)
                    if not sure:
                        break
                    reach = tl  # the chain of the buckets as they are
                    top = -1
                    for j in range(nb):
                        aj = amin[j]
                        if aj != _INF:  # an empty bucket is skipped
                            if _near(aj, reach, tol):
                                sure = False
                                break
                            if aj > reach:
                                break
                            reach = max(reach, bmax[j])
                            top = j
                    if not sure or _near(reach, th, tol):
                        sure = False
                        break
                    if reach >= th:  # covered before t_skip: any t <= worst will do
                        t = tau[c - 1]
                        done = True
                        break
                while sure and not done and c < e:  # phase 2, crossing by crossing
                    if nf > 0:
                        sv, s_a, c_a, s_b, c_b = _rotate(nf, s_a, c_a, s_b, c_b, cd, sd)
                        y = b * sv
                        tol = 4.0 * (b * (err0 + (c - s) * err_step) + err_abs)  # c - s >= j
                    else:
                        y = b * np.sin(k * tau[c] + theta)
                    c += 1
                    a = y - half_ty
                    bb = y + half_ty
                    if bb < tl + tol or a > th - tol:
                        if _near(bb, tl, tol) or _near(a, th, tol):
                            sure = False
                            break
                        if bb < tl or a > th:
                            continue
                    q = int(np.floor((y - y_ref) * inv_w))
                    if q < 0 or q >= nb:
                        sure = False
                        break
                    amin[q] = min(amin[q], a)
                    bmax[q] = max(bmax[q], bb)
                    if a > reach - tol:
                        if a > reach + tol:
                            continue  # not (yet) connected to the part chained to tl
                        sure = False
                        break
                    reach = max(reach, bmax[q])  # the whole bucket chains with this point
                    if q > top:
                        top = q
                    j = top + 1
                    while j < nb:  # absorb the next buckets while they chain (skip empty)
                        aj = amin[j]
                        if aj != _INF:
                            if _near(aj, reach, tol):
                                sure = False
                                break
                            if aj > reach:
                                break
                            reach = max(reach, bmax[j])
                            top = j
                        j += 1
                    if not sure or _near(reach, th, tol):
                        sure = False
                        break
                    if reach >= th:
                        t = tau[c - 1]
                        break
            if not sure:
                t = _cover_line_on_demand(tau, s, e, k, theta, b, half_ty, tl, th, starts,
                                          ends)
            if t > worst:
                worst = t
            if worst == _INF:
                for r in range(i, 0, -1):  # move li to the front
                    order[r] = order[r - 1]
                order[0] = li
                break
        out[p] = worst
    return out
