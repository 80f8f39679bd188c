"""Path families and robot limits: analytic oracles (arc length, Eq 3.7/3.9, the
trapezoidal move), derivative consistency, coverage geometry, bad input."""

import math

import numpy as np
import pytest

from pegvib_opt.errors import ParameterError
from pegvib_opt.geometry import PegHole, ToleranceBox, Uncertainty
from pegvib_opt.paths import (
    LimitViolation,
    LissajousDesign,
    RasterDesign,
    RobotLimits,
    Scene,
    SpiralDesign,
    WaypointDesign,
    read_waypoints_csv,
)
from pegvib_opt.paths.spiral import spiral_arc_length
from pegvib_opt.search.coverage import first_hit_times
from pegvib_opt.search.vibration import frequency_limits

PH = PegHole()
T = PH.tolerance_box()
U = Uncertainty.symmetric_mm(5.59)
LIM = RobotLimits.from_peg_hole(PH)
SC = Scene(U, T, LIM)


def _designs():
    sq = np.array([[3e-3, 3e-3], [-3e-3, 3e-3], [-3e-3, -3e-3], [3e-3, -3e-3]])
    return [LissajousDesign(1.1, 0.0, 4.0), SpiralDesign(3e-3), SpiralDesign(2e-3, mode="angular"),
            RasterDesign(3e-3), RasterDesign(2.5e-3, 0.6), WaypointDesign(sq)]


def test_generalised_eqs_reduce_to_paper_for_lissajous():
    """D/t_d and v_i tan α divided by √(A²+(kB)²) are the paper's Eqs 3.7 and 3.9."""
    a = b = 4e-3
    k = 1.1
    ref = frequency_limits(a_m=a, b_m=b, k=k, delay_s=0.19, insertion_speed_m_s=0.05,
                           chamfer=PH.chamfer, peg_hole=PH)
    norm = math.hypot(a, k * b)
    assert LIM.delay_speed_limit_m_s / norm == pytest.approx(ref.delay_rad_s, rel=1e-12)
    assert LIM.chamfer_speed_limit_m_s / norm == pytest.approx(ref.chamfer_rad_s, rel=1e-12)


def test_windowed_stop_travel_matches_brute_force():
    p = LissajousDesign(1.1, 0.3, 4.0).build(SC)
    rep = LIM.report(p, t_end_s=6.0, dt_s=2e-4)
    t = np.linspace(0, 6.0, 30001)
    x, y = p.position(t)
    lag = int(round(0.19 / (t[1] - t[0])))
    seg = np.hypot(np.diff(x), np.diff(y))
    s = np.concatenate(([0], np.cumsum(seg)))
    assert rep.stop_travel_m == pytest.approx(np.max(s[lag:] - s[:-lag]), rel=2e-3)
    assert rep.stop_travel_m < LIM.delay_speed_limit_m_s * 0.19 * 1.0001


def test_violation_names_limit_and_amount():
    p = LissajousDesign(1.1, 0.0, 8.0).build(SC)
    with pytest.raises(LimitViolation, match=r"stop delay \(Eq 3.7'\).*exceeds.*by"):
        LIM.check(p)
    with pytest.raises(LimitViolation, match="speed_m_s = 0.03 m/s exceeds the limit"):
        SpiralDesign(3e-3, speed_m_s=0.03).build(SC)


@pytest.mark.parametrize("i", range(6))
def test_built_families_respect_limits_and_derivatives(i):
    p = _designs()[i].build(SC)
    rep = LIM.check(p)
    assert rep.peak_accel_m_s2 <= LIM.max_accel_m_s2 * (1 + 1e-6)
    t_end = min(p.duration_s, 3.0)
    t = np.linspace(0.0, t_end, 20001)
    x, y = p.position(t)
    vx, vy = p.velocity(t)
    dt = t[1] - t[0]
    # velocity is the derivative of position (central differences)
    fx = np.gradient(x, dt)
    fy = np.gradient(y, dt)
    scale = max(np.max(np.hypot(vx, vy)), 1e-9)
    assert np.max(np.hypot(fx - vx, fy - vy)[2:-2]) < 0.02 * scale
    if getattr(p, "starts_from_rest", False):
        assert math.hypot(*[float(v) for v in p.velocity(0.0)]) < 1e-9


def test_spiral_length_is_the_closed_form():
    # without a jerk limit the spiral is the curve itself (the jerk filter, which cuts
    # its tight centre a little, is tested below)
    d = SpiralDesign(3e-3)
    sc = Scene(U, T, RobotLimits.from_peg_hole(PH, max_jerk_m_s3=None))
    p = d.build(sc)
    b = 3e-3 / (2 * math.pi)
    phi_end = d.end_radius_m(sc) / b
    t = np.linspace(0.0, p.duration_s, 200001)
    x, y = p.position(t)
    poly = float(np.sum(np.hypot(np.diff(x), np.diff(y))))
    assert poly == pytest.approx(float(spiral_arc_length(phi_end, b)), rel=1e-4)


def test_ruckig_move_is_the_trapezoid_without_jerk_limit():
    lim = RobotLimits.from_peg_hole(PH, max_jerk_m_s3=None)
    sc = Scene(U, T, lim)
    pts = np.array([[5e-3, 0.0]])
    p = WaypointDesign(pts).build(sc)
    v, a, L = lim.design_speed_m_s, lim.max_accel_m_s2, 5e-3
    assert p.duration_s == pytest.approx(L / v + v / a, rel=1e-9)


def test_raster_covers_u_and_stays_in_it():
    p = RasterDesign(3e-3).build(SC)
    _, x, y = p.nodes()
    x0, x1, y0, y1 = U.bounds_m
    assert x.min() >= x0 - 1e-12 and x.max() <= x1 + 1e-12
    assert y.min() >= y0 - 1e-12 and y.max() <= y1 + 1e-12
    _, _, f = first_hit_times(p.sampled(), T, U, t_max_s=p.duration_s)
    assert np.all(np.isfinite(f))
    # the spiral with pitch <= T and one pitch of overshoot covers U too
    s = SpiralDesign(3e-3).build(SC)
    _, _, f = first_hit_times(s.sampled(), T, U, t_max_s=s.duration_s)
    assert np.all(np.isfinite(f))


def test_path_runs_back_after_its_end():
    p = RasterDesign(3e-3).build(SC)
    T_ = p.duration_s
    for tau in (0.1, 0.7):
        a = np.array(p.position(T_ - tau))
        b = np.array(p.position(T_ + tau))
        assert np.allclose(a, b)
        va = np.array(p.velocity(T_ - tau))
        vb = np.array(p.velocity(T_ + tau))
        assert np.allclose(va, -vb)


def test_bad_input_is_one_named_error(tmp_path):
    with pytest.raises(ParameterError, match="pitch_m must be > 0"):
        SpiralDesign(0.0)
    with pytest.raises(ParameterError, match="pitch_m must be <= the footprint"):
        SpiralDesign(5e-3).build(SC)
    with pytest.raises(ParameterError, match="spacing_m must be <= the footprint width"):
        RasterDesign(3.5e-3).build(SC)
    with pytest.raises(ParameterError, match="waypoint 1 .* must lie in U"):
        WaypointDesign(np.array([[1e-3, 0.0], [9e-3, 0.0]])).build(SC)
    for kw in ({"max_speed_m_s": 0.0}, {"max_accel_m_s2": -1.0}, {"stop_delay_s": 0.0},
               {"sensor_rate_hz": 0.0}, {"max_jerk_m_s3": 0.0}):
        name = next(iter(kw))
        with pytest.raises(ParameterError, match=f"{name} must be > 0"):
            RobotLimits(**kw)
    f = tmp_path / "w.csv"
    f.write_text("x_mm,y_mm\n1,2\n-3,4\n")
    assert np.allclose(read_waypoints_csv(f), [[1e-3, 2e-3], [-3e-3, 4e-3]])
    f.write_text("a,b\nx,y\n")
    with pytest.raises(ParameterError, match="x_mm, y_mm"):
        read_waypoints_csv(f)


def test_narrow_u_inside_t_gives_a_trivial_search():
    sc = Scene(Uncertainty.symmetric_mm(1.0), ToleranceBox.from_mm(3.18), LIM)
    p = RasterDesign(3e-3).build(sc)
    assert p.length_m < 0.5e-3  # only the 2 % margin around the centre
    _, _, f = first_hit_times(p.sampled(), sc.tolerance, sc.uncertainty, t_max_s=1.0)
    assert np.all(f == 0.0)


def test_capture_rule_is_stricter_and_checked():
    cap = RobotLimits.from_peg_hole(PH, stop_rule="capture")
    assert cap.delay_speed_limit_m_s == pytest.approx(
        PH.tolerance_circle_diameter_m / math.sqrt(2) / (0.19 + 1 / 25))
    assert cap.design_speed_m_s < LIM.design_speed_m_s
    p = LissajousDesign(1.1, 0.0, 4.0).build(SC)  # legal under the paper's rule
    with pytest.raises(LimitViolation, match=r"capture \(Eq 3.7''\).*exceeds"):
        cap.check(p)
    with pytest.raises(ParameterError, match="stop_rule must be"):
        RobotLimits(stop_rule="x")


def test_robot_limits_from_a_shallow_chamfer_use_the_angle_from_the_face():
    # issue 22: a 2.2 mm × 0.8 mm chamfer gets v_i tan α = 50·0.8/2.2 = 18.18 mm/s
    # (α from the part face), not 50·2.2/0.8 = 137.5 mm/s (α from the hole axis)
    ph = PegHole.from_mm(12.7, 12.65, 2.2, 0.8)
    lim = RobotLimits.from_peg_hole(ph)
    assert lim.chamfer_speed_limit_m_s == pytest.approx(0.05 * 0.8 / 2.2, rel=1e-12)
    assert lim.chamfer == ph.chamfer
    assert lim.capture_diameter_m == pytest.approx(2 * (2.2e-3 + 0.05e-3), rel=1e-12)
    assert RobotLimits.from_mm(chamfer_width_mm=2.2, chamfer_height_mm=0.8).chamfer == ph.chamfer
    assert lim.to_dict()["chamfer_angle_from_face_deg"] == pytest.approx(
        math.degrees(math.atan(0.8 / 2.2)))


# ------------------------------------------------------------ stop rule, any direction
class _Line:
    """A straight pass c(t) = c0 + v u t (the shape of every hit in the rule)."""

    def __init__(self, c0, u, v):
        self.c0, self.u, self.v = np.asarray(c0, float), np.asarray(u, float), float(v)

    def position(self, t):
        t = np.asarray(t, float)
        return self.c0[0] + self.u[0] * self.v * t, self.c0[1] + self.u[1] * self.v * t


def test_chord_rule_matches_simulated_stops_on_random_hits():
    from pegvib_opt.paths.capture import chord_ahead_m, min_chord_m, stop_inside

    rng = np.random.default_rng(7)
    r = PH.tolerance_circle_diameter_m / 2.0
    half = T.tx_m / 2.0
    n = 4000
    psi = rng.uniform(-math.pi, math.pi, n)
    u = np.column_stack((np.cos(psi), np.sin(psi)))
    nrm = np.column_stack((-u[:, 1], u[:, 0]))
    # offsets p = 0, passes at a random lateral distance within the box's sweep, from afar
    w = T.tx_m * np.abs(np.sin(psi)) + T.ty_m * np.abs(np.cos(psi))
    lat = rng.uniform(-0.5, 0.5, n) * w
    c0 = lat[:, None] * nrm - 0.02 * u
    # first box hit: the slab entry of c0 + λu into [−T/2, T/2]² (λ = travel to the hit)
    with np.errstate(divide="ignore", invalid="ignore"):
        l1 = (-half - c0) / u
        l2 = (half - c0) / u
    lam = np.max(np.where(np.isfinite(l1), np.minimum(l1, l2), -np.inf), axis=1)
    q = c0 + lam[:, None] * u  # relative position at the hit (on the box's entering face)
    assert np.all(np.max(np.abs(q), axis=1) <= half * (1 + 1e-9))
    s = rng.uniform(0.0, 2.0 * T.tx_m, n)  # travel during the stop window
    speed = 0.02
    predicted = s <= chord_ahead_m(q, u, r)
    simulated = np.array([stop_inside(_Line(c0[i], u[i], speed), np.zeros((1, 2)),
                                      [lam[i] / speed], s[i] / speed, r)[0] for i in range(n)])
    # exact agreement except within rounding of the boundary
    close = np.abs(s - chord_ahead_m(q, u, r)) < 1e-12
    assert np.array_equal(predicted[~close], simulated[~close])
    # the shortest chord ahead of a hit: T along an axis (T2 inscribed in T1), 0 off them
    chords = chord_ahead_m(q, u, r)
    assert min_chord_m(0.0, T.tx_m, T.ty_m, r) == pytest.approx(T.tx_m, rel=1e-12)
    assert min_chord_m(math.pi / 2, T.tx_m, T.ty_m, r) == pytest.approx(T.tx_m, rel=1e-12)
    assert np.all(min_chord_m(psi, T.tx_m, T.ty_m, r) == 0.0)  # random ψ: never on an axis
    # the random hits come arbitrarily close to it, and the old premise (chord >= T for
    # every hit) fails for a large share of them
    assert chords.min() < 0.02 * T.tx_m
    assert np.mean(chords < T.tx_m - 1e-12) > 0.1


def test_strict_capture_rule_refuses_diagonal_and_accepts_an_axis_pass():
    from pegvib_opt.paths.capture import min_chord_m

    lim = RobotLimits.from_peg_hole(PH, stop_rule="capture_strict", max_jerk_m_s3=None)
    r = PH.tolerance_circle_diameter_m / 2.0
    w = lim.stop_window_s
    for psi in (0.0, math.pi / 2, -math.pi, 0.3, math.pi / 4, 2.0):
        L = float(min_chord_m(psi, T.tx_m, T.ty_m, r))
        for factor, ok in ((0.999, True), (1.01, False)):
            v = L * factor / w if L > 0 else 1e-3 * factor
            t = np.linspace(0.0, 2.0, 2001)
            u = np.array([math.cos(psi), math.sin(psi)])
            from pegvib_opt.paths import TabulatedPath
            path = TabulatedPath("line", {}, t, u[0] * v * t, u[1] * v * t,
                                 np.full_like(t, u[0] * v), np.full_like(t, u[1] * v),
                                 np.zeros_like(t), np.zeros_like(t))
            rep = lim.report(path, t_end_s=1.5)
            assert rep.ok == (ok and L > 0), (psi, factor, rep.violations())
