"""Which joints carry the feet and which are free: read from the kinematic tree, not names.

A joint is on a *support chain* when it lies on the path from the floating base to
a sole frame (Pinocchio's ``model.supports`` of the sole's parent joint). The
remaining actuated joints (chest, neck, arms, ...) are the *free* upper body:
the feet constraints do not fix them, so they can serve the angular momentum.
"""

from __future__ import annotations

from collections.abc import Iterable

import pinocchio as pin

from hrpstop.errors import RobotError

__all__ = ["support_chain_joints", "trunk_joints", "upper_body_joints"]

_UNIVERSE = 0


def _frame_id(model: pin.Model, frame: str) -> int:
    if not model.existFrame(frame):
        available = sorted({f.name for f in model.frames if f.type == pin.FrameType.OP_FRAME})
        raise RobotError(f"frame {frame!r} does not exist in the model; sites: {available}")
    return model.getFrameId(frame)


def support_chain_joints(model: pin.Model, sole_frames: Iterable[str]) -> tuple[int, ...]:
    """Joint ids on a base-to-sole chain, base excluded, sorted.

    Args:
        model: The Pinocchio model (free-flyer root).
        sole_frames: Names of the sole frames.

    Returns:
        The ids of the actuated joints between the root joint and each sole frame.
    """
    on_chain: set[int] = set()
    for name in sole_frames:
        joint = model.frames[_frame_id(model, name)].parentJoint
        # supports[j] lists universe, root, ..., j: the path from the tree's root.
        path = list(model.supports[joint])
        on_chain.update(j for j in path[2:])  # drop universe and the floating base
    return tuple(sorted(on_chain))


def upper_body_joints(model: pin.Model, sole_frames: Iterable[str]) -> tuple[str, ...]:
    """Names of the actuated joints *not* on any base-to-sole chain, in model order."""
    chains = set(support_chain_joints(model, sole_frames))
    root_children = [j for j in range(1, model.njoints) if model.parents[j] == _UNIVERSE]
    root = set(root_children)
    return tuple(
        model.names[j]
        for j in range(1, model.njoints)
        if j not in chains and j not in root and model.joints[j].nv > 0
    )


def trunk_joints(model: pin.Model, sole_frames: Iterable[str]) -> tuple[str, ...]:
    """Upper-body joints that carry two or more limbs (chest, torso), in model order.

    A joint is part of the trunk when at least two of the tree's leaves (arm and
    head ends) lie below it: moving it swings the whole heavy upper body.
    """
    upper = set(upper_body_joints(model, sole_frames))
    has_child = {model.parents[j] for j in range(1, model.njoints)}
    leaves = [j for j in range(1, model.njoints) if j not in has_child]
    below = dict.fromkeys(range(model.njoints), 0)
    for leaf in leaves:
        for j in model.supports[leaf]:
            below[j] += 1
    return tuple(
        model.names[j] for j in range(1, model.njoints) if model.names[j] in upper and below[j] >= 2
    )
