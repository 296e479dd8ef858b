"""TALOS (PAL Robotics) from example-robot-data: its robot file, ``data/talos.toml``.

TALOS is described by the TOML robot file shipped with the package (see
:mod:`hrpstop.robots.robot_file` for the format); this module keeps the
Python entry points that existed before the file did.

* URDF: ``talos_reduced.urdf`` (legs 2 x 6, torso 2, head 2, arms 2 x 7, one
  gripper joint per hand, which we lock at 0: 30 actuated joints).
* Half-sitting: read from ``srdf/talos.srdf`` (group state ``half_sitting``)
  by the generic SRDF reader, with the ankle rolls set to 0 so the soles are flat.
* Rotor armature: rotor inertia x gear ratio² from the SRDF ``rotor_params``.

The data lives in the example-robot-data wheel (installed as a cmeel package:
``<site-packages>/cmeel.prefix/share/example-robot-data/robots/talos_data``);
the python module ``example_robot_data`` itself need not be importable.
"""

from __future__ import annotations

from pathlib import Path

from hrpstop.robots import resources
from hrpstop.robots.description import GaitSuggestion, RobotDescription, SoleGeometry
from hrpstop.robots.urdf_config import HumanoidUrdfConfig

__all__ = [
    "TALOS_FILE",
    "TALOS_GAIT",
    "TALOS_SOLE",
    "example_robot_data_dir",
    "talos_config",
    "talos_description",
]

TALOS_FILE = resources.DATA_DIR / "talos.toml"
"""TALOS's robot file, shipped with the package."""
_ERD_SUBDIR = resources.ERD_SUBDIR
TALOS_SOLE = SoleGeometry(length=0.20, width=0.12, ankle_to_heel=0.10)
TALOS_GAIT = GaitSuggestion(
    step_length=0.2, single_support=0.8, double_support=0.1, step_width=0.17
)


def example_robot_data_dir() -> Path:
    """The ``robots`` directory of example-robot-data's files (it must hold ``talos_data``)."""
    return resources.example_robot_data_dir(_ERD_SUBDIR, need="talos_data")


def talos_config() -> HumanoidUrdfConfig:
    """How :mod:`hrpstop.robots.urdf_loader` reads TALOS (from :data:`TALOS_FILE`)."""
    from hrpstop.robots.robot_file import robot_file_config

    example_robot_data_dir()  # a clear error if example-robot-data is missing
    return robot_file_config(TALOS_FILE)


def talos_description(directory: Path | str | None = None) -> RobotDescription:
    """Describe TALOS, converting its URDF into the cache (``directory``) on first use."""
    from hrpstop.robots.robot_file import load_robot_file

    return load_robot_file(TALOS_FILE, directory)
