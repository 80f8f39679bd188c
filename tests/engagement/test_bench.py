"""Simulated bench: contact mechanics against analytic oracles, the engagement rule,
stop delay, shutdown, sensor noise, and rejection of non-physical parameters."""

import math

import numpy as np
import pytest

from pegvib_opt import ParameterError
from pegvib_opt.engagement.bench import (
    BenchParams,
    Command,
    Observation,
    SimulatedBench,
    Surface,
    check_compliance,
    mount_compliance,
)
from pegvib_opt.engagement.strategy import ForceStrategy
from pegvib_opt.paths.trajectories import LissajousPath

R_PEG = 12.65e-3
PATH = LissajousPath(3.999e-3, 3.999e-3, 3.984, 1.1, 0.0)
FAR = (-(4e-3 + 30e-3), 0.0)  # bottom face entirely on the flat surface


class Scripted:
    """A controller replaying fixed commands: a list of (predicate(obs), Command)."""

    def __init__(self, script):
        self.script = list(script)
        self.seen = []

    def on_sample(self, obs):
        self.seen.append(obs)
        if self.script and self.script[0][0](obs):
            return self.script.pop(0)[1]
        return None


def _quiet(**kw):
    base = dict(force_noise_n=0.0, moment_noise_nm=0.0, friction_coefficient=0.0,
                surface=Surface(waviness_amplitude_m=0.0), peg_tilt_rad=(0.0, 0.0))
    base.update(kw)
    return BenchParams(**base)


# ------------------------------------------------------------------ compliance model
def test_mount_compliance_matches_rigid_lever_oracle():
    ct, cz, cr, crz, L = 2e-5, 2e-6, 3e-3, 5e-3, 0.04
    c = mount_compliance(lateral_m_per_n=ct, axial_m_per_n=cz, rotational_rad_per_nm=cr,
                         torsional_rad_per_nm=crz, center_height_m=L)
    fx = 10.0
    d = c @ np.array([fx, 0, 0, 0, 0, 0])
    # a tip force fx is a force fx plus a moment -L fx about y at the centre; the
    # centre rotates by -L cr fx about y, which moves the tip (L below) by +L^2 cr fx in x
    assert d[0] == pytest.approx((ct + L * L * cr) * fx, rel=1e-12)
    assert d[4] == pytest.approx(-L * cr * fx, rel=1e-12)
    assert d[2] == 0.0 and d[3] == 0.0
    assert np.allclose(c, c.T)
    assert np.linalg.eigvalsh(c).min() > 0


@pytest.mark.parametrize("model", ["sampled", "converged"])
def test_rim_contact_gives_42_n_per_0p1_mm(model):
    # on a tilted surface the level peg touches at its uphill rim point; pressing
    # 0.1 mm further is resisted by contact spring + c33 + r^2 c44 in series
    b = SimulatedBench(_quiet(contact_model=model))
    z0 = b.contact_height(FAR)
    w = b.static_wrench(np.array([FAR]), np.array([z0 - 0.1e-3]))
    k = b.p.rim_stiffness_n_m
    assert k == pytest.approx(42.0 / 0.1e-3, rel=1e-9)
    assert w[0, 2] == pytest.approx(42.0, rel=0.01)
    # the moment is that of fz at the uphill rim point (+y): mx = r fz
    assert w[0, 3] == pytest.approx(R_PEG * w[0, 2], rel=0.02)


@pytest.mark.parametrize("model", ["sampled", "converged"])
def test_contact_force_sweep_ptv_is_stiffness_times_height_span(model):
    # frictionless, planar surface: fz follows the height of the uphill rim point,
    # which the sweep moves over 2B in y -> ptv = k * slope * 2B, so 8 mm doubles it
    slope = 0.005
    b = SimulatedBench(_quiet(surface=Surface(slope_y=slope, waviness_amplitude_m=0.0),
                              contact_model=model))
    k = b.p.rim_stiffness_n_m
    got = {}
    for a in (4e-3, 8e-3):
        rec = b.contact_force_sweep(LissajousPath(a, a, 4.0, 1.1, 0.0), duration_s=10.0)
        assert not rec.lost_contact
        got[a] = rec.ptv_true_fz_n
        assert rec.ptv_true_fz_n == pytest.approx(k * slope * 2 * a, rel=0.05)
    assert got[8e-3] / got[4e-3] == pytest.approx(2.0, rel=0.02)


def test_default_surface_is_calibrated_to_42_n():
    rec = SimulatedBench().contact_force_sweep(LissajousPath(4e-3, 4e-3, 4.0, 1.1, 0.0))
    assert rec.ptv_true_fz_n == pytest.approx(42.0, abs=1.0)


def test_sensor_noise_has_the_stated_sigma():
    b = SimulatedBench(BenchParams(force_noise_n=2.0))
    rec = b.contact_force_sweep(LissajousPath(4e-3, 4e-3, 4.0, 1.1, 0.0), duration_s=20.0,
                                rng=np.random.default_rng(3))
    resid = rec.samples[:, 3] - rec.true_fz_n
    assert np.std(resid) == pytest.approx(2.0, rel=0.15)
    assert abs(np.mean(resid)) < 0.5


# ------------------------------------------------------------------ engagement rule
@pytest.mark.parametrize("r_mm, expected", [(2.2, "engaged"), (2.3, "false_insert")])
def test_engagement_rule_is_the_capture_circle(r_mm, expected):
    b = SimulatedBench(_quiet())
    ctl = Scripted([(lambda o: True, Command(insert=True))])
    ang = 0.7
    res = b.run_trial(ctl, PATH, (r_mm * 1e-3 * math.cos(ang), r_mm * 1e-3 * math.sin(ang)))
    assert res.outcome == expected
    assert b.p.capture_radius_m == pytest.approx(2.25e-3)


def test_controller_sees_only_the_observation():
    b = SimulatedBench()
    ctl = Scripted([(lambda o: o.t_s > 0.2, Command(insert=True))])
    b.run_trial(ctl, PATH, (1e-3, 0.0))
    assert all(isinstance(o, Observation) for o in ctl.seen)
    assert set(Observation.__dataclass_fields__) == {"t_s", "wrench", "z_m", "z_done",
                                                      "table_moving"}
    dts = np.diff([o.t_s for o in ctl.seen])
    assert np.allclose(dts, 1 / 25.0)


@pytest.mark.parametrize("model", ["sampled", "converged"])
def test_peg_over_the_bore_has_no_force(model):
    b = SimulatedBench(_quiet(contact_model=model))
    # |e| < c: the whole face is over the bore, whatever the height
    w = b.static_wrench(np.array([[0.03e-3, 0.0]]), np.array([-1.0e-3]))
    assert np.all(w == 0.0)


@pytest.mark.parametrize("model", ["sampled", "converged"])
@pytest.mark.parametrize("d_mm", [0.8, 1.5, 2.1])
def test_slow_straight_approach_onto_the_chamfer_matches_the_cone(d_mm, model):
    """Closed form: a level, frictionless peg at offset d (c < d < w + c) first touches
    the 45° cone with its rim point at ρ0 = d + r, height −tan α (R + w − ρ0). Pressed
    Δ further, the force is along the cone normal n = (−sin α, 0, cos α) (towards the
    axis and up) with magnitude Δ cos α / (aᵀ C_rel a + c_loc), a = (n, q × n),
    q = (r, 0, 0), C_rel the mount plus the piece's vertical spring."""
    p = _quiet(z_speed_m_s=2e-3, surface=Surface(slope_y=0.0, waviness_amplitude_m=0.0),
               depth_limit_m=5e-3, contact_model=model)
    rtol = 1e-6 if model == "sampled" else 1e-4  # the converged solve's tolerance 1e-8 m
    b = SimulatedBench(p)
    ph = p.peg_hole
    r, R, w = ph.peg_radius_m, ph.hole_radius_m, ph.chamfer_width_m
    tan_a = ph.chamfer_height_m / ph.chamfer_width_m
    alpha = math.atan(tan_a)
    d = d_mm * 1e-3
    z_touch = -tan_a * (R + w - (d + r))
    assert b.contact_height((d, 0.0)) == pytest.approx(z_touch, abs=1e-12)
    target = z_touch - 0.3e-3
    ctl = Scripted([(lambda o: True, Command(z_target_m=target))])
    path = LissajousPath(1e-3, 1e-3, 1.0, 1.1, 0.0)  # the table never starts
    res = b.run_trial(ctl, path, (d, 0.0), start_height_m=z_touch + 0.1e-3, t_max_s=0.3)
    tr = res.trace
    n = np.array([-math.sin(alpha), 0.0, math.cos(alpha)])
    a = np.concatenate([n, np.cross([r, 0.0, 0.0], n)])
    crel = np.array(p.compliance)
    crel[2, 2] += 1.0 / p.contact_stiffness_n_m
    k = math.cos(alpha) / (a @ crel @ a + p.local_compliance_m_per_n)
    depth = z_touch - tr[:, 4]
    f = tr[:, 5:8]
    pressed = depth > 0.02e-3
    assert pressed.sum() > 20  # a slow approach: many steps in contact
    np.testing.assert_allclose(np.linalg.norm(f[pressed], axis=1), k * depth[pressed],
                               rtol=rtol)
    unit = f[pressed] / np.linalg.norm(f[pressed], axis=1)[:, None]
    np.testing.assert_allclose(unit, np.broadcast_to(n, unit.shape), atol=100 * rtol)
    assert np.all(np.linalg.norm(f[depth < -1e-9], axis=1) == 0.0)  # no force before


# ------------------------------------------------------------- table, delay, shutdown
def test_stop_takes_effect_after_the_delay():
    b = SimulatedBench(_quiet(stop_delay_s=0.19))
    ctl = Scripted([
        (lambda o: True, Command(table="start")),
        (lambda o: o.t_s >= 0.5, Command(table="stop")),
        (lambda o: not o.table_moving, Command(insert=True)),
    ])
    res = b.run_trial(ctl, PATH, FAR, start_height_m=1e-3)
    assert res.table_time_s - res.search_time_s == pytest.approx(0.19, abs=b.p.dt_max_s + 1e-9)
    assert res.n_search_movements == 1


def test_shutdown_after_force_above_limit_held_5_s():
    # slope 0.02: the rim contact persists up to ~800 N (c44 r fz < slope), so the
    # force is the rim stiffness times the depth
    b = SimulatedBench(_quiet(surface=Surface(slope_y=0.02, waviness_amplitude_m=0.0)))
    z0 = b.contact_height(FAR)
    ctl = Scripted([(lambda o: True, Command(z_target_m=z0 - 0.8e-3))])  # ~336 N
    res = b.run_trial(ctl, PATH, FAR, t_max_s=1.0)
    assert res.outcome == "shutdown"
    assert res.peak_force_n == pytest.approx(336.0, rel=0.02)
    ctl = Scripted([(lambda o: True, Command(z_target_m=z0 - 0.6e-3))])  # ~252 N
    res = b.run_trial(ctl, PATH, FAR, t_max_s=1.0)
    assert res.outcome == "timeout"


def test_default_trial_from_a_far_corner_is_a_multi_second_search():
    # its speed is measured in `make bench` (studies/bench_engagement.py), never here
    res = SimulatedBench().run_trial(ForceStrategy(), PATH, (4e-3, -4e-3))
    assert res.table_time_s > 1.0  # a real multi-second search, not a trivial one
    assert res.n_search_movements > 1


# ---------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kw, match", [
    ({"contact_stiffness_n_m": -1.0}, "contact_stiffness_n_m must be > 0"),
    ({"stop_delay_s": -0.1}, "stop_delay_s must be >= 0"),
    ({"sample_rate_hz": 0.0}, "sample_rate_hz must be > 0"),
    ({"sample_rate_hz": -25.0}, "sample_rate_hz must be > 0"),
    ({"force_noise_n": math.nan}, "force_noise_n must be a finite"),
    ({"friction_coefficient": -0.1}, r"friction_coefficient must be in \[0, 2\]"),
])
def test_bench_rejects_non_physical_parameters(kw, match):
    with pytest.raises(ParameterError, match=match):
        BenchParams(**kw)


def test_compliance_must_be_symmetric_psd_and_finite():
    c = mount_compliance()
    bad = c.copy()
    bad[0, 0] = -1e-6
    with pytest.raises(ParameterError, match="positive semidefinite"):
        BenchParams(compliance=bad)
    asym = c.copy()
    asym[0, 1] += 1e-5
    with pytest.raises(ParameterError, match="symmetric"):
        check_compliance("compliance", asym)
    # positive diagonal but an indefinite matrix
    ind = np.diag([1.0, 1, 1, 1, 1, 1]) * 1e-6
    ind[0, 1] = ind[1, 0] = 2e-6
    with pytest.raises(ParameterError, match="smallest eigenvalue"):
        check_compliance("compliance", ind)
    nan = c.copy()
    nan[2, 2] = math.nan
    with pytest.raises(ParameterError, match="finite"):
        check_compliance("compliance", nan)
    with pytest.raises(ParameterError, match="6x6"):
        check_compliance("compliance", np.eye(3))
    with pytest.raises(ParameterError, match="lateral_m_per_n must be > 0"):
        mount_compliance(lateral_m_per_n=-1e-5)


class _LinePath:
    """A path object that is not a LissajousPath: straight line along x at 5 mm/s."""

    def position(self, t):
        t = np.asarray(t, float)
        return 5e-3 * t, np.zeros_like(t)

    def velocity(self, t):
        t = np.asarray(t, float)
        return np.full_like(t, 5e-3), np.zeros_like(t)


def test_table_follows_any_path_object():
    b = SimulatedBench(_quiet())
    ctl = Scripted([(lambda o: True, Command(table="start")),
                    (lambda o: o.t_s >= 1.0, Command(table="stop"))])
    res = b.run_trial(ctl, _LinePath(), FAR, start_height_m=1e-3, t_max_s=2.0)
    tr = res.trace
    x, y = _LinePath().position(tr[:, 1])
    # no contact (peg 1 mm above the surface): the tip offset is p - c(tau) exactly
    np.testing.assert_allclose(tr[:, 2], FAR[0] - x, atol=1e-15)
    np.testing.assert_allclose(tr[:, 3], FAR[1] - y, atol=1e-15)
    # started at the first sample (0.04 s), stopped at 1.0 s + t_d
    assert res.table_time_s == pytest.approx(1.0 + 0.19 - 0.04, abs=2e-3)
    rec = b.contact_force_sweep(_LinePath(), duration_s=2.0)  # no a_m: sampled extent
    assert not rec.lost_contact


@pytest.mark.parametrize("model", ["sampled", "converged"])
def test_protective_stop_is_located_inside_the_step_and_rules_are_options(model):
    """The force limit is checked at every physics step and its crossing located
    inside the step: a move to ~840 N stops at the 500 N limit, not where the step
    or sample period ended. ``stop_rule`` "paper" keeps only the paper's rule (shut
    down after ~5 s above 280 N), "force_limit" only the instant stop."""
    surf = Surface(slope_y=0.02, waviness_amplitude_m=0.0)
    for rule, deep, t_max, outcome, cause, peak in (
            ("both", 2.0e-3, 1.0, "shutdown", "force_limit", 500.0),
            ("paper", 0.8e-3, 6.0, "shutdown", "force_hold", 336.0),
            ("force_limit", 0.8e-3, 6.0, "timeout", "", 336.0)):
        b = SimulatedBench(_quiet(surface=surf, stop_rule=rule, contact_model=model))
        z0 = b.contact_height(FAR)
        ctl = Scripted([(lambda o: True, Command(z_target_m=z0 - deep))])
        res = b.run_trial(ctl, PATH, FAR, t_max_s=t_max)
        assert (res.outcome, res.shutdown_cause) == (outcome, cause), rule
        assert res.peak_force_n == pytest.approx(peak, rel=0.02), rule
    with pytest.raises(ParameterError, match="stop_rule must be one of"):
        BenchParams(stop_rule="never")
