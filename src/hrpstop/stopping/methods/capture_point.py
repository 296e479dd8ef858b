r"""``capture-point``: step onto the instantaneous capture point, as early as the leg allows.

A capturability baseline (Pratt et al. 2006; Koolen et al. 2012), on the same
pattern generator as the other methods so that only the choice of the stopping
step differs. At the command tick the divergent component of motion of the
cart, :math:`\xi = c + \dot c / \omega`, is read in the support foot's frame. While
the support foot holds the ZMP at :math:`p`, it runs away as
:math:`\xi(T) = p + (\xi_0 - p)\, e^{\omega (T - t_c)}`. Landing the swing foot on
:math:`\xi(T)` makes the robot 0-step capturable from then on (N = 1 from the
command). The earliest landing time is best (the capture point only grows), so
T_s1 is the first time on the 5 ms grid, from the paper's re-plan time after the
command (:data:`hrpstop.constants.PAPER_REPLAN_TIME`, 0.1 s: the stop controller
keeps the original step of a sooner landing), whose step
(clipped to the step-length limits) the swing leg can reach within its joint
velocity limits (:meth:`hrpstop.control.walking.WalkingController.replan_speed_ratio`).
The step width stays fixed, like the other methods; the lateral capture error at
landing is reported in ``details``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hrpstop.constants import PAPER_REPLAN_TIME
from hrpstop.maps.config import GridSpec
from hrpstop.stopping.methods import StepChoice, StopMethod, original_step, register_method

MIN_SWING = PAPER_REPLAN_TIME  # [s] shortest time from the command to a landing


@register_method("capture-point")
class CapturePointMethod(StopMethod):
    """Land on the instantaneous capture point at the earliest reachable time."""

    def choose(
        self, controller: Any, step_index: int, s1_request: float | None = None
    ) -> StepChoice:
        """The earliest reachable capture step."""
        plan = controller.plan
        gen = controller.generator
        step = plan.steps[step_index]
        support = plan.support_pose(step_index)
        omega = gen.gains.params.omega
        c, s = math.cos(support.yaw), math.sin(support.yaw)
        rot = np.array([[c, s], [-s, c]])  # world -> support frame
        state = gen.controller.state
        xi = rot @ (state[0] + state[1] / omega - support.xy)  # DCM in the support frame [m]
        tc = gen.time - step.liftoff_time
        _, lateral = support.relative(step.target)
        dt = gen.dt
        k0 = max(1, math.ceil(MIN_SWING / dt - 1e-9))
        # The same step-length limits as the criteria maps; the latest landing is the
        # preview horizon after the command.
        grid = GridSpec()
        horizon = gen.gains.params.preview_time
        for k in range(k0, round(horizon / dt) + 1):
            ts1 = tc + k * dt
            grow = math.exp(omega * k * dt)
            s1 = float(np.clip(xi[0] * grow, grid.s1_min, grid.s1_max))
            stop = plan.with_stop(step_index, s1, ts1, self.ending)
            if controller.replan_speed_ratio(stop) <= 1.0:
                return StepChoice(
                    s1=s1,
                    ts1=float(ts1),
                    rule="capture_point",
                    details={
                        "dcm_in_support": xi.tolist(),
                        "capture_x_unclipped": float(xi[0] * grow),
                        "lateral_capture_error": float(xi[1] * grow - lateral),
                    },
                )
        s1, ts1 = original_step(controller, step_index)
        return StepChoice(s1, ts1, "capture_point_unreachable", admissible=False)
