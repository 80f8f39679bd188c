"""Strategy objectives: brackets against brute force and the coverage module, the
lower bound against its closed form and every family, seeded/resumable Optuna."""

import math

import numpy as np
import pytest
from scipy.stats import norm

from pegvib_opt.errors import ParameterError
from pegvib_opt.geometry import PegHole, Uncertainty
from pegvib_opt.paths import LissajousDesign, RasterDesign, RobotLimits, Scene, SpiralDesign
from pegvib_opt.search.coverage import coverage_time
from pegvib_opt.strategies.evaluate import (
    OffsetModel,
    StrategyObjective,
    evaluate_path,
    first_hit_field,
    lower_bound,
    optimise_strategy,
)

PH = PegHole()
T = PH.tolerance_box()
U = Uncertainty.symmetric_mm(5.59)
SC = Scene(U, T, RobotLimits.from_peg_hole(PH))


def _brute_first_hit(path, pts, t_end, dt=2e-5):
    """First t on a fine time grid with |c(t) - p|_inf <= T/2 (independent of the kernels)."""
    t = np.arange(0.0, t_end, dt)
    x, y = path.position(t)
    out = np.full(len(pts), np.inf)
    for i, (px, py) in enumerate(pts):
        hit = np.nonzero((np.abs(x - px) <= T.tx_m / 2) & (np.abs(y - py) <= T.ty_m / 2))[0]
        if hit.size:
            out[i] = t[hit[0]]
    return out


def test_lissajous_coverage_bracket_is_the_coverage_modules():
    # safety factor 1.05: away from the Eq 3.3 tie, where rounding decides the edge cells
    p = LissajousDesign(1.1, 0.0, 4.0, safety_factor=1.05).build(SC)
    fig = evaluate_path(p, SC, target_fraction=0.999, t_max_s=30.0)
    ref = coverage_time(p.path, T, U, t_max_s=30.0, target_fraction=0.999, rtol=None)
    assert fig.coverage.estimate == pytest.approx(ref.estimate_s, rel=1e-12)
    assert fig.coverage.upper == pytest.approx(ref.time_s, rel=1e-9)
    assert fig.coverage.lower == pytest.approx(ref.time_lower_s, rel=1e-9)


@pytest.mark.parametrize("design", [SpiralDesign(3e-3), RasterDesign(2.8e-3)])
def test_per_cell_bracket_holds_at_random_offsets(design):
    """True F(p) (brute force) lies within the grown/shrunk cell fields, chord error included."""
    path = design.build(SC)
    xs, ys, _, eps = first_hit_field(path, SC, t_max_s=path.duration_s)
    hx = xs[1] - xs[0]
    g_cell = hx / 2 + eps
    _, _, f_lo, _ = first_hit_field(path, SC, t_max_s=path.duration_s, grow_m=g_cell)
    _, _, f_up, _ = first_hit_field(path, SC, t_max_s=path.duration_s, grow_m=-g_cell)
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(-5.59e-3, 5.59e-3, 200), rng.uniform(-5.59e-3, 5.59e-3, 200)])
    truth = _brute_first_hit(path, pts, path.duration_s)
    i = np.clip(np.floor((pts[:, 0] + 5.59e-3) / hx).astype(int), 0, len(xs) - 1)
    j = np.clip(np.floor((pts[:, 1] + 5.59e-3) / (ys[1] - ys[0])).astype(int), 0, len(ys) - 1)
    assert np.all(f_lo[i, j] <= truth + 2e-5 + 1e-12)
    assert np.all(truth <= f_up[i, j] + 2e-5 + 1e-12)  # brute force is late by < dt
    assert np.isfinite(truth).all()


def test_statistics_brackets_contain_a_finer_estimate():
    path = SpiralDesign(3e-3).build(SC)
    coarse = evaluate_path(path, SC, resolution_m=T.tx_m / 20)
    fine = evaluate_path(path, SC, resolution_m=T.tx_m / 80, bracket=False)
    for name in ("mean", "median", "p95", "coverage"):
        b = coarse.get(name)
        assert b.lower <= fine.get(name).estimate <= b.upper, name


def test_gaussian_cell_weights_are_the_normal_masses():
    off = OffsetModel.gaussian_mm(2.0, 3.0)
    xs = np.array([-1e-3, 0.0, 1e-3])
    ys = np.array([0.5e-3, 1.5e-3])
    w = off.cell_weights(xs, ys, 1e-3, 1e-3)
    ref = np.outer(np.diff(norm.cdf([-1.5e-3, -0.5e-3, 0.5e-3, 1.5e-3], scale=2e-3)),
                   np.diff(norm.cdf([0.0, 1e-3, 2e-3], scale=3e-3)))
    assert np.allclose(w, ref / ref.sum())
    with pytest.raises(ParameterError, match="sigma_x_mm must be > 0"):
        OffsetModel.gaussian_mm(0.0)


def test_lower_bound_closed_form_and_below_every_family():
    lim = RobotLimits(max_speed_m_s=0.02, max_accel_m_s2=1e9, stop_delay_s=1e-4,
                      sensor_rate_hz=1e6, insertion_speed_m_s=1.0)
    sc = Scene(U, T, lim)
    lb = lower_bound(sc, from_rest=False, target_fraction=0.9)
    area_u = U.width_m * U.height_m
    w = math.hypot(T.tx_m, T.ty_m)
    assert lb.coverage_s == pytest.approx((0.9 * area_u - T.tx_m * T.ty_m) / (w * 0.02), rel=1e-6)
    assert lb.p95_s == pytest.approx((0.95 * area_u - T.tx_m * T.ty_m) / (w * 0.02), rel=1e-6)
    for design in (LissajousDesign(1.1, 0.0, 4.0), SpiralDesign(3e-3), RasterDesign(3e-3)):
        p = design.build(SC)
        for off in (OffsetModel(), OffsetModel.gaussian_mm(2.0)):
            fig = evaluate_path(p, SC, offsets=off, t_max_s=30.0)
            for name in ("mean", "median", "p95", "coverage"):
                assert fig.get(name).lower >= getattr(fig.bound, f"{name}_s") - 1e-9, name
                assert fig.ratio(name) >= 1.0


def test_optuna_resumes_in_a_shared_storage():
    import optuna

    st = optuna.storages.InMemoryStorage()
    obj = StrategyObjective("raster", SC, objective="p95")
    a = optimise_strategy(obj, n_trials=3, seed=3, storage=st, study_name="r")
    c = optimise_strategy(obj, n_trials=5, seed=3, storage=st, study_name="r")
    assert (a.n_trials, c.n_trials) == (3, 5)
    assert c.value <= a.value


@pytest.mark.slow
def test_optuna_is_seeded_and_resumable(tmp_path):
    url = f"sqlite:///{tmp_path / 's.db'}"
    obj = StrategyObjective("raster", SC, objective="p95")
    a = optimise_strategy(obj, n_trials=4, seed=3, storage=url, study_name="r")
    b = optimise_strategy(obj, n_trials=4, seed=3, study_name="r")  # in memory, same seed
    assert a.params == b.params
    c = optimise_strategy(obj, n_trials=6, seed=3, storage=url, study_name="r")
    assert c.n_trials == 6
    assert c.value <= a.value
    assert c.figures.p95.lower <= c.value <= c.figures.p95.upper


def test_multi_objective_returns_a_front():
    obj = StrategyObjective("spiral", SC, objective="p95", second="peak_speed")
    opt = optimise_strategy(obj, n_trials=6, seed=0)
    vals = [v for _, v in opt.pareto]
    assert vals and all(len(v) == 2 for v in vals)
    # non-dominated: no member is beaten on both objectives by another
    for i, a in enumerate(vals):
        assert not any(b[0] <= a[0] and b[1] <= a[1] and b != a for j, b in enumerate(vals) if j != i)


def test_refused_design_is_a_penalised_trial():
    import optuna

    obj = StrategyObjective("spiral", SC, objective="p95", fixed={"pitch_m": 5e-3})
    study = optuna.create_study()
    study.optimize(obj, n_trials=1)
    tr = study.trials[0]
    assert tr.user_attrs["feasible"] is False and "pitch_m" in tr.user_attrs["reason"]
    assert tr.value == 2 * obj.t_max_s


@pytest.mark.parametrize("design", [SpiralDesign(2.5e-3, mode="angular"), RasterDesign(3e-3, 0.4)])
def test_fast_engine_equals_the_coverage_module(design):
    path = design.build(SC)
    for g in (0.0, 5e-5, -5e-5):
        xa, ya, fa, _ = first_hit_field(path, SC, t_max_s=20.0, grow_m=g, engine="coverage")
        xb, yb, fb, _ = first_hit_field(path, SC, t_max_s=20.0, grow_m=g, engine="fast")
        assert np.array_equal(xa, xb) and np.array_equal(ya, yb)
        assert np.array_equal(np.isfinite(fa), np.isfinite(fb))
        fin = np.isfinite(fa)
        # equal to rounding: both allow the same 1e-12 edge slack, applied slightly differently
        assert np.allclose(fa[fin], fb[fin], rtol=0, atol=1e-8)
