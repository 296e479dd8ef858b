"""How fast the swing leg's joints must move for a re-planned swing (paper Sec. III-A)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from hrpstop.control.swing import CubicSegment, pose4
from hrpstop.pattern.gait import FootstepPlan
from hrpstop.robots.description import RobotDescription

if TYPE_CHECKING:
    from hrpstop.control.walking import WalkingController

__all__ = ["leg_columns", "replan_speed_ratio"]


def leg_columns(
    robot: RobotDescription, model: pin.Model
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each leg's velocity columns in ``model`` and their joints' velocity limits [rad/s]."""
    vel = dict(zip(robot.joint_names, robot.velocity_limits, strict=True))
    out = {}
    for foot in robot.feet:
        joint = model.frames[model.getFrameId(foot.sole_site)].parentJoint
        chain = [j for j in model.supports[joint] if j > 1]  # skip universe and base
        out[foot.side] = (
            np.array([model.joints[j].idx_v for j in chain]),
            np.array([vel[model.names[j]] for j in chain]),
        )
    return out


def replan_speed_ratio(
    controller: WalkingController, plan: FootstepPlan, n_samples: int = 20
) -> float:
    """Joint-speed need of re-planning the swing foot to ``plan``, without installing it.

    For a foot in mid-swing whose landing would change, the cubic re-plan from its
    current position and velocity is sampled; each sampled foot velocity is mapped
    to the swing leg's joint rates with the leg Jacobian at the current
    configuration (the base taken as still). The result is the largest ratio of a
    joint rate to its velocity limit: above 1 the re-planned step cannot be
    executed within the limits (paper Sec. III-A: "the joint angular velocity of
    the swing leg goes over the limit"). 0 when no foot is in the air.
    """
    t = controller.generator.time
    worst = 0.0
    controller.ik.update()
    for side, traj in controller.feet.items():
        step = controller._swinging_step(plan, side, t)
        if step is None or not traj.is_swinging(t):
            continue
        p0, v0 = traj.sample(t)
        seg = CubicSegment.toward(
            p0, v0, pose4(step.target), t, step.landing_time, controller.config.lift_height
        )
        cols, limits = controller._leg_columns[side]
        jac = controller.ik.foot_jacobian(side)[:, cols]
        for tt in np.linspace(t, step.landing_time, n_samples):
            _, rate = seg.sample(tt)
            twist = np.array([rate[0], rate[1], rate[2], 0.0, 0.0, rate[3]])
            qdot = np.linalg.lstsq(jac, twist, rcond=None)[0]
            worst = max(worst, float(np.max(np.abs(qdot) / limits)))
    return worst
