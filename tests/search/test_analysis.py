"""Map analyses of the frequency-ratio study on hand-made maps with known answers."""

import math

import numpy as np
import pytest

from pegvib_opt.errors import ParameterError
from pegvib_opt.search.analysis import (
    best_by_side,
    best_point,
    best_theta_at_best_k,
    closure_time,
    mirror_symmetry,
    near_optimal_k,
    nearest_repeat,
    robust_k_study,
    trials_to_within,
)

INF = math.inf


def test_best_point_skips_uncovered_cells_and_takes_the_first_tie():
    k = np.array([0.8, 1.0, 1.2])
    th = np.array([0.0, 45.0])
    t = np.array([[5.0, 4.0], [INF, INF], [6.0, 4.0]])
    b = best_point(k, th, t)
    assert (b.k, b.theta_deg, b.time_s) == (0.8, 45.0, 4.0)
    assert best_point(k, th, np.full((3, 2), INF)) is None


def test_best_by_side_splits_at_k_equal_one():
    k = np.array([0.8, 0.9, 1.0, 1.1, 1.2])
    th = np.array([0.0])
    t = np.array([[3.0], [2.0], [1.0], [2.5], [INF]])
    sides = best_by_side(k, th, t)
    assert sides["lt"].k == 0.9 and sides["gt"].k == 1.1  # k = 1 itself is on neither side
    assert "gt" not in best_by_side(k, th, np.array([[3.0], [2.0], [1.0], [INF], [INF]]))


def test_near_optimal_k_uses_the_row_minimum_over_theta():
    k = np.array([1.0, 1.1, 1.2, 1.3])
    t = np.array([[10.0, 5.09], [5.0, 9.0], [5.2, 5.3], [INF, INF]])
    assert near_optimal_k(k, t, tol_rel=0.02) == (1.0, 1.1)  # 5.09 <= 5.1, 5.2 > 5.1
    assert near_optimal_k(k, t, tol_rel=0.05) == (1.0, 1.2)
    with pytest.raises(ParameterError, match="covered"):
        near_optimal_k(k, np.full((4, 2), INF))


def test_mirror_symmetry_of_a_symmetric_and_an_asymmetric_map():
    k = np.array([0.9, 1.0, 1.1])
    th = np.array([0.0, 90.0, 180.0])
    sym = np.array([[1.0, 2.0, 1.0], [INF, 3.0, INF], [1.0, 2.0, 1.0]])
    assert mirror_symmetry(k, th, sym) == (1.0, 1.0)
    asym = sym.copy()
    asym[0, 0] = 2.0  # its k-mirror (row 2) and θ-mirror (col 2) now differ by 100 %
    sk, st = mirror_symmetry(k, th, asym)
    assert sk == pytest.approx(7 / 9) and st == pytest.approx(7 / 9)
    sk, st = mirror_symmetry(np.array([0.9, 1.0, 1.2]), np.array([0.0, 90.0, 170.0]), sym)
    assert math.isnan(sk) and math.isnan(st)


def test_best_theta_at_best_k():
    k = np.array([1.0, 1.1])
    th = np.array([0.0, 9.0, 18.0])
    t = np.array([[7.0, 6.0, 8.0], [5.89, 5.11, 5.5]])
    b, at0 = best_theta_at_best_k(k, th, t)
    assert (b.k, b.theta_deg, b.time_s, at0) == (1.1, 9.0, 5.11, 5.89)


def test_closure_time_is_two_pi_q_over_omega():
    assert closure_time(1.5, 4.0) == pytest.approx(2 * math.pi * 2 / 4.0)
    assert closure_time(1.1, 4.0) == pytest.approx(2 * math.pi * 10 / 4.0)
    assert closure_time(2.0, 4.0) == pytest.approx(2 * math.pi / 4.0)
    assert math.isinf(closure_time(math.sqrt(2), 4.0))
    with pytest.raises(ParameterError, match="k"):
        closure_time(0.0, 4.0)


def test_nearest_repeat_ignores_non_repeating_paths():
    assert nearest_repeat([1.5, 2.0, math.sqrt(2)], [3.14, 1.57, INF], 1.58) == (2.0, 1.57)
    assert nearest_repeat([math.sqrt(2)], [INF], 1.0) is None


def test_robust_k_study_selects_ratios_and_k_range():
    k = np.array([0.9, 1.0, 1.1, 1.2])
    ratios = np.array([2.0, 2.5, 3.0])
    # columns: ratio 2 (best 1 at k=0.9), 2.5 (ignored), 3 (best 2 at k=1.2)
    t = np.array([[1.0, 9.0, 8.0], [2.0, 9.0, 4.0], [1.5, 9.0, 3.0], [3.0, 0.1, 2.0]])
    st = robust_k_study(t, k, ratios, [2.0, 3.0], k_range=(1.0, 1.2))
    # within k in [1, 1.2]: bests are 1.5 (ratio 2) and 2 (ratio 3); regrets at k = 1.1:
    # 1.0 and 1.5 -> worst 1.5; at 1.0: 1.33, 2; at 1.2: 2, 1
    assert st.in_range.k_minimax == 1.1 and st.in_range.worst_regret_minimax == 1.5
    assert st.n_ratios == 2
    # over all k: bests 1 and 2; worst regret at 1.1 is max(1.5, 1.5)
    assert st.regret_at(1.1) == pytest.approx(1.5)
    with pytest.raises(ParameterError, match="k_range"):
        robust_k_study(t, k, ratios, [2.0], k_range=(2.0, 3.0))


def test_trials_to_within_counts_until_the_running_best_is_close():
    assert trials_to_within([9.0, 5.0, 4.05, 3.0], 4.0, rel=0.02) == 3
    assert trials_to_within([9.0, 5.0], 4.0) is None  # never: no sentinel number
    assert trials_to_within([], 4.0) is None
    assert trials_to_within([60.0, 60.0], math.inf) is None  # uncovered grid: never "within"


def test_optuna_vs_grid_compares_with_the_grid_best():
    from pegvib_opt.search.analysis import optuna_vs_grid
    from pegvib_opt.search.optuna_search import KThetaOptimum

    k = np.array([1.0, 1.1, 1.2])
    th = np.array([0.0, 90.0])
    grid = np.array([[9.0, 8.0], [4.0, np.inf], [6.0, 7.0]])  # best 4 s at k 1.1, θ 0
    opt = KThetaOptimum(1.12, 0.1, 4.2, 3, "s", 60.0,
                        ((0, 1.0, 0.0, 7.0, "COMPLETE"), (1, 1.12, 0.1, 4.2, "COMPLETE"),
                         (2, 1.13, 0.0, 4.2, "COMPLETE"), (3, 1.1, 0.0, 4.0, "FAIL")))
    row = optuna_vs_grid(opt, k, th, grid, [7.0, 4.2, 4.03])
    assert row["optuna_tie_count"] == 2 and row["grid_tie_count"] == 1
    assert (row["grid_k"], row["grid_theta_deg"], row["grid_time_s"]) == (1.1, 0.0, 4.0)
    assert row["optuna_minus_grid_rel"] == pytest.approx(0.05)
    assert row["trials_to_within_1pct"] == 3 and row["grid_evaluations"] == 6
    none = optuna_vs_grid(opt, k, th, np.full((3, 2), np.inf), [5.0])
    assert none["grid_time_s"] == np.inf and none["trials_to_within_1pct"] is None


def test_tie_set_lists_every_point_at_the_minimum():
    from pegvib_opt.search.analysis import tie_set, tie_sets_by_side

    k = np.array([0.8, 0.9, 1.1, 1.2])
    th = np.array([0.0, 10.0, 20.0])
    t = np.array([[6.0, 5.0, 5.0], [INF, 7.0, 7.0], [5.0, 9.0, 5.0 + 1e-12], [5.05, 8.0, 8.0]])
    ts = tie_set(k, th, t)
    assert ts.count == 4 and ts.time_s == 5.0
    assert ts.k_range == (0.8, 1.1) and ts.theta_range_deg == (0.0, 20.0)
    assert ts.contains(1.1, 0.0) and not ts.contains(0.9) and ts.contains(theta_deg=10.0)
    assert ts.share_in_k_range(1.0, 1.5) == pytest.approx(2 / 4)
    # a stated tolerance widens it: 5.05 is within 1 % of 5
    assert tie_set(k, th, t, rel_tol=0.01).count == 5
    assert tie_set(k, th, t, abs_tol_s=0.1).contains(1.2, 0.0)
    assert tie_set(k, th, np.full((4, 3), INF)) is None
    sides = tie_sets_by_side(k, th, t)
    assert sides["lt"].count == 2 and sides["gt"].count == 2
    assert "4 grid points tied at 5.00 s" in ts.describe()


def test_best_k_rows_judge_on_the_tie_set():
    """θ = 0 ties at the minimum only at the second-best-in-grid-order k: the claim holds
    (one arbitrary best, the first in C order, would have said contradicted)."""
    import pandas as pd

    from pegvib_opt.claims import ClaimsTable
    from pegvib_opt.search.reproduction import KThetaMap, _best_k_rows

    k = np.array([1.10, 1.12, 1.13, 1.185, 1.19])
    th = np.array([0.0, 9.0])
    t = np.array([[7.0, 6.0], [5.9, 5.11], [5.11, 5.11], [6.0, 6.0], [6.0, 6.0]])
    tab = ClaimsTable()
    _best_k_rows(tab, {"fig3_10": KThetaMap(k, th, t)}, 0.01)
    df = pd.DataFrame(tab.rows).set_index("claim")
    row = df.loc["Fig 3.10: θ = 0 gives the smallest sweep time at the best k"]
    assert row.verdict == "holds" and "tie set" in row.reason
    assert row.our_value == 1.13
    assert df.loc["Fig 3.10: best k"].verdict == "contradicted"  # no tie in 1.18-1.195
    t2 = t.copy()
    t2[3, 1] = 5.11  # one tie inside the paper's range, two outside: partly
    tab = ClaimsTable()
    _best_k_rows(tab, {"fig3_10": KThetaMap(k, th, t2)}, 0.01)
    assert pd.DataFrame(tab.rows).set_index("claim").loc["Fig 3.10: best k"].verdict == "partly"
    t3 = np.full_like(t, 9.0)
    t3[3, 0] = t3[4, 1] = 5.0
    tab = ClaimsTable()
    _best_k_rows(tab, {"fig3_10": KThetaMap(k, th, t3)}, 0.01)
    rows = pd.DataFrame(tab.rows).set_index("claim")
    assert rows.loc["Fig 3.10: best k"].verdict == "holds"
    assert rows.loc["Fig 3.10: θ = 0 gives the smallest sweep time at the best k"].verdict \
        == "holds"
