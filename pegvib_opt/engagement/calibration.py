"""Identifying the bench's compliance, as a user would on a real cell (was part of
:mod:`.experiments` before issue 18, which re-exports both functions): the 6×6
compliance C from a noisy calibration record (cvxpy, PSD against symmetric-only fits
on few records, :func:`compliance_identification`) and the effective (series)
compliance of Eq 4.3 from press tests into the flat surface
(:func:`effective_compliance`). Plain records / DataFrames, nothing written.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from .. import _validate as _v
from ..units import MM as _MM
from .bench import SimulatedBench
from .compliance import identify_compliance, scaled_error

__all__ = ["compliance_identification", "effective_compliance"]


# -------------------------------------------------------------------- compliance
def _compliance_unit(i: int, j: int) -> str:
    """Unit of entry (i, j) of the 6×6 compliance (deflection (m, rad) per wrench
    (N, N·m)): "m/N" force–force, "rad/(N·m)" moment–moment, "rad/N" mixed (equal
    to m/(N·m) by the symmetry of C)."""
    rot_i, rot_j = i >= 3, j >= 3
    if rot_i and rot_j:
        return "rad/(N·m)"
    return "rad/N" if rot_i or rot_j else "m/N"


def compliance_identification(bench: SimulatedBench, *, n_records: int, n_few: int,
                              n_few_seeds: int, seed: int) -> dict[str, Any]:
    """Identify C from a noisy calibration record of ``n_records`` wrenches; compare
    PSD against symmetric-only fits on ``n_few_seeds`` records of ``n_few`` wrenches.
    Returns the entry table (upper triangle of the symmetric C, one row per entry,
    with its unit: see :func:`_compliance_unit`), the few-data table, the estimate and
    its scaled error."""
    truth = np.asarray(bench.p.compliance)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 1]))
    w, d = bench.compliance_record(_v.positive_int("n_records", n_records), rng)
    est = identify_compliance(w, d, psd=True)
    names = ["fx", "fy", "fz", "mx", "my", "mz"]
    rows = [{"row": names[i], "col": names[j], "true": truth[i, j],
             "identified": est.compliance[i, j], "unit": _compliance_unit(i, j)}
            for i in range(6) for j in range(i, 6)]
    few = []
    n_few = _v.positive_int("n_few", n_few)
    for s in range(_v.positive_int("n_few_seeds", n_few_seeds)):
        r = np.random.default_rng(np.random.SeedSequence([seed, 2, s]))
        wf, df_ = bench.compliance_record(n_few, r)
        a = identify_compliance(wf, df_, psd=True)
        b = identify_compliance(wf, df_, psd=False)
        few.append({"seed": s, "n_records": n_few,
                    "error_psd": scaled_error(a.compliance, truth),
                    "error_symmetric_only": scaled_error(b.compliance, truth),
                    "min_eig_symmetric_only": b.min_eigenvalue})
    return {"table": pd.DataFrame(rows), "few": pd.DataFrame(few), "estimate": est,
            "error": scaled_error(est.compliance, truth), "c33_true": float(truth[2, 2])}


# -------------------------------------------------- effective compliance (Eq 4.3)
def effective_compliance(bench: SimulatedBench, *, offset_m: tuple[float, float],
                         depths_m: Sequence[float], seed: int) -> dict[str, Any]:
    """Press tests into the flat surface, as a user would run them on a real cell:
    the peg is pressed to each depth below first contact at ``offset_m`` (table
    still) and the sensed f_z recorded; a least-squares line (scipy ``linregress``)
    gives the stiffness, its inverse the effective (series) compliance used in
    Eq 4.3. Returns the table, the compliance (m/N), the stiffness (N/m) and the
    fit's standard error."""
    from scipy.stats import linregress

    d = np.asarray(depths_m, float)
    if len(d) < 2:
        raise ValueError("depths_m needs at least two depths")
    rng = np.random.default_rng(np.random.SeedSequence([seed, 5]))
    fz = bench.press_test(offset_m, d, rng=rng)
    fit = linregress(d, fz)
    table = pd.DataFrame({"depth_mm": d / _MM, "fz_sensed_n": fz})
    return {"table": table, "compliance_m_per_n": 1.0 / fit.slope,
            "stiffness_n_m": float(fit.slope), "stiffness_stderr_n_m": float(fit.stderr)}
