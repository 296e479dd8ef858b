"""Whole-body momentum of a run: measured centroidal angular momentum, IK foot residual."""

from __future__ import annotations

import math
from typing import Any

from hrpstop.control.momentum import centroidal_angular_momentum
from hrpstop.robots import loading
from hrpstop.runs.loop import Loop, Observer

__all__ = ["MomentumObserver"]


class MomentumObserver(Observer):
    """Accumulates the run's momentum and IK figures.

    ``angular_momentum_rms`` [N m s], ``max_foot_task_residual`` [m],
    ``swing_yield_time`` [s] and ``ik_limited_ticks`` (ticks on which the IK held a
    joint at a position or velocity limit).

    The angular momentum about the CoM is computed with Pinocchio from MuJoCo's
    measured joint positions and velocities each tick (not from the IK's targets);
    the residual is the whole-body IK's largest foot-task residual, a swing foot's
    included; the yield time counts the ticks on which a swing foot gave way to its
    leg's joint limits (:attr:`hrpstop.control.ik_interface.FootTarget.swinging`).
    """

    def __init__(self) -> None:
        self._sq = 0.0
        self._n = 0
        self.max_residual = 0.0
        self._yield_ticks = 0
        self._limited_ticks = 0
        self._dt = 0.0

    def on_start(self, loop: Loop) -> None:
        """Prepare the Pinocchio model and the MuJoCo-to-Pinocchio mapping."""
        robot = loop.session.robot
        self._model = loading.pinocchio_model(robot)
        self._data = self._model.createData()
        self._mapping = loading.joint_mapping(robot)
        self._dt = loop.session.dt

    def on_tick(self, loop: Loop, out: Any, meas: Any) -> None:
        """Add this tick."""
        d = loop.session.sim.data
        q = self._mapping.qpos_to_q(d.qpos)
        v = self._mapping.qvel_to_v(d.qpos, d.qvel)
        lx, ly, lz = centroidal_angular_momentum(self._model, self._data, q, v)
        self._sq += lx * lx + ly * ly + lz * lz
        self._n += 1
        res = getattr(out.ik, "foot_task_residual", 0.0)
        self.max_residual = max(self.max_residual, float(res))
        self._yield_ticks += bool(getattr(out.ik, "swing_yielded", False))
        self._limited_ticks += bool(getattr(out.ik, "limited_joints", ()))

    def summary(self) -> dict[str, float | int | None]:
        """The four figures (None before the first tick)."""
        if not self._n:
            return dict.fromkeys(
                (
                    "angular_momentum_rms",
                    "max_foot_task_residual",
                    "swing_yield_time",
                    "ik_limited_ticks",
                )
            )
        return {
            "angular_momentum_rms": math.sqrt(self._sq / self._n),
            "max_foot_task_residual": self.max_residual,
            "swing_yield_time": self._yield_ticks * self._dt,
            "ik_limited_ticks": self._limited_ticks,
        }
