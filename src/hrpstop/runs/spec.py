"""The frozen description of a trial: robot, walk, stop method, trigger, disturbance, controller.

A :class:`TrialSpec` says everything a trial depends on and nothing about how
it is recorded; :func:`hrpstop.runs.trial.build_trial` turns it into a running
session and :func:`hrpstop.runs.trial.run_trial` runs it. Parameters are
resolved here, once, from the spec alone (no throw-away session): the robot,
its gait as :class:`~hrpstop.pattern.gait.WalkParams`, the footstep plan, the
preview parameters (z_c of the robot) and the stop method's context.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from hrpstop.control.walking_config import WalkingConfig
from hrpstop.errors import ConfigError
from hrpstop.maps.config import MapConfig, gait_map_config
from hrpstop.pattern.ending import StopEnding
from hrpstop.pattern.gait import FootstepPlan, WalkParams, straight_walk
from hrpstop.pattern.preview import PreviewParams
from hrpstop.robots.description import RobotDescription
from hrpstop.robots.registry import get_robot, robot_reference
from hrpstop.sim.disturbances import Disturbance
from hrpstop.stopping.injector import command_time
from hrpstop.stopping.methods import MethodContext, StopMethod, get_method, list_methods

__all__ = ["DEFAULT_METHOD", "DEFAULT_STEP", "DEFAULT_STEPS", "StopTrigger", "TrialSpec"]

DEFAULT_METHOD = "map3d"
DEFAULT_STEP = 4  # [1] step whose phase clock ``tc`` is on
DEFAULT_STEPS = 8  # [1] full-length steps of the interrupted walk


@dataclass(frozen=True)
class StopTrigger:
    """When the stop command comes: one of a phase time, a plan time, or an obstacle.

    Attributes:
        tc: Command time on step ``step``'s phase clock [s]: [0, SS) its single
            support, [SS, SS + DS) the double support after it.
        step: Index of the step whose phase clock ``tc`` is on.
        at: Command time on the plan clock [s].
        obstacle: An :class:`hrpstop.stopping.obstacle.ObstacleSpec`: the command
            comes when the rangefinder sees it.
    """

    tc: float | None = None
    step: int = DEFAULT_STEP
    at: float | None = None
    obstacle: Any = None

    def __post_init__(self) -> None:
        if self.obstacle is not None and (self.tc is not None or self.at is not None):
            raise ConfigError("give either a command time (tc/at) or an obstacle, not both")

    def command_time(self, plan: FootstepPlan, dt: float) -> float | None:
        """The command tick on the plan clock [s] (None: an obstacle decides)."""
        if self.obstacle is not None:
            return None
        return command_time(plan, dt, tc=self.tc, step=self.step, at=self.at)


@dataclass(frozen=True)
class TrialSpec:
    """What a trial is (a walk interrupted by a stop, or a walk without one).

    Attributes:
        robot: A robot name, the path of a robot ``.toml`` file (made absolute
            here, so a worker elsewhere finds it), a :class:`RobotDescription`,
            or None (the default robot).
        n_steps: Full-length steps of the walk.
        step_width: Lateral distance between the feet [m] (None: the robot's gait).
        method: Stop method name (:func:`hrpstop.stopping.methods.list_methods`);
            None walks without a stop.
        trigger: When the command comes (None with a method: at the first tick).
        s1_request: Wished foothold of the command [m]; the step length itself for
            the ``forced`` method.
        ts1_request: Landing time of the ``forced`` method's step [s, on the phase
            clock of the step in single support]; only for that method.
        disturbance: Pushes, model error, F/T noise and delay, floor changes. Model,
            floor and sensor disturbances act from the start; a push is timed from
            the stop command (from the plan's start in a walk without a stop).
        controller: The walking controller's configuration.
        map_path: Criteria-map file for the map methods (default: the disk cache).
        ending: The stop ending (``close``/``direct`` or a :class:`StopEnding`);
            None: a map file's own, else ``close``.
    """

    robot: str | RobotDescription | None = None
    n_steps: int = DEFAULT_STEPS
    step_width: float | None = None
    method: str | None = DEFAULT_METHOD
    trigger: StopTrigger | None = None
    s1_request: float | None = None
    ts1_request: float | None = None
    disturbance: Disturbance | None = None
    controller: WalkingConfig = field(default_factory=WalkingConfig)
    map_path: str | None = None
    ending: StopEnding | str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "robot", robot_reference(self.robot))
        if self.method is not None and self.method not in list_methods():
            get_method(self.method, None)  # type: ignore[arg-type]  # raises, listing the names
        if self.method == "forced" and (self.s1_request is None or self.ts1_request is None):
            raise ConfigError(
                "the forced stop method needs s1_request [m] and ts1_request [s] "
                "(hrpstop stop --s1 M --ts1 S)"
            )
        if self.ts1_request is not None and self.method != "forced":
            raise ConfigError(
                f"ts1_request={self.ts1_request} s is the forced method's landing time; "
                f"method={self.method!r} chooses its own (use method='forced')"
            )
        if self.n_steps < 0:
            raise ConfigError(f"n_steps={self.n_steps}; valid: >= 0")
        if self.ending is not None and not isinstance(self.ending, StopEnding):
            object.__setattr__(self, "ending", StopEnding.of(self.ending, self.walk))
        obstacle = self.trigger is not None and self.trigger.obstacle is not None
        d = self.disturbance
        if obstacle and d is not None and d.changes_model:
            raise ConfigError(
                "an obstacle scene cannot be combined with a model/floor disturbance "
                f"(mass_error, com_error, friction, floor_tilt, step_height): {d}"
            )

    # ---- resolved once, from the spec ----------------------------------------------------
    @property
    def robot_description(self) -> RobotDescription:
        """The robot."""
        return get_robot(self.robot)

    @property
    def walk(self) -> WalkParams:
        """The robot's suggested gait for :attr:`n_steps` steps."""
        g = self.robot_description.gait
        return WalkParams(
            step_length=g.step_length,
            step_width=g.step_width if self.step_width is None else self.step_width,
            single_support=g.single_support,
            double_support=g.double_support,
            n_steps=self.n_steps,
        )

    @property
    def plan(self) -> FootstepPlan:
        """The straight walk, standing to standing."""
        return straight_walk(self.walk)

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return self.controller.control_dt

    @property
    def preview(self) -> PreviewParams:
        """The pattern generator's parameters (z_c of the robot unless the controller says)."""
        return self.controller.preview_params(self.robot_description)

    @property
    def push_reference_time(self) -> float:
        """Plan time a push counts from until a command restarts it [s]."""
        return 0.0 if self.method is None else math.inf

    def map_config(self, vl: float | None = None, base: MapConfig | None = None) -> MapConfig:
        """The criteria map for this robot, gait and controller: the one robot-to-map place.

        The preview parameters at the robot's z_c (:attr:`preview`), its gait
        (:attr:`walk`), V_L = ``robot.default_vl`` and the t_c grid up to
        ``robot.map_tc_max`` (the end of single support); the ending is
        :attr:`ending` (None: ``base``'s, else ``close``). The previous method's
        V_L (``vl_2d``, the ``map2d`` method) is ``base``'s, or without a base
        :data:`~hrpstop.maps.config.PREVIOUS_VL_RATIO` x V_L (0.10 m for a V_L of
        0.05 m, as on HRP-2 and kairo).

        Args:
            vl: Permissible ZMP error V_L, x and y [m], instead of the robot's.
            base: Grid resolution and the other map parameters
                (:func:`hrpstop.maps.config.gait_map_config`; default :class:`MapConfig`).
        """
        robot = self.robot_description
        return gait_map_config(
            self.preview,
            self.walk,
            vl=robot.default_vl if vl is None else vl,
            tc_max=robot.map_tc_max,
            ending=self.ending,
            base=base,
        )

    def method_context(
        self, cache_dir: str | None = None, method: str | None = None
    ) -> MethodContext:
        """What the stop method ``method`` (default :attr:`method`) prepares from.

        With :meth:`map_config`, and for ``forced`` the step (s1_request, ts1_request).
        """
        name = self.method if method is None else method
        forced = None
        if name == "forced" and self.s1_request is not None and self.ts1_request is not None:
            forced = (self.s1_request, self.ts1_request)
        return MethodContext(
            self.walk, self.preview, self.map_path, cache_dir, self.ending, self.map_config(),
            forced=forced,
        )  # fmt: skip

    def stop_method(self, name: str | None = None) -> StopMethod:
        """The stop method ``name`` (default: :attr:`method`), prepared for this trial."""
        name = self.method if name is None else name
        if name is None:
            raise ConfigError("this trial has no stop method (method=None walks without a stop)")
        return get_method(name, self.method_context(method=name))
