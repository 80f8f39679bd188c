"""Trace-formula mass matrix against Pinocchio's CRBA (independent oracle)."""

import math

import numpy as np
import pytest

from pegvib_opt.errors import ParameterError
from pegvib_opt.impact.manipulator import DHJoint, LinkInertia, SerialManipulator, pseudo_inertia
from pegvib_opt.impact.scara import ScaraParameters, scara_manipulator

pin = pytest.importorskip("pinocchio")


def _rand_inertia(rng):
    R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    p = rng.uniform(0.05, 1.0, 3)
    inertia = R @ np.diag([p[1] + p[2], p[0] + p[2], p[0] + p[1]]) @ R.T
    return LinkInertia(rng.uniform(0.3, 8.0), tuple(rng.normal(size=3) * 0.3), tuple(map(tuple, inertia)))


def random_robot(rng, n, kinds=None):
    kinds = kinds or "".join(rng.choice(["R", "P"], size=n))
    joints = tuple(
        DHJoint(k, rng.uniform(-math.pi, math.pi), rng.normal() * 0.4, rng.normal() * 0.4,
                rng.uniform(-math.pi, math.pi), _rand_inertia(rng), rng.uniform(0.0, 0.2))
        for k in kinds)
    R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    R *= np.sign(np.linalg.det(R))
    tool = np.eye(4)
    tool[:3, :3], tool[:3, 3] = R, rng.normal(size=3) * 0.1
    return SerialManipulator(joints, tuple(map(tuple, tool)))


def _pin_M(model, data, q):
    M = pin.crba(model, data, q)
    return np.triu(M) + np.triu(M, 1).T


def _rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


@pytest.mark.parametrize("seed,kinds", [(1, "RPRRP"), (2, "PRR"), (3, "RRPR"), (4, "RRRRRR"),
                                        (5, "PPRPR"), (6, "RPPRRPR")])
def test_mass_matrix_matches_pinocchio_random_dh(seed, kinds):
    rng = np.random.default_rng(seed)
    robot = random_robot(rng, len(kinds), kinds)
    model, fid = robot.to_pinocchio()
    data = model.createData()
    for _ in range(25):
        q = rng.uniform(-math.pi, math.pi, robot.n)
        assert _rel(robot.mass_matrix(q), _pin_M(model, data, q)) < 1e-9
        pin.framesForwardKinematics(model, data, q)
        assert np.allclose(robot.forward_kinematics(q), data.oMf[fid].homogeneous, atol=1e-12)


def test_mass_matrix_matches_pinocchio_scara():
    rng = np.random.default_rng(7)
    for params in (ScaraParameters(), ScaraParameters(m13_kg=7.0, m22_kg=2.5, I1_kgm2=0.3, I3_kg=0.4)):
        robot = scara_manipulator(params)
        model, _ = robot.to_pinocchio()
        data = model.createData()
        for _ in range(50):
            q = np.array([rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(0, 0.3), rng.uniform(-3, 3)])
            assert _rel(robot.mass_matrix(q), _pin_M(model, data, q)) < 1e-9


def test_kinetic_energy_is_half_qMq_and_positive():
    rng = np.random.default_rng(3)
    robot = random_robot(rng, 4)
    model, _ = robot.to_pinocchio()
    data = model.createData()
    for _ in range(10):
        q, qd = rng.normal(size=4), rng.normal(size=4)
        K = robot.kinetic_energy(q, qd)
        assert K > 0
        assert math.isclose(K, pin.computeKineticEnergy(model, data, q, qd), rel_tol=1e-9)


def test_pseudo_inertia_round_trip_and_point_mass():
    # a point mass at c: J = m [c c^T, c; c^T, 1]
    J = pseudo_inertia(2.0, (0.1, -0.2, 0.3), np.zeros((3, 3)))
    c = np.array([0.1, -0.2, 0.3, 1.0])
    assert np.allclose(J, 2.0 * np.outer(c, c))
    rng = np.random.default_rng(0)
    li = _rand_inertia(rng)
    back = LinkInertia.from_pseudo_inertia(li.pseudo_inertia)
    assert np.allclose(back.com_m, li.com_m) and np.allclose(back.inertia_com_kgm2, li.inertia_com_kgm2)


@pytest.mark.parametrize("kw,word", [
    ({"mass_kg": 0.0}, "mass_kg"), ({"mass_kg": -1.0}, "mass_kg"), ({"mass_kg": float("nan")}, "mass_kg"),
    ({"mass_kg": 1.0, "inertia_com_kgm2": ((1, 0, 0), (0, 1, 0), (0, 0, 5))}, "triangle"),
    ({"mass_kg": 1.0, "com_m": (0, 0)}, "com_m"),
])
def test_bad_link_inertia(kw, word):
    with pytest.raises(ParameterError, match=word):
        LinkInertia(**kw)


def test_bad_joint_kind_and_q_size():
    li = LinkInertia(1.0)
    with pytest.raises(ParameterError, match="kind"):
        DHJoint("X", 0, 0, 0, 0, li)
    robot = SerialManipulator((DHJoint("R", 0, 1, 0, 0, li),))
    with pytest.raises(ParameterError, match="q must have 1"):
        robot.mass_matrix([0.0, 1.0])
    with pytest.raises(ParameterError, match="finite"):
        robot.mass_matrix([float("nan")])
