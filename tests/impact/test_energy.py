"""The energy-gain survey of the paper's friction law (fast)."""

import math

import numpy as np
import pytest

from pegvib_opt.errors import ParameterError
from pegvib_opt.impact.energy import energy_gain_survey
from pegvib_opt.impact.scara import scara_impact_model

DEG = math.pi / 180


def test_no_friction_no_gain():
    s = energy_gain_survey(mu=0.0, n_samples=300, n_refine=1, seed=1)
    assert s.share == 0.0 and s.max_relative_gain <= 1e-9 and s.n_valid == 300


def test_reported_maximum_is_a_real_impact_with_that_gain():
    s = energy_gain_survey(mu=0.5, theta2_deg=(90.0, 90.0), joints_moving=True, n_samples=400,
                           n_refine=1, seed=2)
    assert 0 < s.share < 1 and s.max_relative_gain >= s.sampled_max_relative_gain > 0
    t2, t4, phi, alpha, e, w1, w2, w4 = s.argmax
    r = scara_impact_model().evaluate([0, t2, 0.2, t4], [w1, w2, 0.05, w4], alpha_rad=alpha, phi_rad=phi, e=e,
                                      mu=0.5, allow_energy_gain=True)
    assert r.energy_gain
    assert r.kinetic_energy_post_J / r.kinetic_energy_pre_J - 1 == pytest.approx(s.max_relative_gain, rel=1e-9)
    assert abs(t2) == pytest.approx(90 * DEG) and 5 * DEG <= alpha <= 85 * DEG and 0 <= e <= 1
    assert np.all(np.abs([w1, w2]) <= 0.5) and abs(w4) <= 2.0


def test_bad_survey_arguments():
    with pytest.raises(ParameterError, match="mu"):
        energy_gain_survey(mu=-1.0, n_samples=10)
    with pytest.raises(ParameterError, match="theta2_deg"):
        energy_gain_survey(theta2_deg=(100.0, 90.0), n_samples=10)
    with pytest.raises(ParameterError, match="alpha_deg"):
        energy_gain_survey(alpha_deg=(0.0, 45.0), n_samples=10)
