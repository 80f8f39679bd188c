"""The co-design under the other impact law (issue 26 point 4): the re-evaluation
against an independent evaluation under Stronge's law, the front flags, the summary."""

import math

import numpy as np
import pandas as pd
import pytest

from pegvib_opt.codesign.law import law_comparison, law_summary, other_law
from pegvib_opt.codesign.problem import CoDesignProblem, evaluate_design, paper_design

P = CoDesignProblem(n_phi=8)


def _row(problem, d):
    r = evaluate_design(problem, d).to_row()
    return r


def test_other_law_swaps_the_law_only():
    o = other_law(P)
    assert (P.cond.impact_law, o.cond.impact_law) == ("paper", "stronge")
    assert other_law(o).cond.impact_law == "paper"
    assert o.cond.e == P.cond.e and o.cond.mu == P.cond.mu and o.n_phi == P.n_phi


def test_re_evaluation_equals_an_independent_stronge_evaluation():
    """Each re-evaluated row's Stronge-law Pn and γ equal evaluate_design under Stronge
    of the same design; the paper-law columns are the row's; the time is unchanged."""
    from dataclasses import replace

    d1 = paper_design()
    d2 = replace(d1, k=0.9, omega_rad_s=3.0)
    rows = [("a", _row(P, d1)), ("b", _row(P, d2))]
    df = law_comparison(P, pd.DataFrame(), rows, n_points=0, polish_nm_evals=0)
    assert list(df.role) == ["a", "b"]
    S = other_law(P)
    for (_, r), d, (_, x) in zip(rows, (d1, d2), df.iterrows(), strict=True):
        s = evaluate_design(S, d)
        assert x.worst_Pn_Ns_stronge == pytest.approx(s.impact.worst_Pn_Ns, rel=1e-12)
        assert x.worst_gamma_deg_stronge == pytest.approx(s.impact.worst_gamma_rad * 180 / math.pi,
                                                          rel=1e-12)
        assert x.worst_Pn_Ns_paper == r["worst_Pn_Ns"]
        assert x.worst_Pn_Ns_change_rel == pytest.approx(
            s.impact.worst_Pn_Ns / r["worst_Pn_Ns"] - 1, rel=1e-12)
        assert x.feasible_stronge == s.feasible
    summ = law_summary(df, "paper", "stronge")
    assert summ["n"] == 2
    assert summ["n_lose_feasibility"] == int((df.feasible_paper & ~df.feasible_stronge).sum())


def test_front_flags_are_nondominated_sets_of_the_feasible_rows():
    from dataclasses import replace

    ds = [replace(paper_design(), k=k, omega_rad_s=om) for k, om in ((1.1, 4.0), (0.8, 2.0),
                                                                    (1.3, 6.0))]
    rows = [(f"d{i}", _row(P, d)) for i, d in enumerate(ds)]
    df = law_comparison(P, pd.DataFrame(), rows, n_points=0, polish_nm_evals=0)
    cols = list(P.objective_columns)
    for law in ("paper", "stronge"):
        F = np.column_stack([df[cols[0]]] + [df[f"{c}_{law}"] for c in ("worst_Pn_Ns",
                                                                      "worst_gamma_deg")])
        ok = df[f"feasible_{law}"].to_numpy(bool)
        for i in range(len(df)):
            dom = ok & np.all(F <= F[i], axis=1) & np.any(F < F[i], axis=1)
            assert bool(df[f"on_front_{law}"].iloc[i]) == (bool(ok[i]) and not dom.any())
