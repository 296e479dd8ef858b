"""The whole-body IK's interface: its gains and weights, a tick's targets, its result.

:class:`IkGains` configures :class:`hrpstop.control.wholebody.WholeBodyIK`; the walking
controller (and the stabilizer's requests, through it) fill :class:`WholeBodyTargets`
each tick and read back an :class:`IkResult`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hrpstop.control.qp import QP_BACKENDS
from hrpstop.errors import ConfigError, check_finite, check_positive
from hrpstop.robots.description import RobotDescription

__all__ = ["IK_SOLVERS", "FootTarget", "IkGains", "IkResult", "WholeBodyTargets", "ik_gains_for"]

IK_SOLVERS = ("qp", "pinv")
_MOMENTUM_AXES = ("Px", "Py", "Pz", "Lx", "Ly", "Lz")


@dataclass(frozen=True)
class IkGains:
    """Feedback gains, weights and solver of the whole-body IK.

    The momentum rows are divided by the robot's mass before weighting, so that the
    linear rows are CoM velocities [m/s] and the angular rows [m²/s]; a weight of 1
    on either is comparable to the waist task's weight of 1 on [rad/s].
    """

    foot: float = 100.0  # [1/s], foot pose error feedback
    com: float = 100.0  # [1/s], CoM position error feedback
    waist: float = 50.0  # [1/s], waist orientation error feedback
    posture: float = 10.0  # [1/s], upper-body posture feedback
    waist_weight: float = 100.0  # [1] on the waist's angular velocity [rad/s]
    posture_weight: float = 0.1  # [1] on the upper-body joints' rates [rad/s]
    trunk_posture_weight: float = 0.1  # [1], the same for the trunk (chest) joints
    # [rad], the upper body's posture reference is half-sitting moved at least this far
    # inside each joint's range, so that the swing that serves L has room both ways.
    posture_clearance: float = 0.2
    # Diagonal of the momentum selection matrix S over (Px, Py, Pz, Lx, Ly, Lz) [1].
    momentum_selection: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    # P dominates L (and the waist dominates L): a CoM that gives way to L moves the ZMP.
    linear_momentum_weight: float = 100.0  # [1] on P / M [m/s]
    # [1] on L / M [m²/s], when L is controlled. 15, chosen by measurement over 10-30 on
    # the 10-step walks (docs/rmc.md): it halves L on kairo and TALOS (10 left kairo at
    # 0.504 of free) with the least edge time on TALOS of the weights tried.
    angular_momentum_weight: float = 15.0
    free_angular_momentum: bool = True  # True: L is not controlled (S's L rows dropped)
    damping: float = 1e-6  # [1], Tikhonov term ε on ||v||² (keeps the QP strictly convex)
    solver: str = "qp"  # "qp": RMC with limits as QP bounds; "pinv": the old pseudo-inverse
    qp_backend: str = "daqp"  # see hrpstop.control.qp.QP_BACKENDS
    soft_foot_weight: float = 1e4  # [1], foot rows' weight when the hard QP is infeasible
    # [1] on a swing foot's rows [m/s, rad/s] while one of its leg's joints is at a limit
    # (FootTarget.swinging): a tenth of the upper body's posture weight, so that only
    # the swing leg's own joints serve it and the limit costs the swing foot's pose, not
    # the body's (with 1, kairo's base rose 50 mm to lift a foot whose ankle was held).
    yield_foot_weight: float = 0.01
    # False: a swing foot stays as hard as a standing one whatever its leg's limits
    # (the behaviour before the yield, for comparison).
    swing_foot_yields: bool = True
    limit_margin: float = 0.01  # [rad], the QP keeps this far inside each position limit
    # [1/s], a joint may close at most this fraction per second of its distance to a
    # position limit (v <= γ (q_max - q)): it slows down exponentially instead of
    # stopping dead in one tick, which would kick the angular momentum. ≥ 1/dt is
    # the plain "reach the limit within one tick" bound.
    limit_gain: float = 10.0

    def __post_init__(self) -> None:
        for key in (
            "foot", "com", "waist", "posture", "damping", "soft_foot_weight", "yield_foot_weight",
            "limit_gain",
        ):  # fmt: skip
            check_positive(key, getattr(self, key))
        for key in (
            "waist_weight", "posture_weight", "trunk_posture_weight", "posture_clearance",
            "linear_momentum_weight",
            "angular_momentum_weight", "limit_margin",
        ):  # fmt: skip
            check_finite(key, getattr(self, key))
            if not getattr(self, key) >= 0:
                raise ConfigError(f"{key}={getattr(self, key)} must be >= 0")
        sel = tuple(self.momentum_selection)
        if len(sel) != 6:
            raise ConfigError(
                f"momentum_selection has {len(sel)} entries; valid: 6, the diagonal over "
                f"{_MOMENTUM_AXES}"
            )
        check_finite("momentum_selection", sel)
        if min(sel) < 0:
            raise ConfigError(f"momentum_selection={sel}: every entry must be >= 0")
        if self.solver not in IK_SOLVERS:
            raise ConfigError(f"solver={self.solver!r} is unknown; valid: {list(IK_SOLVERS)}")
        if self.qp_backend not in QP_BACKENDS:
            raise ConfigError(
                f"qp_backend={self.qp_backend!r} is unknown; valid: {list(QP_BACKENDS)}"
            )

    @property
    def selection_weights(self) -> np.ndarray:
        """Row weights (6,) of the momentum task, L rows zero when L is free [1]."""
        sel = np.asarray(self.momentum_selection, dtype=float).copy()
        sel[:3] *= self.linear_momentum_weight
        sel[3:] *= 0.0 if self.free_angular_momentum else self.angular_momentum_weight
        return sel


@dataclass(frozen=True)
class FootTarget:
    """Where a sole frame should be: (x, y, z, yaw) and its rate, in world.

    ``roll_pitch`` tilts the sole about its own x and y axes (the stabilizer's
    ankle compliance); the walking pattern itself keeps the soles flat.

    ``swinging`` marks a foot in the air. Its pose is a hard constraint of the IK
    like a standing foot's, until one of its own leg's joints reaches a position or
    velocity limit: then that tick the foot's rows become a heavily weighted cost,
    so the limit costs the swing foot's pose (reported as the foot-task residual)
    instead of moving the rest of the body (the base, the standing leg and the
    upper body) to keep it exact.
    """

    pose_xyz_yaw: np.ndarray  # (4,) [m, m, m, rad]
    rate_xyz_yaw: np.ndarray  # (4,) [m/s, m/s, m/s, rad/s]
    roll_pitch: tuple[float, float] = (0.0, 0.0)  # [rad] about the sole's x, then y
    swinging: bool = False  # in the air: may yield to its own leg's joint limits


@dataclass(frozen=True)
class WholeBodyTargets:
    """Targets of one tick."""

    com_in_world: np.ndarray  # (3,) [m]
    com_velocity_in_world: np.ndarray  # (3,) [m/s]
    feet: dict[str, FootTarget]  # by side
    waist_yaw: float = 0.0  # [rad]
    # Reference centroidal angular momentum L about the CoM, world frame (3,) [N m s];
    # None means 0.
    angular_momentum_in_world: np.ndarray | None = None
    # [1] on L / M this tick instead of the gains' (None: IkGains decides, L free or not);
    # the hip strategy's request (hrpstop.control.hip_strategy). The QP IK only: the
    # pseudo-inverse ignores both overrides (the hip strategy refuses it).
    angular_momentum_weight: float | None = None
    waist_weight: float | None = None  # [1] this tick instead of IkGains.waist_weight


@dataclass(frozen=True)
class IkResult:
    """The IK's output for one tick."""

    q: np.ndarray  # Pinocchio configuration (nq,)
    v: np.ndarray  # velocity used (nv,)
    joint_angles: np.ndarray  # actuated joints in robot.joint_names order [rad]
    joint_velocities: np.ndarray  # their rates [rad/s]
    velocity_scale: float  # 1 when no velocity limit bound, < 1 when one did (pinv only)
    limited_joints: tuple[str, ...] = field(default=())  # joints at a velocity or position limit
    # Largest foot-task residual of this solve [m]: over both feet, the sole origin's
    # displacement error plus half the sole length times its rotation error, over dt.
    foot_task_residual: float = 0.0
    feet_relaxed: bool = False  # the hard QP was infeasible; the feet were a weighted cost
    swing_yielded: bool = False  # a swing foot gave way to its leg's limits (FootTarget.swinging)


def ik_gains_for(robot: RobotDescription) -> IkGains:
    """The IK gains for ``robot``: the defaults, with its file's ``[walking.ik]`` (if any)."""
    return IkGains(**dict(robot.ik_defaults))
