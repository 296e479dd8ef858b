"""Which feet the stabilizer treats as swinging: the plan, corrected by the F/T contact.

A foot the F/T sensor sees on the floor in the last part of its planned swing (an early
touchdown) is a support foot from then on: the stabilizer's force distribution and
force-difference control take it over (``WalkingConfig.early_contact``). Its mirror, a
foot the sensor still sees on the floor in the first part of its swing (a late lift-off),
stays a support foot until the sensor sees it leave (``WalkingConfig.late_liftoff``, off
by default; docs/balance.md, "Landing").
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from hrpstop.control.swing import FootTrajectory
    from hrpstop.control.walking_config import WalkingConfig

__all__ = ["swing_phase", "swings_for_stabilizer"]


def swing_phase(traj: FootTrajectory, t: float) -> float | None:
    """Progress in [0, 1] of the foot's swing at ``t`` [s]; None when the foot stands.

    A swing re-planned in the air counts from its original lift-off, so that what fades
    in over the swing (the lean compensation) does not restart at a stop.
    """
    swing = traj.last_swing(t) if traj.is_swinging(t) else None
    if swing is None or not swing[1] > swing[0]:
        return None
    t0, t1 = swing
    return min(max((t - t0) / (t1 - t0), 0.0), 1.0)


def swings_for_stabilizer(
    config: WalkingConfig, traj: FootTrajectory, t: float, in_contact: bool
) -> bool:
    """Whether the foot of ``traj`` swings at ``t`` [s] for the stabilizer.

    ``in_contact``: the F/T contact state (hysteresis) of that foot.
    """
    if not traj.is_swinging(t):
        return False
    if not (config.early_contact or config.late_liftoff):
        return True
    if not in_contact:
        return True
    phase = swing_phase(traj, t)
    if phase is None:
        return True
    early = config.early_contact and phase > config.early_contact_phase
    late = config.late_liftoff and phase < config.late_liftoff_phase
    return not (early or late)
