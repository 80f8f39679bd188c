"""One vocabulary for every reproduction and claims table (chapters 2, 3 and 4).

A row compares one statement of the paper with what this project finds. Every
table has the same columns, in this order:

``claim, paper, ours, verdict, rule, reason, paper_value, our_value, unit, sensitivity``

- ``paper`` / ``ours``: the two sides as text, as a reader would quote them;
- ``verdict``: one word of :data:`VERDICTS`;
- ``rule``: the name of the rule that gave the verdict (:class:`Rule`), with its
  parameter where it has one (``"relative(15%)"``);
- ``reason``: the evidence or the explanation;
- ``paper_value`` / ``our_value`` / ``unit``: the numbers where the claim is a
  number (empty otherwise), so a script can compute with the table instead of
  parsing ``paper``/``ours``. An uncovered or undefined value is an empty cell;
  ``ours`` says why.
- ``sensitivity``: for a row that rests on a numerical setting nobody chose on purpose
  (grid step, cell resolution, trials, time step), the setting and our value there, and
  the value and verdict at the next finer setting (half the step, the next finer
  resolution) or, for a count of random trials, at half the count;
  :func:`with_sensitivity` fills it from the same table built at that other setting. A verdict that differs between the two is replaced by ``unstable`` (the two
  verdicts in ``reason``): it is neither reproduced nor contradicted until the setting
  stops mattering. Rows with no such setting (inputs, closed forms) say so.

Rules (named, so a reader can check each verdict):

- ``paper_precision``: *reproduced* if ours rounds to the paper's value at the
  paper's quoted precision (|Δ| ≤ half a unit of its last digit), *close* within
  2 %, else *differs*.
- ``relative(tol)``: *reproduced* within ±tol of the paper's value, else
  *differs* (used for a simulated bench against the physical one).
- ``qualitative``: a statement checked by evidence: *holds*, *partly*,
  *contradicted* (the caller decides and says why in ``reason``).
- ``input``: the row restates an input of the model (a number we put in), so it
  cannot confirm anything: verdict *input*.
- ``model``: the row restates a modelling choice (true by construction): verdict
  *model*.
- ``calibrated``: a model input fitted to the paper's number (it matches by
  construction): verdict *calibrated*.
- ``reference``: our number where the paper states none: verdict *reference*.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import pandas as pd

__all__ = [
    "COLUMNS",
    "NO_SETTING",
    "with_sensitivity",
    "VERDICTS",
    "Rule",
    "ClaimsTable",
    "verdict_paper_precision",
    "verdict_relative",
]

COLUMNS = ("claim", "paper", "ours", "verdict", "rule", "reason",
           "paper_value", "our_value", "unit", "sensitivity")

VERDICTS = ("reproduced", "close", "differs", "holds", "partly", "contradicted",
            "input", "model", "calibrated", "reference", "n/a", "unstable")

#: the sensitivity of a row that rests on no numerical setting
NO_SETTING = "no numerical setting"


class Rule(str, Enum):
    """The named verdict rules (see the module docstring)."""

    PAPER_PRECISION = "paper_precision"
    RELATIVE = "relative"
    QUALITATIVE = "qualitative"
    INPUT = "input"
    MODEL = "model"
    CALIBRATED = "calibrated"
    REFERENCE = "reference"


def verdict_paper_precision(paper: float, decimals: int, ours: float) -> str:
    """``paper_precision`` rule: "reproduced" if ``ours`` rounds to ``paper`` at
    ``decimals`` decimal places, "close" within 2 %, else "differs" (also when
    ``ours`` is not finite)."""
    if not math.isfinite(ours):
        return "differs"
    if abs(ours - paper) <= 0.5 * 10.0 ** (-decimals) + 1e-12:
        return "reproduced"
    return "close" if abs(ours - paper) <= 0.02 * abs(paper) else "differs"


def verdict_relative(paper: float, ours: float, tol: float) -> str:
    """``relative(tol)`` rule: "reproduced" if |ours − paper| ≤ tol·|paper|."""
    if not (math.isfinite(ours) and math.isfinite(paper)):
        return "differs"
    return "reproduced" if abs(ours - paper) <= tol * abs(paper) else "differs"


def _num(x: float | None) -> float | None:
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


@dataclass
class ClaimsTable:
    """Rows collected in order; :meth:`frame` gives the table with :data:`COLUMNS`."""

    rows: list[dict] | None = None

    def __post_init__(self) -> None:
        if self.rows is None:
            self.rows = []

    def _add(self, claim: str, paper: str, ours: str, verdict: str, rule: str, reason: str,
             paper_value: float | None, our_value: float | None, unit: str | None,
             setting: str = "") -> str:
        if verdict.split(" ")[0].rstrip(",") not in VERDICTS:
            raise ValueError(f"verdict must be one of {VERDICTS} (got {verdict!r})")
        self.rows.append({"claim": claim, "paper": str(paper), "ours": str(ours),
                          "verdict": verdict, "rule": rule, "reason": reason,
                          "paper_value": _num(paper_value), "our_value": _num(our_value),
                          "unit": unit or "",
                          "sensitivity": (f"at {setting}; finer setting not computed"
                                          if setting else NO_SETTING),
                          "_setting": setting})
        return verdict

    def number(self, claim: str, *, paper_value: float, our_value: float, unit: str,
               decimals: int | None = None, tol: float | None = None, reason: str = "",
               paper: str | None = None, ours: str | None = None,
               our_decimals: int = 4, setting: str = "") -> str:
        """A numeric claim judged by ``paper_precision`` (give ``decimals``, the
        paper's quoted precision) or ``relative(tol)`` (give ``tol``); returns the
        verdict. ``paper``/``ours`` default to the numbers with the unit; an
        infinite ``our_value`` reads "not covered". ``setting``: the numerical setting
        the value rests on, in words (see :func:`with_sensitivity`)."""
        if (decimals is None) == (tol is None):
            raise ValueError("give exactly one of decimals (paper_precision) or tol (relative)")
        if decimals is not None:
            verdict = verdict_paper_precision(paper_value, decimals, our_value)
            rule = Rule.PAPER_PRECISION.value
        else:
            verdict = verdict_relative(paper_value, our_value, tol)
            rule = f"{Rule.RELATIVE.value}({tol:.0%})"
        u = f" {unit}" if unit else ""
        if paper is None:
            paper = f"{paper_value:g}{u}"
        if ours is None:
            ours = (f"{our_value:.{our_decimals}f}{u}" if math.isfinite(our_value)
                    else "not covered" if math.isinf(our_value) else "undefined")
        return self._add(claim, paper, ours, verdict, rule, reason, paper_value, our_value, unit,
                         setting)

    def qualitative(self, claim: str, *, verdict: str, reason: str, paper: str = "",
                    ours: str = "", paper_value: float | None = None,
                    our_value: float | None = None, unit: str | None = None,
                    setting: str = "") -> str:
        """A statement judged by evidence: the verdict is holds / partly / contradicted,
        or a phrase starting with one of them ("holds at the nominal point, not in
        general"), so the first word is always a :data:`VERDICTS` word."""
        if verdict.split(" ")[0].rstrip(",") not in ("holds", "partly", "contradicted", "n/a"):
            raise ValueError(f"qualitative verdict must be holds/partly/contradicted "
                             f"(got {verdict!r})")
        return self._add(claim, paper, ours, verdict, Rule.QUALITATIVE.value, reason,
                         paper_value, our_value, unit, setting)

    def restated(self, claim: str, *, kind: str, reason: str, paper: str = "", ours: str = "",
                 paper_value: float | None = None, our_value: float | None = None,
                 unit: str | None = None, setting: str = "") -> str:
        """A row that restates an input (``kind="input"``), a modelling choice
        (``"model"``) or a calibration to the paper (``"calibrated"``), or gives our
        number where the paper has none (``"reference"``): it cannot confirm the
        paper, so it is never "reproduced"."""
        if kind not in (Rule.INPUT.value, Rule.MODEL.value, Rule.CALIBRATED.value,
                        Rule.REFERENCE.value):
            raise ValueError(f"kind must be 'input', 'model', 'calibrated' or 'reference' "
                             f"(got {kind!r})")
        return self._add(claim, paper, ours, kind, kind, reason, paper_value, our_value, unit,
                         setting)

    def rest_on(self, setting: str, start: int = 0, stop: int | None = None) -> None:
        """Record ``setting`` as the numerical setting of the rows ``start:stop`` (added
        by code that does not name it row by row)."""
        for r in self.rows[start:stop]:
            r["_setting"] = setting
            r["sensitivity"] = f"at {setting}; finer setting not computed"

    def frame(self, *, with_settings: bool = False) -> pd.DataFrame:
        """The table, columns in :data:`COLUMNS` order (``with_settings``: plus the
        private ``_setting`` column :func:`with_sensitivity` reads)."""
        cols = list(COLUMNS) + (["_setting"] if with_settings else [])
        return pd.DataFrame(self.rows, columns=cols)


def _value_words(row) -> str:
    v = row["our_value"]
    if v is not None and not (isinstance(v, float) and math.isnan(v)):
        return f"{float(v):.6g}{(' ' + row['unit']) if row['unit'] else ''}"
    return "no value"


def with_sensitivity(table: pd.DataFrame, finer: pd.DataFrame) -> pd.DataFrame:
    """The stability of each verdict: ``table`` and ``finer`` are the same claims table
    (:meth:`ClaimsTable.frame` with ``with_settings=True``) built at the study's
    numerical settings and at the next finer ones (half the grid step, the next finer
    resolution, …; for random trials, half their number). For every row of ``table`` that names a setting, the
    ``sensitivity`` column records the setting and our value there and, from the row of
    ``finer`` with the same claim, the finer setting, its value and its verdict; if the
    verdict differs between the two (qualifiers included: "holds" is not "holds at the
    nominal point, not in general") the row's verdict becomes ``unstable`` and
    ``reason`` keeps both. Rows without a setting keep :data:`NO_SETTING`; a row the
    finer table lacks says so. Returns the table with :data:`COLUMNS`."""
    if "_setting" not in table.columns or "_setting" not in finer.columns:
        raise ValueError("both tables must come from ClaimsTable.frame(with_settings=True)")
    by_claim = {r["claim"]: r for _, r in finer.iterrows()}
    out = table.copy()
    for i, row in table.iterrows():
        setting = row["_setting"]
        if not setting:
            continue
        other = by_claim.get(row["claim"])
        if other is None:
            out.at[i, "sensitivity"] = (f"at {setting}: {_value_words(row)}; the finer "
                                        f"setting gives no such row")
            continue
        out.at[i, "sensitivity"] = (
            f"at {setting}: {_value_words(row)} ({row['verdict']}); at "
            f"{other['_setting'] or 'the finer setting'}: {_value_words(other)} "
            f"({other['verdict']})")
        if str(row["verdict"]) != str(other["verdict"]):
            out.at[i, "verdict"] = "unstable"
            out.at[i, "reason"] = (f"{row['reason']}; unstable: {row['verdict']} at "
                                   f"{setting}, {other['verdict']} at {other['_setting']}")
    return out[list(COLUMNS)]
