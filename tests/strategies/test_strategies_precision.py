"""The strategies' figures to a stated precision (issue 21): ``rtol`` halves the cells
until the median, P95 and coverage brackets are tight, and the bracket still holds."""

import math

from pegvib_opt.geometry import PegHole, Uncertainty
from pegvib_opt.paths import LissajousDesign, RobotLimits, Scene
from pegvib_opt.search.coverage import coverage_time
from pegvib_opt.strategies.evaluate import evaluate_path

PH = PegHole()
T = PH.tolerance_box()
U = Uncertainty.symmetric_mm(5.59)
SC = Scene(U, T, RobotLimits.from_peg_hole(PH))


def test_rtol_tightens_the_figures_brackets_to_the_precision():
    p = LissajousDesign(1.1, 0.0, 4.0, safety_factor=1.05).build(SC)
    coarse = evaluate_path(p, SC, target_fraction=0.99, t_max_s=30.0,
                           resolution_m=T.tx_m / 10)
    fig = evaluate_path(p, SC, target_fraction=0.99, t_max_s=30.0, resolution_m=T.tx_m / 10,
                        rtol=0.01)
    assert fig.resolution_m < coarse.resolution_m
    for b in (fig.median, fig.p95, fig.coverage):
        assert b.lower <= b.estimate <= b.upper
        assert b.upper - b.lower <= 0.01 * 0.5 * (b.upper + b.lower)
    wide = coarse.coverage
    assert wide.upper - wide.lower > 0.01 * 0.5 * (wide.upper + wide.lower)
    # the same quantity as coverage_time's adaptive bracket: the two brackets overlap
    ref = coverage_time(p.path, T, U, t_max_s=30.0, target_fraction=0.99)
    assert ref.precision_met
    assert max(ref.time_lower_s, fig.coverage.lower) <= min(ref.time_s, fig.coverage.upper)
    assert math.isfinite(fig.coverage.upper)
