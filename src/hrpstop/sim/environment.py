"""Which geoms of a scene are the environment's, and which are each foot's.

The environment is every geom whose body is not in the robot's kinematic tree: the floor,
a platform (:class:`~hrpstop.sim.disturbances.Disturbance`'s ``step_height``), an obstacle.
A sole is "in contact" when MuJoCo has a contact between it and any of them, and a robot
geom other than a sole that touches any of them is a fall. Counting the floor alone would
leave a foot standing on a platform out of the measured ZMP and the support polygon.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

__all__ = ["environment_geoms", "foot_of_geom"]


def environment_geoms(model: mujoco.MjModel, robot_body: int) -> np.ndarray:
    """(ngeom,) bool: the geoms whose body is not in the tree of body ``robot_body``."""
    robot_root = model.body_rootid[robot_body]
    return model.body_rootid[model.geom_bodyid] != robot_root


def foot_of_geom(model: mujoco.MjModel, foot_bodies: Sequence[int]) -> np.ndarray:
    """(ngeom,) int: the index in ``foot_bodies`` of the foot whose subtree holds each geom.

    -1 for a geom of no foot's subtree (a toe link's geoms belong to its foot).
    """
    feet = [int(b) for b in foot_bodies]
    foot_of_body = np.full(model.nbody, -1)
    for b in range(model.nbody):
        a = b
        while a > 0 and a not in feet:
            a = model.body_parentid[a]
        if a > 0:
            foot_of_body[b] = feet.index(a)
    return foot_of_body[model.geom_bodyid]
