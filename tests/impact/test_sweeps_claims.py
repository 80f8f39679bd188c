"""Library pieces of the chapter-2 study: sweeps, claims, the one nominal point and the
one objective definition (fast; analytic oracles)."""

import math

import numpy as np
import pandas as pd
import pytest

from pegvib_opt.claims import COLUMNS
from pegvib_opt.errors import ParameterError
from pegvib_opt.impact import claims_check as cc
from pegvib_opt.impact.configuration import grid_best, objective_value
from pegvib_opt.impact.nominal import D3_NOMINAL_M, NOMINAL_POINT
from pegvib_opt.impact.scara import ScaraState
from pegvib_opt.impact.sweeps import (
    SweepSetting,
    line_sweep,
    random_configurations,
    random_sensitivity,
    sweep_grid,
)
from pegvib_opt.workflows.impact import DEFAULT_CONFIG

RANGES = DEFAULT_CONFIG["ranges"]


def test_one_nominal_point_everywhere():
    assert ScaraState().d3_m == D3_NOMINAL_M == NOMINAL_POINT["d3_m"]
    assert DEFAULT_CONFIG["nominal"] == NOMINAL_POINT
    assert ScaraState().theta2_rad == pytest.approx(math.radians(NOMINAL_POINT["theta2_deg"]), abs=0)


def test_helpers_against_hand_values():
    Z = np.array([[0.0, 1.0, 2.0], [0.0, 1.0, 0.5]])
    assert cc.fraction_increasing(Z, 1, +1) == 0.75
    assert cc.fraction_increasing(Z, 1, -1) == 0.25
    x = np.linspace(0, 1, 11)
    assert cc.linear_deviation(x, 3 * x + 1) < 1e-14
    # least-squares line through (0, 0), (1, 1), (2, 0) is y = 1/3: largest residual 2/3 of the range 1
    assert cc.linear_deviation(np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 0.0])) == pytest.approx(2 / 3)
    assert cc.relative_variation([1.0, 3.0]) == 1.0
    assert cc.robustness_verdict(1.0, 0.96) == "holds"
    assert cc.robustness_verdict(1.0, 0.5) == "holds at the nominal point, not in general"
    assert cc.robustness_verdict(0.0, 0.0) == "contradicted"
    assert cc.robustness_verdict(0.0, 0.5) == "contradicted at the nominal point, not everywhere"
    assert cc.robustness_verdict(0.5, 0.5) == "partly"


def test_line_and_grid_sweeps_show_the_analytic_facts():
    s = SweepSetting(ranges=RANGES)
    xs, P, _ = line_sweep(s, "e", n=5)
    assert P == pytest.approx(P[0] * (1 + xs), rel=1e-12)  # Pn ∝ 1 + e
    xs, P, g = line_sweep(s, "speed_m_s", n=4)
    assert P / xs == pytest.approx(np.full(4, P[0] / xs[0]), rel=1e-12)
    assert np.ptp(g) < 1e-9
    G = sweep_grid(s, "theta1_deg", "theta2_deg", 4)
    assert len(G) == 16 and set(G.columns) >= {"Pn_Ns", "gamma_deg", "vn_post_m_s", "vt_post_m_s"}
    spread = G.groupby("theta2_deg").Pn_Ns.agg(np.ptp)
    assert spread.max() < 1e-12 * G.Pn_Ns.max()  # θ1 does not enter
    L = sweep_grid(s, "length_scale_1", "mass_scale_1", 3)
    assert L.a1_m.max() == pytest.approx(1.5 * s.robot.a1_m)
    assert L.m1_total_kg.min() == pytest.approx(0.25 * (20 + 3 + 3))
    with pytest.raises(ParameterError, match="sweep variable"):
        line_sweep(SweepSetting(ranges={"bogus": [0, 1]}), "bogus", n=3)


def test_random_configurations_are_seeded_and_in_range():
    a = random_configurations(np.random.default_rng(3), 50)
    b = random_configurations(np.random.default_rng(3), 50)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    t2 = np.abs(a["q"][:, 1])
    assert t2.min() >= math.radians(10) and t2.max() <= math.radians(170)
    assert np.all(a["q"][:, 2] == D3_NOMINAL_M)
    # Pn ∝ 1 + e: raising e raises Pn at every valid configuration
    fP, _ = random_sensitivity(SweepSetting(ranges=RANGES), "e", np.random.default_rng(0), 40)
    assert fP == 1.0


def test_energy_never_rises_without_friction():
    s = SweepSetting(ranges=RANGES)
    r = random_configurations(np.random.default_rng(5), 200, alpha_deg=(5, 85), e=(0, 1))
    kw = {"alpha_rad": r["alpha_rad"], "phi_rad": r["phi_rad"], "e": r["e"], "dx_m": 0.0, "dy_m": 0.0}
    share, top, _ = cc.energy_balance(s, r["q"], np.array([0, 0, 0.05, 0]), kw, 0.0)
    assert share == 0.0 and top <= 1e-12


def test_claims_table_layout_and_analytic_rows():
    from pegvib_opt.errors import ModelError
    from pegvib_opt.workflows.impact import FIGURES

    with pytest.raises(ModelError, match="kinetic energy gain"):  # strict by default: μ up to 1 adds energy
        sweep_grid(SweepSetting(ranges=RANGES), *FIGURES["fig2_11_12"], 5)
    s = SweepSetting(ranges=RANGES, allow_energy_gain=True)  # the paper's law, gains marked
    grids = {k: sweep_grid(s, *FIGURES[k], 5) for k in cc.GRIDS_NEEDED}
    assert grids["fig2_11_12"].energy_gain.any() and not grids["fig2_15_16"].energy_gain.any()
    df = cc.impact_claims(s, grids, seed=1, n_random=10).frame()
    assert tuple(df.columns) == COLUMNS and len(df) == 15
    assert set(df.rule) == {"qualitative"}
    v = dict(zip(df.claim, df.verdict, strict=True))
    assert v["Pn is linear in e"] == "holds"
    assert v["θ1, d3 and θ̇4 affect neither Pn nor γ"] == "holds"
    assert v["link-3 length and radius have no effect on Pn or γ"] == "holds"
    assert all(any(ch.isdigit() for ch in r) for r in df.reason)
    with pytest.raises(KeyError, match="fig2_09_10"):
        cc.impact_claims(s, {}, seed=1, n_random=10)


def test_one_weighted_objective_and_grid_best_is_the_brute_force_minimum():
    Pn, g = np.array([0.5, 0.7]), np.array([0.2, 0.1])
    w = objective_value("weighted", Pn, g, weight=0.3, Pn_ref_Ns=0.6, gamma_ref_rad=0.5)
    assert w == pytest.approx(0.3 * Pn / 0.6 + 0.7 * g / 0.5)
    assert objective_value("Pn", Pn, g) is Pn and objective_value("gamma", Pn, g) is g
    with pytest.raises(ParameterError, match="objective"):
        objective_value("speed", Pn, g)
    grid = pd.DataFrame({"theta2_deg": [10, 20, 30], "theta4_deg": [0, 1, 2], "alpha_deg": [40, 45, 50],
                         "Pn_Ns": [0.6, 0.3, 0.9], "gamma_deg": [90.0, 80.0, 10.0]})
    vals = [0.5 * p / 0.6 + 0.5 * math.radians(d) / 1.0 for p, d in zip(grid.Pn_Ns, grid.gamma_deg, strict=True)]
    gb = grid_best(grid, "weighted", weight=0.5, Pn_ref_Ns=0.6, gamma_ref_rad=1.0)
    assert gb["grid_best"] == pytest.approx(min(vals)) and gb["grid_best_theta2_deg"] == 30
    assert grid_best(grid, "Pn")["grid_best_alpha_deg"] == 45
