"""The claims vocabulary: named rules, one column layout, no silent verdicts."""

import math

import pytest

from pegvib_opt.claims import COLUMNS, ClaimsTable, verdict_paper_precision, verdict_relative


def test_paper_precision_rule_at_the_rounding_edge():
    assert verdict_paper_precision(4.5, 1, 4.5499) == "reproduced"
    assert verdict_paper_precision(4.5, 1, 4.56) == "close"  # 1.3 % off
    assert verdict_paper_precision(4.5, 1, 4.8) == "differs"
    assert verdict_paper_precision(4.71, 2, math.inf) == "differs"


def test_relative_rule():
    assert verdict_relative(65.0, 66.0, 0.15) == "reproduced"
    assert verdict_relative(115.0, 181.0, 0.15) == "differs"
    assert verdict_relative(1.0, math.nan, 0.5) == "differs"


def test_table_has_one_layout_and_numeric_columns():
    t = ClaimsTable()
    t.number("sweep time", paper_value=4.71, our_value=math.inf, unit="s", decimals=2)
    t.number("peak-to-valley", paper_value=65.0, our_value=66.0, unit="N", tol=0.15)
    t.qualitative("Pn linear in e", verdict="holds at the nominal point, not in general",
                  reason="evidence")
    t.restated("h_t limit", kind="input", reason="280 N over the input stiffness")
    df = t.frame()
    assert tuple(df.columns) == COLUMNS
    assert list(df.verdict) == ["differs", "reproduced",
                                "holds at the nominal point, not in general", "input"]
    assert list(df.rule) == ["paper_precision", "relative(15%)", "qualitative", "input"]
    assert df.our_value.isna()[0] and df.ours[0] == "not covered"
    assert df.our_value[1] == 66.0 and df.unit[1] == "N"


def test_bad_uses_are_errors():
    t = ClaimsTable()
    with pytest.raises(ValueError):
        t.number("x", paper_value=1, our_value=1, unit="s")  # no rule given
    with pytest.raises(ValueError):
        t.qualitative("x", verdict="reproduced", reason="")
    with pytest.raises(ValueError):
        t.restated("x", kind="reproduced", reason="")


def test_with_sensitivity_marks_a_verdict_that_moves_with_the_setting_unstable():
    from pegvib_opt.claims import NO_SETTING, with_sensitivity

    def table(step, best_k):
        t = ClaimsTable()
        t.number("T2 side", paper_value=3.18, our_value=3.182, unit="mm", decimals=2)
        t.qualitative("best k in 1.18-1.195", verdict="holds" if 1.18 <= best_k <= 1.195
                      else "contradicted", our_value=best_k, reason="grid",
                      setting=f"grid Δk = {step:g}")
        t.number("sweep time", paper_value=4.71, our_value=4.712, unit="s", decimals=2,
                 setting=f"grid Δk = {step:g}")
        return t.frame(with_settings=True)

    out = with_sensitivity(table(0.005, 1.185), table(0.0025, 1.1725))
    assert tuple(out.columns) == COLUMNS
    assert out.sensitivity[0] == NO_SETTING and out.verdict[0] == "reproduced"
    assert out.verdict[1] == "unstable"
    assert "holds at grid Δk = 0.005, contradicted at grid Δk = 0.0025" in out.reason[1]
    assert "1.185" in out.sensitivity[1] and "1.1725" in out.sensitivity[1]
    assert out.verdict[2] == "reproduced"  # same verdict at both: stays
    assert out.sensitivity[2].startswith("at grid Δk = 0.005: 4.712 s (reproduced); at grid")
    with pytest.raises(ValueError):
        with_sensitivity(table(0.005, 1.185)[list(COLUMNS)], table(0.0025, 1.18))
    # without a finer table the setting is still recorded, and said not computed
    plain = ClaimsTable()
    plain.number("x", paper_value=1.0, our_value=1.0, unit="", decimals=0, setting="dt 1 ms")
    assert plain.frame().sensitivity[0] == "at dt 1 ms; finer setting not computed"
