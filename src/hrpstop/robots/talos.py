"""TALOS (PAL Robotics) from example-robot-data, through the generic URDF loader.

* URDF: ``talos_reduced.urdf`` (legs 2 x 6, torso 2, head 2, arms 2 x 7, one
  gripper joint per hand, which we lock at 0: 30 actuated joints).
* Half-sitting: read from ``srdf/talos.srdf`` (group state ``half_sitting``):
  hip pitch -0.411354, knee 0.859395, ankle pitch -0.448041, torso pitch
  0.006761 rad, arms slightly out and bent; the SRDF's -0.001708 rad ankle
  roll is set to 0 so the soles are flat. The joint axes are TALOS's own
  (pitch about +y, same signs as kairo).
* Rotor armature: rotor inertia x gear ratio² from the SRDF ``rotor_params``
  (1e-5 kg m² x 100² = 0.1 kg m² for every joint).
* Sole: the ankle-X foot mesh spans 0.221 m x 0.134 m around the ankle
  (x from -0.116 to +0.105 m) and ``talos_reduced_box.urdf`` uses a
  0.21 x 0.13 m box. We take the flat rubber contact patch as 0.20 m x
  0.12 m centred on the ankle (ankle 0.10 m in front of the heel), a little
  inside both, so the support polygon is never larger than the real foot.
  Ankle centre 0.107 m above the sole (``leg_*_sole_fix_joint``).
* Servo gains scale kairo's with TALOS's mass (about 90 kg vs 58 kg).

The data lives in the example-robot-data wheel (installed as a cmeel package:
``<site-packages>/cmeel.prefix/share/example-robot-data/robots/talos_data``);
the python module ``example_robot_data`` itself need not be importable.
"""

from __future__ import annotations

import importlib.metadata
import os
import sysconfig
import xml.etree.ElementTree as ET
from pathlib import Path

from hrpstop.errors import RobotError
from hrpstop.robots.description import GaitSuggestion, RobotDescription, SoleGeometry
from hrpstop.robots.urdf_loader import HumanoidUrdfConfig, ServoClass, convert_urdf

__all__ = [
    "TALOS_GAIT",
    "TALOS_SOLE",
    "example_robot_data_dir",
    "talos_config",
    "talos_description",
]

_ERD_SUBDIR = Path("cmeel.prefix") / "share" / "example-robot-data" / "robots"
TALOS_SOLE = SoleGeometry(length=0.20, width=0.12, ankle_to_heel=0.10)
TALOS_ANKLE_HEIGHT = 0.107  # [m]
TALOS_GAIT = GaitSuggestion(
    step_length=0.2,  # [m]
    single_support=0.8,  # [s]
    double_support=0.1,  # [s]
    step_width=0.17,  # [m] the legs hang 0.085 m either side of the pelvis
)
_FALLBACK_HALF_SITTING = {  # used only if the SRDF lacks the group state [rad]
    **{f"leg_{s}_3_joint": -0.411354 for s in ("left", "right")},
    **{f"leg_{s}_4_joint": 0.859395 for s in ("left", "right")},
    **{f"leg_{s}_5_joint": -0.448041 for s in ("left", "right")},
    "torso_2_joint": 0.006761,
}


def example_robot_data_dir() -> Path:
    """The ``robots`` directory of example-robot-data's data files.

    Looks at ``$EXAMPLE_ROBOT_DATA_DIR``, then the installed distribution's files,
    then the interpreter's site-packages.

    Raises:
        RobotError: if no candidate holds ``talos_data``.
    """
    candidates: list[Path] = []
    if os.environ.get("EXAMPLE_ROBOT_DATA_DIR"):
        candidates.append(Path(os.environ["EXAMPLE_ROBOT_DATA_DIR"]))
    try:
        dist = importlib.metadata.distribution("example-robot-data")
        candidates.append(Path(str(dist.locate_file(_ERD_SUBDIR))))
    except importlib.metadata.PackageNotFoundError:
        pass
    for key in ("purelib", "platlib"):
        candidates.append(Path(sysconfig.get_paths()[key]) / _ERD_SUBDIR)
    for candidate in candidates:
        if (candidate / "talos_data").is_dir():
            return candidate
    raise RobotError(
        "example-robot-data's talos_data was not found (looked in "
        f"{', '.join(str(c) for c in dict.fromkeys(candidates))}); install it with "
        "`pip install example-robot-data` or set EXAMPLE_ROBOT_DATA_DIR to its robots directory"
    )


def _srdf(srdf_path: Path) -> tuple[dict[str, float], dict[str, float]]:
    """Half-sitting angles [rad] and armatures (rotor inertia x gear²) [kg m²] from the SRDF."""
    if not srdf_path.is_file():
        return dict(_FALLBACK_HALF_SITTING), {}
    root = ET.parse(srdf_path).getroot()
    half_sitting: dict[str, float] = {}
    for state in root.iter("group_state"):
        if state.get("name") == "half_sitting":
            for joint in state.iter("joint"):
                values = joint.get("value", "").split()
                if len(values) == 1:
                    half_sitting[joint.get("name", "")] = float(values[0])
    armature: dict[str, float] = {}
    for rotor in root.iter("rotor_params"):
        for joint in rotor.iter("joint"):
            inertia, ratio = float(joint.get("mass", 0)), float(joint.get("gear_ratio", 1))
            armature[joint.get("name", "")] = inertia * ratio * ratio
    return half_sitting or dict(_FALLBACK_HALF_SITTING), armature


def talos_config() -> HumanoidUrdfConfig:
    """How :mod:`hrpstop.robots.urdf_loader` reads TALOS."""
    data = example_robot_data_dir() / "talos_data"
    urdf = data / "robots" / "talos_reduced.urdf"
    if not urdf.is_file():
        raise RobotError(f"TALOS URDF {urdf} is missing")
    half_sitting, armature = _srdf(data / "srdf" / "talos.srdf")
    locked = {"gripper_left_joint": 0.0, "gripper_right_joint": 0.0}
    half_sitting = {k: v for k, v in half_sitting.items() if k not in locked}
    # The SRDF rolls both ankles by -0.0017 rad with the hips unrolled, which tilts
    # the soles; keep them flat so the sole frames start level on the floor.
    half_sitting.update({"leg_left_6_joint": 0.0, "leg_right_6_joint": 0.0})
    armature = {k: v for k, v in armature.items() if k not in locked}
    return HumanoidUrdfConfig(
        name="talos",
        urdf_path=urdf,
        base_link="base_link",
        ankle_links=("leg_left_6_link", "leg_right_6_link"),
        ankle_height=TALOS_ANKLE_HEIGHT,
        sole=TALOS_SOLE,
        half_sitting=half_sitting,
        locked_joints=locked,
        servo_classes=(
            ServoClass("leg_", kp=45000.0, kv=1200.0),
            ServoClass("torso_", kp=6000.0, kv=300.0),
            ServoClass("head_", kp=300.0, kv=6.0),
            ServoClass("arm_", kp=1500.0, kv=30.0),
            ServoClass("", kp=300.0, kv=6.0),
        ),
        armature=armature,
        fall_links={
            "base_link": 0.12,
            "torso_2_link": 0.15,
            "leg_left_3_link": 0.07,
            "leg_right_3_link": 0.07,
            "leg_left_4_link": 0.06,
            "leg_right_4_link": 0.06,
            "arm_left_4_link": 0.05,
            "arm_right_4_link": 0.05,
            "arm_left_7_link": 0.05,
            "arm_right_7_link": 0.05,
        },
        head_link="head_2_link",
        head_sphere=(0.0, 0.0, 0.1, 0.12),
        imu_pos=(0.0, 0.0, 0.0),
        base_height=1.0,
    )


def talos_description(directory: Path | str | None = None) -> RobotDescription:
    """Describe TALOS, converting its URDF into the cache on first use.

    Args:
        directory: cache directory for the generated MJCF (default
            :func:`hrpstop.robots.urdf_loader.cache_dir`).
    """
    from hrpstop.robots.loading import describe_mjcf

    config = talos_config()
    return describe_mjcf(
        name="talos",
        title="TALOS (PAL Robotics), from example-robot-data's talos_reduced.urdf",
        mjcf_path=convert_urdf(config, directory),
        base_body=config.base_link,
        torso_body="torso_2_link",
        sole=TALOS_SOLE,
        gait=TALOS_GAIT,
    )
