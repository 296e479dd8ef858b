"""Find a robot: by name (:func:`get_robot`), from a TOML file, or from a plug-in.

Where names come from, in order:

* hrpstop's own robots: kairo (built in Python), and every ``*.toml`` file
  shipped in ``hrpstop/robots/data`` under its stem (``talos``);
* :func:`register_robot` calls;
* the ``hrpstop.robots`` entry-point group of installed packages: each entry
  point's name is the robot's name and its object is either a factory
  (a callable returning a :class:`RobotDescription`) or the path of a robot
  TOML file (a ``str`` or :class:`~pathlib.Path`). In a plug-in's
  ``pyproject.toml``::

      [project.entry-points."hrpstop.robots"]
      myrobot = "myrobot_hrpstop:describe"

:func:`get_robot` also takes the path of a robot TOML file (anything ending
in ``.toml``), so every command with ``--robot`` accepts ``--robot
PATH.toml``. Each description is built once per process.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.metadata
import threading
from collections.abc import Callable
from pathlib import Path

from hrpstop.errors import RobotError
from hrpstop.robots.description import RobotDescription
from hrpstop.robots.resources import DATA_DIR

__all__ = [
    "DEFAULT_ROBOT",
    "ENTRY_POINT_GROUP",
    "get_robot",
    "list_robots",
    "register_robot",
    "robot_from_file",
    "robot_reference",
]

DEFAULT_ROBOT = "kairo"
ENTRY_POINT_GROUP = "hrpstop.robots"

RobotFactory = Callable[[], RobotDescription]


def _kairo() -> RobotDescription:
    from hrpstop.robots import kairo
    from hrpstop.robots.loading import describe_mjcf

    described = describe_mjcf(
        name="kairo",
        title="Kairo, an HRP-2-class humanoid",
        mjcf_path=kairo.kairo_mjcf_path(),
        base_body=kairo.BASE_BODY,
        torso_body=kairo.TORSO_BODY,
        sole=kairo.KAIRO_SOLE,
        gait=kairo.KAIRO_GAIT,
    )
    return dataclasses.replace(described, stabilizer_defaults=kairo.KAIRO_STABILIZER)


def _file_factory(path: Path) -> RobotFactory:
    return lambda: robot_from_file(path)


_FACTORIES: dict[str, RobotFactory] = {"kairo": _kairo}
for _toml in sorted(DATA_DIR.glob("*.toml")):
    _FACTORIES[_toml.stem] = _file_factory(_toml)
_BUILTIN = frozenset(_FACTORIES)
_LOCK = threading.Lock()
_plugins_loaded = False


def register_robot(name: str, factory: RobotFactory | str | Path, *, replace: bool = False) -> None:
    """Make ``name`` a robot name.

    Args:
        name: the name ``get_robot`` and ``--robot`` will accept (not ending in ``.toml``).
        factory: a callable returning the :class:`RobotDescription`, or the
            path of a robot TOML file.
        replace: allow replacing a robot registered before (not a built-in one).

    Raises:
        RobotError: if ``name`` is empty, taken (and not ``replace``), or a
            built-in robot, or ``factory`` is neither callable nor a path.
    """
    if not isinstance(name, str) or not name or name.endswith(".toml"):
        raise RobotError(f"robot name {name!r} must be a non-empty string not ending in .toml")
    if isinstance(factory, str | Path):
        factory = _file_factory(Path(factory))
    if not callable(factory):
        raise RobotError(f"robot {name!r}: factory {factory!r} is not callable nor a file path")
    with _LOCK:
        if name in _BUILTIN:
            raise RobotError(f"robot {name!r} is built into hrpstop and cannot be replaced")
        if name in _FACTORIES and not replace:
            raise RobotError(f"robot {name!r} is already registered; pass replace=True")
        _FACTORIES[name] = factory
    _named_robot.cache_clear()


def _load_plugins() -> None:
    """Register the entry points of group :data:`ENTRY_POINT_GROUP` (once)."""
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True
    for entry in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        if entry.name in _FACTORIES:
            continue  # a built-in or an explicit registration wins

        def factory(entry: importlib.metadata.EntryPoint = entry) -> RobotDescription:
            try:
                target = entry.load()
            except Exception as error:  # a broken plug-in must say which one it is
                raise RobotError(
                    f"robot {entry.name!r}: cannot load entry point {entry.value!r} "
                    f"(group {ENTRY_POINT_GROUP}): {type(error).__name__}: {error}"
                ) from error
            if isinstance(target, str | Path):
                return robot_from_file(Path(target))
            robot = target()
            if not isinstance(robot, RobotDescription):
                raise RobotError(
                    f"robot {entry.name!r}: entry point {entry.value!r} returned "
                    f"{type(robot).__name__}, not a RobotDescription"
                )
            return robot

        _FACTORIES[entry.name] = factory


def list_robots() -> list[str]:
    """Names of the available robots, the default robot first."""
    _load_plugins()
    return [DEFAULT_ROBOT, *sorted(n for n in _FACTORIES if n != DEFAULT_ROBOT)]


def robot_from_file(path: Path | str) -> RobotDescription:
    """The description of the robot TOML file ``path`` (cached per file content)."""
    path = Path(path).expanduser().resolve()
    if not path.is_file():
        raise RobotError(f"robot file {path} does not exist")
    return _file_robot(str(path), path.stat().st_mtime_ns)


def robot_reference(name: str | Path | RobotDescription | None) -> str | RobotDescription | None:
    """``name`` as it can travel to another process: a robot file's path made absolute.

    A name, a description and None are returned as they are; a robot file (a
    :class:`~pathlib.Path` or a string ending in ``.toml``) becomes its absolute
    path as a string, so a worker (a process pool, a Dask worker with another
    working directory) loads the same file. Workers on another machine need the
    file, and what it names, at the same path.
    """
    if isinstance(name, Path) or (isinstance(name, str) and name.endswith(".toml")):
        return str(Path(name).expanduser().resolve())
    return name


@functools.lru_cache(maxsize=16)
def _file_robot(path: str, mtime_ns: int) -> RobotDescription:
    from hrpstop.robots.robot_file import load_robot_file

    return load_robot_file(path)


def get_robot(name: str | Path | RobotDescription | None = None) -> RobotDescription:
    """The description of robot ``name``.

    Args:
        name: a robot name (see :func:`list_robots`), the path of a robot TOML
            file (a :class:`~pathlib.Path` or a string ending in ``.toml``), a
            description (returned as is), or None for :data:`DEFAULT_ROBOT`.

    Raises:
        RobotError: if ``name`` is unknown (the message lists the available
            names) or its model files cannot be found or built.
    """
    if isinstance(name, RobotDescription):
        return name
    if isinstance(name, Path) or (isinstance(name, str) and name.endswith(".toml")):
        return robot_from_file(name)
    if name is not None and not isinstance(name, str):
        raise RobotError(
            f"get_robot takes a name, a .toml path or a RobotDescription, not {name!r}"
        )
    return _named_robot(DEFAULT_ROBOT if name is None else name)


@functools.cache
def _named_robot(name: str) -> RobotDescription:
    _load_plugins()
    factory = _FACTORIES.get(name)
    if factory is None:
        raise RobotError(
            f"unknown robot {name!r}; available robots: {', '.join(list_robots())} "
            "(or the path of a robot .toml file)"
        )
    return factory()
