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
