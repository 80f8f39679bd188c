"""Amplitudes and frequency limits (Eqs 3.3–3.11) against hand-computed values."""

import math

import pytest

from pegvib_opt import ParameterError
from pegvib_opt.geometry import Chamfer, PegHole, ToleranceBox, Uncertainty
from pegvib_opt.search.vibration import amplitudes, frequency_limits, max_lateral_speed


def test_table_3_1_tolerance():
    ph = PegHole.from_mm(12.7, 12.65, 2.2, 2.2)
    assert ph.tolerance_circle_diameter_m == pytest.approx(2 * (2.2 + 0.05) * 1e-3)
    assert ph.tolerance_box().tx_m == pytest.approx(4.5e-3 / math.sqrt(2))
    assert ph.chamfer.angle_from_face_rad == pytest.approx(math.pi / 4)


def test_example_1_amplitudes_equal_sign_and_safety_factor():
    amp = amplitudes(Uncertainty.symmetric_mm(5.59), ToleranceBox.from_mm(3.18))
    assert amp.a_m == pytest.approx((5.59 - 3.18 / 2) * 1e-3)
    assert amp.b_m == pytest.approx(4.0e-3)
    amp2 = amplitudes(Uncertainty.symmetric_mm(5.59), ToleranceBox.from_mm(3.18),
                      safety_factor=1.25)
    assert amp2.a_m == pytest.approx(1.25 * amp.a_m)


def test_asymmetric_uncertainty_takes_the_larger_side():
    u = Uncertainty(3e-3, 5e-3, 2e-3, 1e-3)
    amp = amplitudes(u, ToleranceBox(2e-3, 1e-3))
    assert amp.a_m == pytest.approx(4e-3)
    assert amp.b_m == pytest.approx(1.5e-3)


def test_tolerance_containing_uncertainty_gives_zero_amplitude():
    amp = amplitudes(Uncertainty.symmetric_mm(1.0), ToleranceBox.from_mm(3.18))
    assert amp.a_m == 0.0 and amp.b_m == 0.0


def test_chapter_4_bench_frequency_limits():
    # Eq 3.7 and 3.9 evaluated by hand with the chapter-4 numbers (paper: ~4 and 8.4 rad/s)
    a = b = 4e-3
    k = 1.1
    norm = math.sqrt(a**2 + (k * b) ** 2)
    lim = frequency_limits(a_m=a, b_m=b, k=k, delay_s=0.19, insertion_speed_m_s=0.05,
                           chamfer=Chamfer.from_angle(math.radians(45)))
    assert lim.delay_rad_s == pytest.approx(2 * (2.2e-3 + 0.05e-3) / (0.19 * norm))
    assert lim.chamfer_rad_s == pytest.approx(0.05 / norm)
    assert lim.delay_rad_s == pytest.approx(4.0, abs=0.05)
    assert lim.chamfer_rad_s == pytest.approx(8.4, abs=0.05)
    assert lim.omega_rad_s == lim.delay_rad_s
    assert "3.7" in lim.binding
    assert math.isinf(lim.resonance_rad_s)


def test_resonance_binds_when_natural_frequency_is_low():
    lim = frequency_limits(a_m=4e-3, b_m=4e-3, k=1.1, delay_s=0.19, insertion_speed_m_s=0.05,
                           chamfer=Chamfer.from_angle(math.radians(45)), natural_frequency_rad_s=6.0)
    assert lim.omega_rad_s == 3.0 and "3.10" in lim.binding


def test_max_lateral_speed_eq_3_5():
    assert max_lateral_speed(3e-3, 2e-3, 5.0, 2.0) == pytest.approx(5.0 * 5e-3)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"k": 0.0}, "k"),
        ({"k": -1.0}, "k"),
        ({"delay_s": 0.0}, "delay_s"),
        ({"delay_s": math.nan}, "delay_s"),
        ({"insertion_speed_m_s": -0.05}, "insertion_speed_m_s"),
        ({"chamfer": 0.7}, "chamfer must be a Chamfer"),
        ({"a_m": -1e-3}, "a_m"),
        ({"b_m": math.inf}, "b_m"),
        ({"natural_frequency_rad_s": 0.0}, "natural_frequency_rad_s"),
    ],
)
def test_frequency_limits_bad_input(kwargs, name):
    base = dict(a_m=4e-3, b_m=4e-3, k=1.1, delay_s=0.19, insertion_speed_m_s=0.05,
                chamfer=Chamfer.from_angle(0.7))
    base.update(kwargs)
    with pytest.raises(ParameterError, match=name):
        frequency_limits(**base)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_geometry_bad_sizes(bad):
    with pytest.raises(ParameterError, match="tx_mm"):
        ToleranceBox.from_mm(bad)
    with pytest.raises(ParameterError, match="half_x_mm"):
        Uncertainty.symmetric_mm(bad)
    with pytest.raises(ParameterError, match="hole_radius_mm"):
        PegHole.from_mm(hole_radius_mm=bad)


def test_peg_must_be_smaller_than_hole():
    with pytest.raises(ParameterError, match="peg_radius_m must be <"):
        PegHole.from_mm(12.7, 12.8)


def test_safety_factor_range():
    with pytest.raises(ParameterError, match=r"safety_factor must be in \[1, 10\]"):
        amplitudes(Uncertainty.symmetric_mm(5), ToleranceBox.from_mm(3), safety_factor=0.5)


def test_amplitudes_type_errors():
    with pytest.raises(ParameterError, match="uncertainty must be"):
        amplitudes(5.59, ToleranceBox.from_mm(3))
    with pytest.raises(ParameterError, match="tolerance must be"):
        amplitudes(Uncertainty.symmetric_mm(5.59), 3.18)


# ---------------------------------------------------------------- one chamfer type
def test_chamfer_angle_is_measured_from_the_part_face():
    # a 2.2 mm wide, 0.8 mm deep chamfer: its surface makes atan(0.8/2.2) = 19.98° with
    # the face and 70.02° with the hole axis; only the first is stored
    c = Chamfer.from_mm(2.2, 0.8)
    assert c.angle_from_face_rad == pytest.approx(math.atan(0.8 / 2.2), rel=1e-15)
    assert c.angle_from_axis_rad == pytest.approx(math.pi / 2 - c.angle_from_face_rad, rel=1e-14)
    assert Chamfer.from_angle(c.angle_from_face_rad, c.width_m).height_m == pytest.approx(
        c.height_m, rel=1e-14)
    assert PegHole.from_mm(12.7, 12.65, 2.2, 0.8).chamfer == c
    with pytest.raises(ParameterError, match="angle_from_face_rad"):
        Chamfer.from_angle(math.pi / 2)


def test_eq_3_9_with_a_shallow_chamfer():
    # Eq 3.9: ω < v_i tan α / √(A² + (kB)²), α from the part face (v_t = v_i sin α −
    # v_l cos α ≥ 0 with v_l the lateral speed). 2.2 × 0.8 mm: v_i tan α = 50·0.8/2.2
    # = 18.18 mm/s (atan(w/h), the angle from the axis, would give 137.5 mm/s)
    ph = PegHole.from_mm(12.7, 12.65, 2.2, 0.8)
    a = b = 4e-3
    k = 1.1
    norm = math.hypot(a, k * b)
    lim = frequency_limits(a_m=a, b_m=b, k=k, delay_s=0.19, insertion_speed_m_s=0.05,
                           peg_hole=ph)
    assert lim.chamfer_rad_s * norm == pytest.approx(0.05 * 0.8 / 2.2, rel=1e-12)
    # Eq 3.7 uses the chamfer's width only: D = 2(w + cR) with w = 2.2 mm
    assert lim.delay_rad_s == pytest.approx(2 * (2.2e-3 + 0.05e-3) / (0.19 * norm), rel=1e-12)
