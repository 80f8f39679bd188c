"""cvxpy identification of the 6x6 compliance: recovery of a known C, and the PSD
constraint when data are few."""

import math

import numpy as np
import pytest

from pegvib_opt import ParameterError
from pegvib_opt.engagement.bench import DEFAULT_COMPLIANCE, SimulatedBench, mount_compliance
from pegvib_opt.engagement.compliance import identify_compliance, scaled_error


def test_exact_data_recover_c_to_solver_precision():
    c = mount_compliance(lateral_m_per_n=1e-5, center_height_m=0.03)
    rng = np.random.default_rng(0)
    w = rng.standard_normal((12, 6)) * [20, 20, 20, 1, 1, 1]
    est = identify_compliance(w, w @ c, ridge=0.0)
    assert scaled_error(est.compliance, c) < 1e-4


def test_noisy_bench_record_recovers_c_within_3_percent():
    # stated error: with 60 records of the bench (2 um, 20 urad noise) the scaled
    # Frobenius error is below 3 % and c33 (fed to Eq 4.3) within 3 %
    bench = SimulatedBench()
    w, d = bench.compliance_record(60, np.random.default_rng(7))
    est = identify_compliance(w, d)
    assert scaled_error(est.compliance, DEFAULT_COMPLIANCE) < 0.03
    assert est.c33_m_per_n == pytest.approx(DEFAULT_COMPLIANCE[2, 2], rel=0.03)
    assert est.min_eigenvalue >= -1e-7
    assert np.allclose(est.compliance, est.compliance.T)


def test_psd_constraint_matters_with_few_records():
    bench = SimulatedBench()
    better, nonpsd = 0, 0
    for seed in range(10):
        w, d = bench.compliance_record(4, np.random.default_rng(100 + seed))
        psd = identify_compliance(w, d, psd=True)
        sym = identify_compliance(w, d, psd=False)
        assert psd.min_eigenvalue >= -1e-6
        nonpsd += sym.min_eigenvalue < -1e-3
        better += scaled_error(psd.compliance, DEFAULT_COMPLIANCE) < scaled_error(
            sym.compliance, DEFAULT_COMPLIANCE)
    assert nonpsd >= 8  # symmetric-only least squares is not a compliance
    assert better >= 8  # and the PSD estimate is closer to the truth


def test_identification_rejects_bad_input():
    w = np.ones((5, 6))
    with pytest.raises(ParameterError, match=r"wrenches must have shape \(n, 6\)"):
        identify_compliance(np.ones((5, 3)), np.ones((5, 3)))
    with pytest.raises(ParameterError, match="deflections must have the shape"):
        identify_compliance(w, np.ones((4, 6)))
    bad = w.copy()
    bad[0, 0] = math.nan
    with pytest.raises(ParameterError, match="finite"):
        identify_compliance(bad, w)
    z = np.random.default_rng(0).standard_normal((5, 6))
    z[:, 2] = 0.0
    with pytest.raises(ParameterError, match="all zero"):
        identify_compliance(z, z)
