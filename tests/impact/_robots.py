"""Shared set-up of the impact tests against Pinocchio: random serial robots
(:func:`random_robot`) and the contact point's Jacobian and frame from Pinocchio alone."""

import pytest

from .test_manipulator import random_robot

__all__ = ["random_robot", "pin_contact"]


def pin_contact(robot, q, eTp):
    """Pinocchio's model and data, the contact Jacobian (world-aligned, linear) and the
    contact rotation (columns n, t, t') of ``robot`` at ``q`` with impact frame ``eTp``."""
    pin = pytest.importorskip("pinocchio")
    model, fid = robot.to_pinocchio()
    f = model.frames[fid]
    cid = model.addFrame(pin.Frame("contact", f.parentJoint, fid,
                                   f.placement * pin.SE3(eTp[:3, :3], eTp[:3, 3]), pin.FrameType.OP_FRAME))
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    Jc = pin.getFrameJacobian(model, data, cid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
    return model, data, Jc, data.oMf[cid].rotation
