"""The verified worst case over φ against brute force (fast)."""

import math

import numpy as np
import pytest

from pegvib_opt.errors import ModelError, ParameterError
from pegvib_opt.impact.configuration import ImpactConditions
from pegvib_opt.impact.phi_worst import evaluate_phis, verified_worst
from pegvib_opt.impact.placement import PlacementProblem


@pytest.mark.parametrize("dx,objective,t2,t4", [(0.0, "Pn", 1.2, 0.3), (0.03, "gamma", -0.7, 2.0),
                                                (0.03, "weighted", 2.4, -1.1)])
def test_verified_worst_matches_36000_angles(dx, objective, t2, t4):
    prob = PlacementProblem(cond=ImpactConditions(dx_m=dx), objective=objective, n_phi=8)
    v = verified_worst(prob, t2, t4, n_check=360)
    dense = np.arange(36000) * 2 * math.pi / 36000
    o = evaluate_phis(prob, t2, t4, dense)
    brute = float(o["objective"].max())
    assert brute * (1 - 1e-12) <= v.objective <= brute * (1 + 1e-7)
    assert v.Pn_Ns == pytest.approx(float(o["Pn"].max()), rel=1e-6)
    at = evaluate_phis(prob, t2, t4, np.array([v.phi_rad]))["objective"][0]
    assert at == pytest.approx(v.objective, rel=1e-12)  # the reported φ gives the reported worst


def test_invalid_angle_is_named_and_small_checks_refused():
    strict = PlacementProblem(cond=ImpactConditions(mu=1.5, alpha_rad=0.2), n_phi=8)
    with pytest.raises(ModelError, match="phi = "):
        verified_worst(strict, 1.2, 0.0, n_check=72)
    with pytest.raises(ParameterError, match="n_check"):
        verified_worst(PlacementProblem(), 1.2, 0.0, n_check=4)
