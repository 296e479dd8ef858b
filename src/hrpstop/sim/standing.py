"""Stand at half-sitting under servo control and watch the ZMP (a physics check).

The robot starts at its half-sitting keyframe with the soles just touching the
floor, the servos hold the half-sitting angles, and every ``sample_every``
steps the ZMP measured from the ankle F/T sensors is compared with the CoP of
the contact forces and with the support polygon.
"""

from __future__ import annotations

import copy
from dataclasses import asdict, dataclass

import mujoco
import numpy as np

from hrpstop.errors import check_positive, check_range
from hrpstop.robots import names
from hrpstop.robots.description import RobotDescription
from hrpstop.robots.loading import mujoco_model, new_data
from hrpstop.sim.failure import FallCriteria, environment_contact_reason
from hrpstop.sim.sensing import FeetSensing, contact_cop_in_world, signed_distance_to_polygon

__all__ = ["FallDetector", "StandResult", "run_standing"]


class FallDetector:
    """Decides whether the robot has fallen, by :class:`~hrpstop.sim.failure.FallCriteria`."""

    def __init__(
        self,
        model: mujoco.MjModel,
        robot: RobotDescription,
        base_height: float,
        criteria: FallCriteria | None = None,
    ):
        """Prepare the detector for ``model``; ``base_height`` is the start height [m]."""
        self._model = model
        self._environment = FeetSensing(model).environment_geom_ids
        self._soles = frozenset(model.geom(f.sole_geom).id for f in names.FEET)
        self._base = model.body(robot.base_body).id
        self._base_height = base_height
        self._criteria = FallCriteria() if criteria is None else criteria

    def fell(self, data: mujoco.MjData) -> bool:
        """True if the robot lies on the floor or is about to."""
        tilt = float(np.arccos(np.clip(data.xmat[self._base][8], -1.0, 1.0)))
        if self._criteria.base_reason(data.xpos[self._base][2], self._base_height, tilt):
            return True
        return (
            environment_contact_reason(self._model, data, self._environment, self._soles)
            is not None
        )


@dataclass(frozen=True)
class StandResult:
    """Outcome of :func:`run_standing`.

    Attributes:
        robot: robot name.
        seconds: simulated time asked for [s].
        simulated: simulated time actually run (shorter after a fall) [s].
        fell: whether the robot fell.
        max_zmp_cop_disagreement: max distance between the F/T ZMP and the contact CoP [m].
        min_support_margin: min signed distance of the F/T ZMP to the support polygon [m].
        final_com_in_world: CoM at the end [m].
        final_base_height: base origin height at the end [m].
        samples: number of compared samples.
    """

    robot: str
    seconds: float  # [s]
    simulated: float  # [s]
    fell: bool
    max_zmp_cop_disagreement: float  # [m]
    min_support_margin: float  # [m]
    final_com_in_world: tuple[float, float, float]  # [m]
    final_base_height: float  # [m]
    samples: int

    def to_dict(self) -> dict[str, object]:
        """Plain-JSON view."""
        return asdict(self)


def run_standing(
    robot: RobotDescription,
    seconds: float = 10.0,
    *,
    servo_scale: float = 1.0,
    settle: float = 0.05,
    sample_every: int = 5,
) -> StandResult:
    """Simulate standing at half-sitting under servo control.

    Args:
        robot: the robot.
        seconds: simulated duration [s].
        servo_scale: multiplies every servo gain (0 switches the servos off,
            which must make the robot fall).
        settle: time before the ZMP comparisons start, while the contacts load [s].
        sample_every: compare every this many physics steps.

    Returns:
        The result; the run stops early at a fall.
    """
    check_positive("seconds", seconds)
    check_range("servo_scale", servo_scale, 0.0, 10.0)
    check_range("settle", settle, 0.0, seconds)
    base_model = mujoco_model(robot)
    model = base_model
    if servo_scale != 1.0:
        model = copy.copy(base_model)
        model.actuator_gainprm[:, 0] *= servo_scale
        model.actuator_biasprm[:, 1:3] *= servo_scale
    data = new_data(robot, model)
    sensing = FeetSensing(model)
    detector = FallDetector(model, robot, float(data.body(robot.base_body).xpos[2]))
    n_steps = round(seconds / model.opt.timestep)
    worst_disagreement, min_margin, samples, fell = 0.0, np.inf, 0, False
    for step in range(1, n_steps + 1):
        mujoco.mj_step(model, data)
        if step % sample_every:
            continue
        if detector.fell(data):
            fell = True
            break
        if data.time < settle:
            continue
        zmp = sensing.measure(data).combined_zmp_in_world
        cop, _ = contact_cop_in_world(model, data, sensing.environment_geoms)
        polygon = sensing.support_polygon_in_world(model, data)
        worst_disagreement = max(worst_disagreement, float(np.linalg.norm(zmp - cop)))
        min_margin = min(min_margin, float(signed_distance_to_polygon(zmp, polygon)))
        samples += 1
    return StandResult(
        robot=robot.name,
        seconds=seconds,
        simulated=float(data.time),
        fell=fell,
        max_zmp_cop_disagreement=worst_disagreement if samples else float("nan"),
        min_support_margin=min_margin if samples else float("nan"),
        final_com_in_world=tuple(float(x) for x in data.subtree_com[0]),
        final_base_height=float(data.body(robot.base_body).xpos[2]),
        samples=samples,
    )
