"""The min-max placement by derivative-free search (any impact law; Stronge's has no
smooth graph for IPOPT): the reductions it relies on, agreement with IPOPT under the
paper's law, no worse than a denser grid under Stronge's, the check against a different
search, and the CLI / study under Stronge's law."""

import json
import math

import numpy as np
import pytest

from pegvib_opt.cli import main as cli_main
from pegvib_opt.impact.configuration import ImpactConditions, _eval
from pegvib_opt.impact.nominal import D3_NOMINAL_M
from pegvib_opt.impact.phi_worst import verified_worst
from pegvib_opt.impact.placement import PlacementProblem, optimise_placement, worst_over_phi
from pegvib_opt.impact.placement_search import (
    feasible_radii,
    hole_at_radius,
    radial_map,
    radial_placement_grid,
    search_placement,
    verify_placement,
)

DEG = math.pi / 180


def _cond(law, dx=0.0):
    return ImpactConditions(impact_law=law, allow_energy_gain=True, dx_m=dx)


@pytest.mark.parametrize("law", ["paper", "stronge"])
def test_worst_case_over_phi_depends_on_neither_theta1_nor_on_axis_theta4(law):
    """The reductions of the search: the worst case over the φ circle is the same at any
    θ1 (rotation about the base axis), and with the contact on the joint-4 axis at any
    θ4 (a shift of φ); with a 30 mm offset θ4 matters."""
    phis = np.arange(360) * 2 * math.pi / 360
    cond = _cond(law)
    t2, t4 = 1.1, 0.0

    def worst(t1, t4, cond=cond):
        q = np.tile([t1, t2, D3_NOMINAL_M, t4], (phis.size, 1))
        return _eval(q, cond.alpha_rad, phis, cond)["Pn"].max()

    base = worst(0.0, 0.0)
    for t1 in (0.7, -2.0):
        assert worst(t1, 0.0) == pytest.approx(base, rel=1e-12)
    prob = PlacementProblem(cond=cond)
    v0 = verified_worst(prob, t2, 0.0, n_check=90).objective
    assert verified_worst(prob, t2, 1.3, n_check=90).objective == pytest.approx(v0, rel=1e-7)
    off = PlacementProblem(cond=_cond(law, 0.03))
    a = verified_worst(off, t2, 0.0, n_check=90).objective
    b = verified_worst(off, t2, 1.3, n_check=90).objective
    assert abs(a - b) > 1e-4 * a
    del t4


def test_search_agrees_with_ipopt_under_the_papers_law():
    """Two different methods on the same min-max problem (paper's law, 30 mm offset, θ4
    free): the verified worst cases agree to 1e-6 and the radii to 0.1 mm."""
    prob = PlacementProblem(cond=_cond("paper", 0.03), n_phi=12)
    a = search_placement(prob, n_check=180)
    b = optimise_placement(prob, n_starts=2, n_check=180)
    assert a.worst_objective == pytest.approx(b.worst_objective, rel=1e-6)
    assert math.hypot(a.x_m, a.y_m) == pytest.approx(math.hypot(b.x_m, b.y_m), abs=1e-4)


@pytest.mark.parametrize("dx", [0.0, 0.03])
def test_stronge_search_no_worse_than_a_denser_grid(dx):
    """Under Stronge's law the search's sampled worst case (φ samples = the dense check,
    so nothing is added) is no worse than any point of a grid 4x denser in r and θ4 on
    both branches; the optimum's verified worst case is at least its sampled one; the
    hole reported lies in the rectangle at the optimal radius."""
    prob = PlacementProblem(cond=_cond("stronge", dx), n_phi=8)
    o = search_placement(prob, n_radius=7, n_theta4=6, n_check=8)
    assert o.refine_converged and o.n_phi_used == 8
    lo, hi = feasible_radii(prob)
    r = np.linspace(lo, hi, 25)
    t4 = np.array([0.0]) if dx == 0 else np.linspace(-math.pi, math.pi, 24, endpoint=False)
    R, T = (a.ravel() for a in np.meshgrid(r, t4, indexing="ij"))
    a1, a2 = prob.cond.params.a1_m, prob.cond.params.a2_m
    best = np.inf
    for branch in (1, -1):
        t2 = branch * np.arccos(np.clip((R * R - a1 * a1 - a2 * a2) / (2 * a1 * a2), -1, 1))
        best = min(best, np.nanmin(worst_over_phi(prob, t2, T)[0]))
    assert o.sampled_worst_objective <= best * (1 + 1e-9)
    assert o.worst_objective >= o.sampled_worst_objective * (1 - 1e-12)
    (x0, x1), (y0, y1) = prob.x_range_m, prob.y_range_m
    assert x0 <= o.x_m <= x1 and y0 <= o.y_m <= y1
    assert math.hypot(o.x_m, o.y_m) == pytest.approx(math.hypot(*hole_at_radius(prob, math.hypot(o.x_m, o.y_m))))


def test_optimise_placement_under_stronge_and_its_check():
    """optimise_placement dispatches to the search under Stronge's law (no refusal); a
    different, denser search does not beat it by more than 1e-6 relative; no energy gain."""
    prob = PlacementProblem(cond=ImpactConditions(impact_law="stronge", dx_m=0.03), n_phi=12)
    o = optimise_placement(prob, n_starts=2, n_check=180)
    assert not o.energy_gain and np.isfinite(o.worst_objective)
    assert "compass search" in o.starts.status.iloc[0]
    c = verify_placement(prob, o, n_radius=9, n_theta4=8, n_check=180, max_evaluations=60)
    assert c.gap <= 1e-6 * o.worst_objective
    assert c.impacts > 0


def test_radial_profile_and_map():
    prob = PlacementProblem(cond=_cond("stronge"), n_phi=8)
    prof = radial_placement_grid(prob, n_radius=9)
    assert set(prof.branch) == {1, -1} and (prof.theta4_deg == 0).all()
    xs, ys, Z = radial_map(prof, prob, 11)
    assert Z.shape == (11, 11) and np.isfinite(Z).any() and np.isnan(Z).any()
    # at a profile radius the map value is the profile's best (over branch) value there
    r0 = prof.r_m.iloc[3]
    best = prof[prof.r_m == r0].worst_objective.min()
    xs2, ys2, Z2 = radial_map(prof, PlacementProblem(cond=prob.cond, x_range_m=(r0 - 1e-9, r0 + 1e-9),
                                                     y_range_m=(-1e-12, 1e-12)), 3)
    assert Z2[1, 1] == pytest.approx(best, rel=1e-6)


@pytest.mark.slow
def test_cli_optimise_placement_under_stronge_json(tmp_path, capsys):
    args = ["optimise-placement", "--impact-law", "stronge", "--json", "--out", str(tmp_path / "o"),
            "--no-progress", "--set", "configuration.grid_n=3", "--set", "configuration.n_starts=1",
            "--set", "configuration.pareto_points=2", "--set", 'configuration.objectives=["Pn"]',
            "--set", "placement.map_n_xy=5", "--set", "placement.map_n_theta4=4", "--set", "placement.n_phi=8",
            "--set", "placement.n_starts=1", "--set", "placement.check_n_phi=36"]
    assert cli_main(args) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["impact_law"] == "stronge"
    assert {r["scenario"] for r in d["placement"]} == {"on_axis", "offset_30mm"}
    cmp_ = d["placement_law_comparison"]
    assert len(cmp_) == 4 and all(r["stronge_check_gap"] <= 1e-6 * r["stronge_worst"] for r in cmp_)
    assert (tmp_path / "o" / "placement_law_comparison.csv").is_file()
    assert (tmp_path / "o" / "placement_profile_on_axis.csv").is_file()
