"""Where robot data files live: example-robot-data's share folder, hrpstop's own data.

A robot file names its model either relative to itself (``urdf =
"robot.urdf"``) or inside a data package with a prefix:

* ``example-robot-data:talos_data/robots/talos_reduced.urdf`` is a file of
  example-robot-data's ``robots`` directory (see :func:`example_robot_data_dir`);
* ``hrpstop:...`` is a file of hrpstop's shipped robot data (:data:`DATA_DIR`).
"""

from __future__ import annotations

import importlib.metadata
import os
import sysconfig
from pathlib import Path

from hrpstop.errors import RobotError

__all__ = ["DATA_DIR", "ERD_SUBDIR", "example_robot_data_dir", "resolve_data_path"]

DATA_DIR = Path(__file__).resolve().parent / "data"
"""hrpstop's shipped robot files (package data of ``hrpstop.robots``)."""
ERD_SUBDIR = Path("cmeel.prefix") / "share" / "example-robot-data" / "robots"
"""example-robot-data's data folder inside a site-packages (it is a cmeel package)."""
PREFIXES = ("example-robot-data:", "hrpstop:")


def example_robot_data_dir(subdir: Path = ERD_SUBDIR, need: str = "talos_data") -> Path:
    """The ``robots`` directory of example-robot-data's data files.

    Looks at ``$EXAMPLE_ROBOT_DATA_DIR``, then the installed distribution's files,
    then the interpreter's site-packages. The python module
    ``example_robot_data`` itself need not be importable.

    Args:
        subdir: the data folder relative to a site-packages.
        need: a sub-folder the directory must hold.

    Raises:
        RobotError: if no candidate holds ``need``.
    """
    candidates: list[Path] = []
    if os.environ.get("EXAMPLE_ROBOT_DATA_DIR"):
        candidates.append(Path(os.environ["EXAMPLE_ROBOT_DATA_DIR"]))
    try:
        dist = importlib.metadata.distribution("example-robot-data")
        candidates.append(Path(str(dist.locate_file(subdir))))
    except importlib.metadata.PackageNotFoundError:
        pass
    for key in ("purelib", "platlib"):
        candidates.append(Path(sysconfig.get_paths()[key]) / subdir)
    for candidate in candidates:
        if (candidate / need).is_dir():
            return candidate
    raise RobotError(
        f"example-robot-data's {need} was not found (looked in "
        f"{', '.join(str(c) for c in dict.fromkeys(candidates))}); install it with "
        "`pip install example-robot-data` or set EXAMPLE_ROBOT_DATA_DIR to its robots directory"
    )


def resolve_data_path(value: str, relative_to: Path, what: str) -> Path:
    """The file that ``value`` names (a path relative to ``relative_to``, or a prefixed one).

    Raises:
        RobotError: if the file does not exist (the message names ``what`` and
            the path that was tried).
    """
    if value.startswith("example-robot-data:"):
        rest = value.removeprefix("example-robot-data:").lstrip("/")
        path = example_robot_data_dir(need=Path(rest).parts[0]) / rest
    elif value.startswith("hrpstop:"):
        path = DATA_DIR / value.removeprefix("hrpstop:").lstrip("/")
    else:
        path = Path(value).expanduser()
        if not path.is_absolute():
            path = relative_to / path
    if not path.is_file():
        raise RobotError(f"{what} {value!r} resolves to {path}, which does not exist")
    return path
