"""The walking controller's configuration, and the robot figures it derives.

:class:`WalkingConfig` holds the pattern generator's parameters (``preview``) and
switches the controller's loops; :func:`cart_table_height` is the robot's z_c at
:func:`half_sitting_configuration` when the configuration gives none.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from hrpstop.constants import CONTROL_DT
from hrpstop.errors import ConfigError, check_positive
from hrpstop.pattern.preview import PreviewParams
from hrpstop.robots.description import RobotDescription

__all__ = [
    "BEFORE_THE_FIELD",
    "DEFLECTION_MODES",
    "WalkingConfig",
    "ankle_stiffness",
    "cart_table_height",
    "config_matches",
    "half_sitting_configuration",
]

DEFLECTION_MODES = ("off", "measured", "planned")


@dataclass(frozen=True)
class WalkingConfig:
    """Parameters of the walking controller.

    ``preview`` holds the pattern generator's parameters, the control period
    among them (:attr:`control_dt`). Its ``com_height`` is the cart-table z_c and
    the CoM height the whole-body IK holds; when ``preview`` is None it is
    :func:`cart_table_height` of the robot (its CoM above the soles at
    half-sitting), with the other parameters at their defaults.
    """

    lift_height: float = 0.04  # [m] swing-foot lift at mid-swing
    preview: PreviewParams | None = None  # None: the defaults at the robot's CoM height
    stabilizer: bool = True  # close the force-split loop (and optional DCM / ankle loops)
    stabilizer_gains: object | None = None  # control.stabilizer.StabilizerGains; None: defaults
    landing: bool = True  # swing foot compensates the measured waist lean (control.landing)
    touchdown_timing: bool = True  # learn the landing height from F/T touchdowns (landing)
    touchdown_params: object | None = None  # control.landing.TouchdownParams; None: defaults
    ik_gains: object | None = None  # control.ik_interface.IkGains when the caller gives none
    com_source: str = "estimate"  # "estimate" (encoders + IMU + feet) or "truth" (simulator)
    anchor_on_plan: bool = True  # the estimator anchors landed feet at their planned poses
    # Servo-deflection compensation (control.deflection): the joint references add the
    # expected deflection tau / kp under the loads of the feet. False (off, the default),
    # True or "measured": the F/T-measured loads (filtered); "planned": the
    # stabilizer's desired force split and CoPs, a feed-forward (docs/balance.md).
    deflection: bool | str = False
    # A swing foot the F/T sensor sees on the floor after this part of its swing is a
    # support foot for the stabilizer (early touchdown); False: the plan's phase decides.
    early_contact: bool = True
    early_contact_phase: float = 0.8  # [1]
    # Its mirror: a foot the F/T sensor still sees on the floor before this part of its
    # swing (a late lift-off) stays a support foot for the stabilizer, so that the force
    # distribution and the force-difference loop finish unloading it. Off by default:
    # it lowers kairo's walking ZMP error but costs the Monte Carlo's capture-point
    # stops passes by edge time (docs/balance.md, "A late lift-off is a support foot").
    late_liftoff: bool = False
    late_liftoff_phase: float = 0.2  # [1]
    # Add the CoM offset that cancels the predicted multibody ZMP shift of the whole
    # body's angular momentum (control.momentum_feedforward); off: the plain cart-table
    # CoM. On by default, chosen by measurement (docs/balance.md).
    momentum_feedforward: bool = True
    # How the references reach the servos: the simulator ramps each tick's joint
    # references over the tick, and with this their velocity feed-forward too; off, it
    # is held over the tick (hrpstop.sim.simulator.Simulator). On by default, chosen
    # by measurement: held, its steps saturate the servos of a robot whose torque
    # limits bind (iCub); kairo and TALOS walk alike either way (docs/balance.md).
    ramp_feedforward: bool = True
    # Push recovery by stepping (control.step_adjustment): in single support, a DCM error
    # beyond the ankle's reach moves the swinging step (and lands it sooner) to where the
    # DCM will be, then the robot stops. On by default since 2026-12-21: it moves no step
    # in kairo's and TALOS's undisturbed walks and stop sweeps, and it cuts the falls
    # under pushes (docs/balance.md, "Push recovery by stepping"); every stop row says
    # how often it moved a step (steps_moved). None (the default): on whenever the
    # stabilizer is, whose DCM it reads; True: on (it needs the stabilizer); False: off.
    step_adjustment: bool | None = None
    step_adjustment_params: object | None = None  # StepAdjustmentParams; None: defaults
    # The hip strategy (control.hip_strategy): in single support, the part of the DCM
    # feedback's ZMP beyond the standing sole is asked of the whole-body IK as a rate of
    # the centroidal angular momentum (the upper body turns about the hips, its tilt
    # bounded). Off by default: measured in docs/balance.md, it changes no fall of the
    # push grid with the push recovery by stepping on. Needs the stabilizer and the QP IK.
    hip_strategy: bool = False
    hip_strategy_params: object | None = None  # HipStrategyParams; None: defaults

    def __post_init__(self) -> None:
        check_positive("lift_height", self.lift_height)
        if self.preview is not None and not isinstance(self.preview, PreviewParams):
            raise ConfigError(f"preview must be PreviewParams or None, got {type(self.preview)}")
        if self.com_source not in ("estimate", "truth"):
            raise ConfigError(f"com_source={self.com_source!r}; valid: 'estimate', 'truth'")
        if not 0.0 <= self.late_liftoff_phase < self.early_contact_phase <= 1.0:
            raise ConfigError(
                f"late_liftoff_phase={self.late_liftoff_phase}, early_contact_phase="
                f"{self.early_contact_phase}; valid: 0 <= late_liftoff_phase < "
                "early_contact_phase <= 1 (parts of the swing)"
            )
        if self.lift_height > 0.3:
            raise ConfigError(f"lift_height={self.lift_height} m; valid: (0, 0.3] m")
        if not isinstance(self.deflection, bool) and self.deflection not in DEFLECTION_MODES:
            raise ConfigError(
                f"deflection={self.deflection!r}; valid: False, True, {list(DEFLECTION_MODES)}"
            )
        if self.step_adjustment is True and not self.stabilizer:
            raise ConfigError(
                "step_adjustment=True measures the DCM with the stabilizer's CoM velocity and "
                "its CoP margin; it needs stabilizer=True"
            )
        if self.hip_strategy and not self.stabilizer:
            raise ConfigError(
                "hip_strategy=True serves the stabilizer's DCM feedback beyond the sole; "
                "it needs stabilizer=True"
            )
        if self.deflection_mode == "planned" and not self.stabilizer:
            raise ConfigError(
                "deflection='planned' takes its loads from the stabilizer's force split; "
                "it needs stabilizer=True (or use deflection='measured')"
            )

    @property
    def step_adjustment_on(self) -> bool:
        """Whether the push recovery by stepping runs (see :attr:`step_adjustment`)."""
        return self.stabilizer if self.step_adjustment is None else self.step_adjustment

    @property
    def deflection_mode(self) -> str:
        """``"off"``, ``"measured"`` or ``"planned"`` (see :attr:`deflection`)."""
        if self.deflection is False:
            return "off"
        if self.deflection is True:
            return "measured"
        return str(self.deflection)

    @property
    def control_dt(self) -> float:
        """Control period [s]."""
        return CONTROL_DT if self.preview is None else self.preview.dt

    def preview_params(self, robot: RobotDescription) -> PreviewParams:
        """The pattern generator's parameters for ``robot`` (z_c resolved)."""
        if self.preview is not None:
            return self.preview
        return PreviewParams(com_height=cart_table_height(robot))


#: The ``repr`` of the value that gives the behaviour from before a field existed, for
#: the fields whose default has changed since (a file that lacks the field was made so).
BEFORE_THE_FIELD = {
    "step_adjustment": "False",  # on by default since 2026-12-21
}


def config_matches(stored: str, config: WalkingConfig) -> bool:
    """Whether ``stored``, an older file's ``repr`` of a WalkingConfig, is ``config``.

    Every field the text has must be ``config``'s (by ``repr``); a field the text lacks
    was added later, and ``config`` must have the value that keeps the behaviour from
    before it existed: its default, or, for a field whose default changed since, the one
    in :data:`BEFORE_THE_FIELD`. (The study keys use the full ``repr``, which also changes
    when a field is added: a key may change without the behaviour changing, never the
    converse.)
    """
    fields = {f.name: f for f in dataclasses.fields(WalkingConfig)}
    before = {n: BEFORE_THE_FIELD.get(n, repr(f.default)) for n, f in fields.items()}
    have = dict(_repr_fields(stored))
    if set(have) - set(fields):
        return False
    return all(
        have[name] == repr(getattr(config, name))
        if name in have
        else repr(getattr(config, name)) == before[name]
        for name in fields
    )


def _repr_fields(text: str) -> list[tuple[str, str]]:
    """``name=value`` pairs at the top level of ``WalkingConfig(...)`` text."""
    inner = text.strip()
    if not (inner.startswith("WalkingConfig(") and inner.endswith(")")):
        raise ConfigError(f"not a WalkingConfig repr: {text[:60]!r}")
    inner = inner[len("WalkingConfig(") : -1]
    parts, depth, quote, start = [], 0, "", 0
    for i, ch in enumerate(inner):
        if quote:
            quote = "" if ch == quote and inner[i - 1] != "\\" else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(inner[start:i])
            start = i + 1
    parts.append(inner[start:])
    out = []
    for part in (p.strip() for p in parts):
        if part:
            name, _, value = part.partition("=")
            out.append((name.strip(), value.strip()))
    return out


@functools.lru_cache(maxsize=16)
def cart_table_height(robot: RobotDescription) -> float:
    """The robot's CoM height above its left sole at half-sitting, waist upright [m].

    Computed with Pinocchio at :func:`half_sitting_configuration`: the z_c of the
    cart-table model unless the configuration gives another.
    """
    from hrpstop.robots import loading

    model = loading.pinocchio_model(robot)
    data = model.createData()
    q = half_sitting_configuration(robot, model)
    com = pin.centerOfMass(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    sole = data.oMf[model.getFrameId(robot.feet[0].sole_site)].translation
    return float(com[2] - sole[2])


def half_sitting_configuration(robot: RobotDescription, model: pin.Model) -> np.ndarray:
    """Pinocchio configuration at half-sitting, waist upright at ``robot.base_height``."""
    q = pin.neutral(model)
    q[2] = robot.base_height
    for name, angle in zip(robot.joint_names, robot.half_sitting, strict=True):
        q[model.joints[model.getJointId(name)].idx_q] = angle
    return q


def ankle_stiffness(robot: RobotDescription, model: pin.Model) -> float:
    """Servo stiffness of the joint that carries the left sole (the ankle roll) [N m] / [rad]."""
    joint = model.frames[model.getFrameId(robot.feet[0].sole_site)].parentJoint
    gains = dict(zip(robot.joint_names, robot.servo_gains, strict=True))
    return float(gains[model.names[joint]].kp)
