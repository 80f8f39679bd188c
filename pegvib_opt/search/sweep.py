"""The paper's sweep-time algorithm (Section 3.5, Figs 3.6–3.7).

Reading of the ambiguous text (stated once, used everywhere)
------------------------------------------------------------
The rectangle 2A × 2B swept by the path centre is cut by vertical lines x_i,
i = 0..n. The paper says n = int[2A/Tx] + 2 when 2A/Tx is not an integer and
int[2A/Tx] + 1 when it is. Both cases are one rule, n = ceil(2A/Tx) + 1, if the
lines are laid out **centred**: the two boundary lines x_0 = −A and x_n = +A,
plus ceil(2A/Tx) interior lines spaced Tx apart and centred on the path centre,
so that the two boundary rectangles have equal widths ≤ Tx (the text's
"two boundary rectangles whose widths are equal to or smaller than Tx").
That is ``layout="centered"``, the default. ``layout="aligned"`` is the other
natural reading (lines at −A + i·Tx, plus +A when 2A/Tx is not an integer; it
gives n = int[2A/Tx] + 1 and does not match the printed count).

The boundary values y_{i,0} and y_{i,m+1} ("y_min(x = x_i)", "y_max(x = x_i)")
are read as the bottom and top of U, ∓(B + Ty/2) (``boundary="uncertainty"``,
default). The other reading, the bottom and top of the 2A × 2B rectangle, ∓B
(``boundary="path"``), is degenerate: whenever 2B ≤ Ty (uncertainty/tolerance
ratio ≤ 2) its gap test holds with no crossing at all and the sweep time is 0,
although U is larger than T. Both implementations (closed form and stepping) test the
criterion at t = 0 and return this 0 s alike. Both readings are reported by the study.

The criterion: at time t, for every line, the sorted y values of the path's
crossings of that line so far, together with the two boundary values, have
consecutive gaps ≤ Ty. The paper advances t by Δt; here the crossing times of
x = A sin(ωt) with each line are computed in closed form, so the result is the
exact crossing time at which the criterion first holds (no stepping error).
"Not covered within t_max" is reported as ``covered=False`` and ``time_s = inf``.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..geometry import ToleranceBox, Uncertainty
from ..paths.trajectories import LissajousPath
from . import _kernels

__all__ = [
    "PaperReading",
    "SweepResult",
    "paper_lines",
    "paper_sweep_time",
    "paper_sweep_time_map",
    "paper_sweep_time_stepping",
]

Layout = Literal["centered", "aligned"]
Boundary = Literal["path", "uncertainty"]


@dataclass(frozen=True)
class PaperReading:
    """Which reading of Section 3.5 to use (see the module docstring)."""

    layout: Layout = "centered"
    boundary: Boundary = "uncertainty"

    def __post_init__(self) -> None:
        if self.layout not in ("centered", "aligned"):
            raise ParameterError(f"layout must be 'centered' or 'aligned' (got {self.layout!r})")
        if self.boundary not in ("path", "uncertainty"):
            raise ParameterError(
                f"boundary must be 'path' or 'uncertainty' (got {self.boundary!r})"
            )

    @property
    def label(self) -> str:
        return f"{self.layout}/{self.boundary}"


@dataclass(frozen=True)
class SweepResult:
    """Result of a sweep-time criterion.

    ``time_s``: sweep time (s), ``inf`` when not covered within ``t_max_s``;
    ``covered``: whether it was; ``criterion``: which criterion produced it;
    ``n_lines``: number of lines (paper criterion only).
    """

    time_s: float
    covered: bool
    t_max_s: float
    criterion: str
    n_lines: int = 0


def paper_lines(a_m: float, tx_m: float, layout: Layout = "centered") -> np.ndarray:
    """x_i (m, relative to the path centre) of the paper's lines for amplitude A and tolerance Tx."""
    a = _v.positive("a_m", a_m)
    tx = _v.positive("tx_m", tx_m)
    ratio = 2.0 * a / tx
    near = round(ratio)
    is_int = abs(ratio - near) <= 1e-9 * max(1.0, ratio)
    if layout == "centered":
        n_int = int(near) if is_int else math.ceil(ratio)
        interior = (np.arange(n_int) - (n_int - 1) / 2.0) * tx
        xs = np.concatenate(([-a], interior, [a]))
    elif layout == "aligned":
        n_full = int(near) if is_int else math.floor(ratio)
        xs = -a + np.arange(n_full + 1) * tx
        if not is_int:
            xs = np.concatenate((xs, [a]))
        xs[-1] = a
    else:
        raise ParameterError(f"layout must be 'centered' or 'aligned' (got {layout!r})")
    return np.unique(np.clip(xs, -a, a))


def _crossing_phases(s: float, tau_max: float) -> np.ndarray:
    """Sorted phases tau in [0, tau_max] with sin(tau) = s (s in [-1, 1])."""
    s = min(1.0, max(-1.0, s))
    base = math.asin(s)
    n = int(math.ceil(tau_max / (2 * math.pi))) + 1
    shifts = 2 * math.pi * np.arange(-1, n + 1)
    if abs(abs(s) - 1.0) < 1e-15:
        cands = base + shifts
    else:
        cands = np.concatenate((base + shifts, math.pi - base + shifts))
    cands = cands[(cands >= 0.0) & (cands <= tau_max)]
    return np.sort(cands)


MAX_CROSSING_EVENTS = 10_000_000
"""Work budget of one paper-criterion call: crossing events of all lines up to t_max."""
MAX_STEPS = 100_000_000
"""Work budget of the Δt-stepping reference: time steps up to t_max."""


def _check_common(tolerance: ToleranceBox, t_max_s: float) -> float:
    if not isinstance(tolerance, ToleranceBox):
        raise ParameterError(f"tolerance must be a ToleranceBox (got {type(tolerance).__name__})")
    return _v.positive("t_max_s", t_max_s)


def _check_crossing_budget(path: LissajousPath, tolerance: ToleranceBox, reading: PaperReading,
                           t_max: float) -> None:
    """Refuse up front a request whose crossing events would exceed the budget (each line
    is crossed about twice per x period), so huge ω·t_max never hangs or overflows."""
    n_lines = len(paper_lines(path.a_m, tolerance.tx_m, reading.layout))
    est = n_lines * (2.0 * path.omega_rad_s * t_max / (2.0 * math.pi) + 2.0)
    if not est <= MAX_CROSSING_EVENTS:
        raise ParameterError(
            f"omega_rad_s * t_max_s must be at most {MAX_CROSSING_EVENTS / (n_lines / math.pi):.4g} "
            f"rad for this path (got {path.omega_rad_s:g} rad/s x {t_max:g} s: about {est:.3g} "
            f"crossing events, budget {MAX_CROSSING_EVENTS:.0e}); lower t_max_s or omega_rad_s")


def _boundaries(
    path: LissajousPath, tolerance: ToleranceBox, reading: PaperReading
) -> tuple[float, float]:
    if reading.boundary == "path":
        return -path.b_m, path.b_m
    return -(path.b_m + tolerance.ty_m / 2.0), path.b_m + tolerance.ty_m / 2.0


def _crossings(path: LissajousPath, tolerance: ToleranceBox, reading: PaperReading,
               tau_max: float) -> tuple[np.ndarray, np.ndarray, int]:
    xs = paper_lines(path.a_m, tolerance.tx_m, reading.layout)
    per_line = [_crossing_phases(x / path.a_m, tau_max) for x in xs]
    offsets = np.zeros(len(xs) + 1, dtype=np.int64)
    offsets[1:] = np.cumsum([len(p) for p in per_line])
    tau = np.concatenate(per_line) if per_line else np.zeros(0)
    return tau, offsets, len(xs)


def _families(tau: np.ndarray, offsets: np.ndarray, n_lines: int) -> tuple[np.ndarray, float]:
    """For each line, how many arithmetic progressions of step 2π its crossings form when
    taken every ``nf``-th (1 on the boundary lines, 2 inside: arcsin s and π − arcsin s),
    0 when neither fits to 1e-9; and the largest deviation (phase) from those progressions,
    grown by the rounding of its own measurement. The kernel's rotation recurrence relies
    on it (and checks its own error against it); a 0 line gets one sine per crossing."""
    families = np.zeros(n_lines, dtype=np.int64)
    dev = 0.0
    two_pi = 2.0 * math.pi
    for li in range(n_lines):
        seg = tau[offsets[li]:offsets[li + 1]]
        for nf in (1, 2):
            devs = [np.max(np.abs(seg[f::nf] - (seg[f] + two_pi * np.arange(seg[f::nf].size))),
                           initial=0.0) for f in range(min(nf, seg.size))]
            if all(d <= 1e-9 for d in devs):
                families[li] = nf
                dev = max([dev, *devs])
                break
    tau_max = float(np.max(np.abs(tau), initial=0.0))
    return families, dev + 8.0 * 2.0 ** -52 * (tau_max + two_pi)


def _mirrors(tau: np.ndarray, offsets: np.ndarray, n_lines: int,
             families: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The kernel's seed j = 2 li + f is (sin, cos)(k τ + θ) at the first crossing τ_j of
    family f of line li. Lines come in mirror pairs x_i = -x_j (and x = 0 with itself):
    sin τ = s at τ = arcsin s, π - arcsin s (+ 2π n), so -s at those ± π, and each family's
    first crossing (in [0, 2π)) is another's ± π. For each seed, an earlier one
    (``from`` < j, itself not turned) with τ_j = τ_from + ``turn`` π to 1e-9, or -1; and
    the largest deviation from that, grown by the rounding of its measurement. The kernel
    turns that seed by ± k π instead of a sine (and adds the deviation to its bound)."""
    seed_from = np.full(2 * n_lines, -1, dtype=np.int64)
    seed_turn = np.zeros(2 * n_lines)
    made: list[tuple[float, int]] = []  # (phase, j) of the seeds made by a sine, sorted
    dev = 0.0
    for li in range(n_lines):
        for f in range(min(int(families[li]), int(offsets[li + 1] - offsets[li]), 2)):
            j = 2 * li + f
            tj = float(tau[offsets[li] + f])
            for turn in (1.0, -1.0):
                want = tj - turn * math.pi
                i = bisect.bisect_left(made, (want - 1e-9, -1))
                if i < len(made) and abs(tj - (made[i][0] + turn * math.pi)) <= 1e-9:
                    seed_from[j], seed_turn[j] = made[i][1], turn
                    dev = max(dev, abs(tj - (made[i][0] + turn * math.pi)))
                    break
            else:
                bisect.insort(made, (tj, j))
    tau_max = float(np.max(np.abs(tau), initial=0.0))
    return seed_from, seed_turn, dev + 8.0 * 2.0 ** -52 * (tau_max + 2.0 * math.pi)


def paper_sweep_time_map(
    path: LissajousPath,
    tolerance: ToleranceBox,
    k: np.ndarray,
    theta_rad: np.ndarray,
    *,
    t_max_s: float = 60.0,
    reading: PaperReading | None = None,
) -> np.ndarray:
    """Paper-criterion sweep times (s) for many (k, θ) pairs at once (``inf`` = not covered).

    ``path`` supplies A, B, ω (its own k and θ are ignored); ``k`` and ``theta_rad``
    broadcast together. Crossing times of the x lines do not depend on (k, θ), so
    they are computed once; y is computed at each crossing only when needed and each
    line stops at its covering crossing (cost independent of ``t_max_s`` once covered,
    O(1) memory per evaluation).
    """
    reading = reading or PaperReading()
    t_max = _check_common(tolerance, t_max_s)
    kk = _v.positive_array("k", k)
    th = _v.finite_array("theta_rad", theta_rad)
    kk, th = np.broadcast_arrays(kk, th)
    shape = kk.shape
    if path.a_m == 0.0 and path.b_m == 0.0:
        return np.zeros(shape)  # T already contains U (Eq 3.3 gives A = B = 0): no sweep
    if path.a_m == 0.0 or path.b_m == 0.0:
        raise ParameterError(
            "the paper criterion needs a_m > 0 and b_m > 0 (its lines are undefined for a "
            "single zero amplitude); use coverage_time for such paths"
        )
    _check_crossing_budget(path, tolerance, reading, t_max)
    tau_max = path.omega_rad_s * t_max
    tau, offsets, n_lines = _crossings(path, tolerance, reading, tau_max)
    lo_b, hi_b = _boundaries(path, tolerance, reading)
    families, dev_tau = _families(tau, offsets, n_lines)
    seed_from, seed_turn, dev_seed = _mirrors(tau, offsets, n_lines, families)
    phase = _kernels.paper_on_demand(tau, offsets, n_lines, families, dev_tau, seed_from,
                                     seed_turn, dev_seed,
                                     np.ascontiguousarray(kk.ravel()),
                                     np.ascontiguousarray(th.ravel(), dtype=float), path.b_m,
                                     tolerance.ty_m / 2.0, lo_b, hi_b)
    return (phase / path.omega_rad_s).reshape(shape)


def paper_sweep_time(
    path: LissajousPath,
    tolerance: ToleranceBox,
    uncertainty: Uncertainty | None = None,
    *,
    t_max_s: float = 60.0,
    reading: PaperReading | None = None,
) -> SweepResult:
    """Sweep time of the paper's criterion (Section 3.5) for one Lissajous path.

    ``uncertainty`` is accepted for symmetry with :func:`coverage_time`; the paper's
    criterion uses only A, B (from the path) and Tx, Ty.
    """
    reading = reading or PaperReading()
    t = float(paper_sweep_time_map(path, tolerance, np.array([path.k]),
                                   np.array([path.theta_rad]), t_max_s=t_max_s,
                                   reading=reading)[0])
    n_lines = len(paper_lines(path.a_m, tolerance.tx_m, reading.layout)) if path.a_m > 0 else 0
    return SweepResult(t, math.isfinite(t), float(t_max_s), f"paper[{reading.label}]", n_lines)


def paper_sweep_time_stepping(
    path: LissajousPath,
    tolerance: ToleranceBox,
    *,
    t_max_s: float = 60.0,
    dt_s: float = 1e-3,
    reading: PaperReading | None = None,
) -> SweepResult:
    """Reference implementation of the same algorithm as the paper states it: advance t by
    Δt, detect crossings of each line by a sign change of x − x_i between samples (and, on
    the boundary lines x = ±A, by a turning point of x), take y by linear interpolation,
    and test the gaps after each step that added a crossing. Slow by design: it is the
    baseline of ``make bench`` and a cross-check in the tests (agrees within Δt; the
    criterion is tested at t = 0 too, so the degenerate ``boundary="path"`` case with
    2B ≤ Ty gives 0 s in both).
    """
    reading = reading or PaperReading()
    t_max = _check_common(tolerance, t_max_s)
    dt = _v.positive("dt_s", dt_s)
    if not t_max / dt <= MAX_STEPS:
        raise ParameterError(f"t_max_s / dt_s must be at most {MAX_STEPS:.0e} steps "
                             f"(got {t_max:g} s / {dt:g} s = {t_max / dt:.3g})")
    if path.a_m == 0.0 or path.b_m == 0.0:
        raise ParameterError("the paper criterion needs a_m > 0 and b_m > 0")
    xs = paper_lines(path.a_m, tolerance.tx_m, reading.layout)
    lo_b, hi_b = _boundaries(path, tolerance, reading)
    ty = tolerance.ty_m
    crossings: list[list[float]] = [[] for _ in xs]
    n_steps = int(math.ceil(t_max / dt))
    t_prev = 0.0
    x_prev, y_prev = (float(v) for v in path.position(0.0))
    x_pp = x_prev
    x0 = path.x0_m
    for i, xi in enumerate(xs):  # the start point itself may lie on a line
        if abs(x_prev - (x0 + xi)) <= 1e-12 * path.a_m:
            crossings[i].append(y_prev)
    if all(_gaps_ok(c, lo_b, hi_b, ty) for c in crossings):
        # the test already holds at t = 0 (boundary="path" with 2B <= Ty): the same 0 s
        # as the closed form, which tests the boundary values before any crossing
        return SweepResult(0.0, True, t_max, f"paper-stepping[{reading.label}]", len(xs))
    for step in range(1, n_steps + 1):
        t = step * dt
        x, y = (float(v) for v in path.position(t))
        added = False
        t_event = -math.inf  # latest sample time at which a crossing was recorded this step
        for i, xi in enumerate(xs):
            lx = x0 + xi
            if i in (0, len(xs) - 1):
                # boundary line x = -A or +A: the path only touches it, at a turning
                # point of x (a minimum on the left line, a maximum on the right one)
                d1, d2 = x_prev - x_pp, x - x_prev
                turn = d1 <= 0.0 < d2 if xi < 0 else d1 >= 0.0 > d2
                if step > 1 and turn:
                    crossings[i].append(y_prev)
                    added = True
                    t_event = max(t_event, t_prev)  # the turning point is the previous sample
            elif (x_prev - lx) * (x - lx) < 0.0 or x == lx:
                f = (lx - x_prev) / (x - x_prev) if x != x_prev else 0.0
                crossings[i].append(y_prev + f * (y - y_prev))
                added = True
                t_event = t
        if added and all(_gaps_ok(c, lo_b, hi_b, ty) for c in crossings):
            return SweepResult(t_event, True, t_max, f"paper-stepping[{reading.label}]", len(xs))
        x_pp, x_prev, y_prev, t_prev = x_prev, x, y, t
    return SweepResult(math.inf, False, t_max, f"paper-stepping[{reading.label}]", len(xs))


def _gaps_ok(ys: list[float], lo: float, hi: float, ty: float) -> bool:
    pts = sorted([lo, hi, *ys])
    return all(b - a <= ty for a, b in zip(pts[:-1], pts[1:], strict=True))
