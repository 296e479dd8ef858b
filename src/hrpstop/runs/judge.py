r"""Failure criteria that can fail: a balance judge watching the closed loop.

:class:`BalanceJudge` is an :class:`~hrpstop.runs.loop.Observer`. It reads the
simulator (the referee may look at the truth: sole poses, floor normal, CoM
velocity) and the F/T-measured ZMP each tick, and reports

* ``min_support_margin`` [m]: signed distance of the measured ZMP inside the
  convex hull of the soles **in contact** (F/T vertical force ≥
  :attr:`FailureRules.contact_force`), negative outside;
* ``edge_time`` [s]: loaded time with that margin below :attr:`FailureRules.edge_band`;
* ``max_foot_tilt`` [deg]: largest angle between a sole's normal and the floor's
  normal while that foot carries more than :attr:`FailureRules.loaded_force`;
* ``max_slip`` [m]: largest horizontal displacement of a sole corner while its foot
  stays loaded (from the instant it became loaded);
* ``zmp_error_rms`` [m]: rms of |measured − reference ZMP| over the plan's single
  support phases, each [lift-off, landing) (:func:`in_single_support`);
* ``touchdown_error`` [s]: largest |actual − planned| touchdown (``touchdown_errors``:
  each detected landing's signed actual − planned, in the plan's order), the actual one
  detected from the F/T vertical force with hysteresis
  (:class:`~hrpstop.control.contact.ContactHysteresis`, the controller's own
  detector, with the judge's thresholds) while MuJoCo has a contact between the foot
  and the environment (the floor, a platform, an obstacle: any geom not of the robot).
  An F/T reading without one is the swinging foot's own inertia, counted in
  ``airborne_touchdown_spikes`` (:attr:`FailureRules.touchdown_contact`;
  :class:`~hrpstop.runs.landings.LandingLog`);
* ``failed`` and ``failure_reason`` by :class:`FailureRules`: a fall, a loaded foot
  tilted more than 2°, ``edge_time`` over 0.05 s, a slip over 10 mm, or not at
  rest 3 s after the reference ends.

The judge never ends a run (the run's owner does, e.g. with
:class:`~hrpstop.runs.loop.FallJudge`); it only accumulates. When the run ends
before the rest check is due, ``rest_checked`` is False and the rest rule is not
applied (it is not counted as a pass either: ``at_rest`` is None).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from hrpstop.control.walking import TickOutput
from hrpstop.errors import ConfigError, check_positive
from hrpstop.robots import names
from hrpstop.robots.measurement import Measurement
from hrpstop.runs.landings import LandingLog
from hrpstop.runs.loop import Observer
from hrpstop.sim.sensing import convex_hull, point_margin_in_polygon

if TYPE_CHECKING:
    from hrpstop.runs.loop import Loop

__all__ = ["BalanceJudge", "FailureRules", "in_single_support", "judge_plan", "judge_walk"]


@dataclass(frozen=True)
class FailureRules:
    """Thresholds of the balance judge (what counts as a failed trial)."""

    max_foot_tilt: float = 2.0  # [deg] a loaded foot tilted more fails
    max_edge_time: float = 0.05  # [s] more loaded time near the hull's edge fails
    max_slip: float = 0.010  # [m] a larger slip of a loaded foot fails
    rest_delay: float = 3.0  # [s] after the reference ends the robot must be at rest
    rest_window: float = 0.5  # [s] ... during the window that ends then
    rest_com_speed: float = 0.02  # [m/s] horizontal CoM speed at rest, at most
    edge_band: float = 0.005  # [m] margin below this counts as "at the edge"
    contact_force: float = 20.0  # [N] a sole bearing this much is in the support hull
    loaded_force: float = 100.0  # [N] a foot bearing this much is "loaded" (tilt, slip)
    unloaded_force: float = 50.0  # [N] ... and stops being loaded below this (hysteresis)
    touchdown_on: float = 0.10  # [1] of the weight: touchdown detected above this force (an
    # airborne foot's sensor reads up to ~0.05 W of its own inertia on kairo)
    touchdown_off: float = 0.03  # [1] of the weight: lift-off detected below this force
    min_flight: float = 0.05  # [s] a touchdown counts after at least this long off the floor
    # ... and while MuJoCo has a contact between the foot and the environment (truth): a
    # swinging foot's sensor can read 0.1 W of its own inertia when a re-plan jerks it
    touchdown_contact: bool = True

    def __post_init__(self) -> None:
        for f in ("max_foot_tilt", "max_edge_time", "max_slip", "rest_delay", "rest_window",
                  "rest_com_speed", "edge_band", "contact_force", "loaded_force",
                  "unloaded_force", "touchdown_on", "touchdown_off", "min_flight"):  # fmt: skip
            check_positive(f, getattr(self, f))
        if self.unloaded_force >= self.loaded_force:
            raise ConfigError(
                f"unloaded_force={self.unloaded_force} must be < loaded_force={self.loaded_force}"
            )
        if self.touchdown_off >= self.touchdown_on:
            raise ConfigError(
                f"touchdown_off={self.touchdown_off} must be < touchdown_on={self.touchdown_on}"
            )
        if self.rest_window > self.rest_delay:
            raise ConfigError(f"rest_window={self.rest_window} > rest_delay={self.rest_delay}")


class BalanceJudge(Observer):
    """Accumulates the balance figures of one run; :meth:`summary` gives them and the verdict.

    Args:
        rules: Thresholds (default :class:`FailureRules`).
    """

    def __init__(self, rules: FailureRules | None = None) -> None:
        self.rules = FailureRules() if rules is None else rules
        self._started = False

    # ---- setup -------------------------------------------------------------------------
    def on_start(self, loop: Loop) -> None:
        """Look up the sole geoms, sole sites and floor of the simulated scene."""
        sim = loop.session.sim
        model = sim.model
        robot = loop.session.robot
        self._model, self._data = model, sim.data
        self._sole_geom = np.array([model.geom(f.sole_geom).id for f in robot.feet])
        self._floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, names.FLOOR_GEOM)
        signs = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1]], dtype=float)
        self._corner_local = signs[None] * model.geom_size[self._sole_geom][:, None, :]  # (2,4,3)
        self._dt = loop.session.dt
        last = loop.session.last_meas
        self.landings = LandingLog(
            model,
            robot,
            self.rules,
            loop.session.controller.plan,
            float(loop.session.time),
            last.normal_force if last else None,
        )
        self._loaded = np.zeros(2, dtype=bool)
        self._anchor: list[np.ndarray | None] = [None, None]  # (4, 2) corners when loaded
        self.min_margin = math.inf
        self.edge_ticks = 0
        self.undefined_zmp_ticks = 0  # loaded ticks without a measured ZMP (see on_tick)
        self.loaded_ticks = 0
        self.max_tilt = 0.0  # [rad]
        self.max_slip = 0.0  # [m]
        self._zmp_sq = 0.0
        self._zmp_n = 0
        self._last_com: np.ndarray | None = None
        self.fell = False
        self.fall_reason: str | None = None
        self._rest_speeds: list[float] = []
        self.rest_checked = False
        self.at_rest: bool | None = None
        self.max_rest_speed: float | None = None
        self.last_time = 0.0
        self._plan = loop.session.controller.plan
        self._controller = loop.session.controller
        self._started = True

    # ---- per tick ------------------------------------------------------------------------
    def _sole_corners(self) -> np.ndarray:
        d = self._data
        rot = d.geom_xmat[self._sole_geom].reshape(2, 3, 3)
        return d.geom_xpos[self._sole_geom][:, None, :] + np.einsum(
            "kij,knj->kni", rot, self._corner_local
        )  # (2, 4, 3)

    def on_tick(self, loop: Loop, out: TickOutput, meas: Measurement) -> None:
        """Accumulate this tick's figures."""
        r = self.rules
        d = self._data
        t = out.time
        self.last_time = t
        plan = loop.session.controller.plan
        self._plan = plan
        if meas.fell and not self.fell:
            self.fell, self.fall_reason = True, meas.fall_reason
        fz = np.asarray(meas.normal_force, dtype=float)
        corners = self._sole_corners()
        # Support hull of the soles bearing load, and the measured ZMP's margin in it.
        bearing = fz >= r.contact_force
        zmp = meas.zmp_in_world
        if bearing.any() and not np.all(np.isfinite(zmp)):
            # The F/T total is not positive although one foot bears load: an airborne
            # foot's sensor reads its own inertia (up to ~0.05 W) against a foot that
            # is just being loaded. No measured ZMP exists this tick; it is counted.
            self.undefined_zmp_ticks += 1
        elif bearing.any():
            hull = convex_hull(corners[bearing][..., :2].reshape(-1, 2))
            if len(hull) >= 3:
                margin = point_margin_in_polygon(zmp, hull)
            else:
                margin = -math.inf
            self.min_margin = min(self.min_margin, margin)
            self.loaded_ticks += 1
            if margin < r.edge_band:
                self.edge_ticks += 1
        # Tilt and slip of loaded feet (hysteresis on "loaded").
        if self._floor >= 0:
            floor_z = d.geom_xmat[self._floor].reshape(3, 3)[:, 2]
        else:
            floor_z = np.array([0.0, 0.0, 1.0])
        for k in range(2):
            if self._loaded[k]:
                self._loaded[k] = fz[k] > r.unloaded_force
            else:
                self._loaded[k] = fz[k] > r.loaded_force
            if not self._loaded[k]:
                self._anchor[k] = None
                continue
            normal = d.geom_xmat[self._sole_geom[k]].reshape(3, 3)[:, 2]
            tilt = math.acos(float(np.clip(normal @ floor_z, -1.0, 1.0)))
            self.max_tilt = max(self.max_tilt, tilt)
            xy = corners[k, :, :2]
            if self._anchor[k] is None:
                self._anchor[k] = xy.copy()
            else:
                slip = float(np.max(np.linalg.norm(xy - self._anchor[k], axis=1)))
                self.max_slip = max(self.max_slip, slip)
        # ZMP tracking in the plan's single support.
        if in_single_support(plan, t) and np.all(np.isfinite(meas.zmp_in_world)):
            err = meas.zmp_in_world - out.pattern.zmp_ref_in_world
            self._zmp_sq += float(err @ err)
            self._zmp_n += 1
        self.landings.update(d, t, fz, plan)
        # Rest after the reference ends (CoM speed by finite differences).
        check_at = plan.end_time + r.rest_delay
        if check_at - r.rest_window <= t and not self.rest_checked:
            com = meas.com_in_world[:2]
            if self._last_com is not None:
                v = (com - self._last_com) / self._dt
                self._rest_speeds.append(float(np.hypot(v[0], v[1])))
            if t >= check_at - 0.5 * self._dt:
                self.rest_checked = True
                self.max_rest_speed = max(self._rest_speeds, default=0.0)
                self.at_rest = self.max_rest_speed <= r.rest_com_speed
        self._last_com = meas.com_in_world[:2].copy()

    # ---- verdict -----------------------------------------------------------------------
    def summary(self) -> dict[str, Any]:
        """The figures, the verdict and the rules used (JSON-ready)."""
        if not self._started:
            raise ConfigError("BalanceJudge.summary() before the run started")
        r = self.rules
        out: dict[str, Any] = {
            "min_support_margin": float(self.min_margin) if self.loaded_ticks else None,
            "edge_time": self.edge_ticks * self._dt,
            "max_foot_tilt": math.degrees(self.max_tilt),
            "max_slip": self.max_slip,
            "zmp_error_rms": math.sqrt(self._zmp_sq / self._zmp_n) if self._zmp_n else None,
            **self.landings.summary(self._plan, self.last_time),
            "undefined_zmp_ticks": self.undefined_zmp_ticks,
            "rest_checked": self.rest_checked,
            "at_rest": self.at_rest,
            "max_rest_speed": self.max_rest_speed,
        }
        reasons = []
        if self.fell:
            reasons.append(f"fall: {self.fall_reason}")
        if out["max_foot_tilt"] > r.max_foot_tilt:
            reasons.append(f"loaded foot tilted {out['max_foot_tilt']:.2f} deg")
        if out["edge_time"] > r.max_edge_time:
            reasons.append(f"ZMP at the support edge for {out['edge_time']:.3f} s")
        if self.max_slip > r.max_slip:
            reasons.append(f"loaded foot slipped {1e3 * self.max_slip:.1f} mm")
        if self.rest_checked and not self.at_rest:
            reasons.append(
                f"not at rest {r.rest_delay:g} s after the reference ended "
                f"(CoM speed {self.max_rest_speed:.3f} m/s)"
            )
        est = getattr(self._controller, "estimator", None)
        if est is not None and est.error_count:
            out["com_estimation_error_rms"] = math.sqrt(est.error_sq_sum / est.error_count)
            out["com_estimation_error_max"] = est.max_error
        out["failed"] = bool(reasons)
        out["failure_reason"] = "; ".join(reasons) if reasons else None
        out["failure_rules"] = asdict(r)
        return out


def in_single_support(plan: Any, t: float) -> bool:
    """Whether the plan has one foot in the air at tick ``t`` [s]: t in [lift-off, landing).

    Judged at t + 1 ns, so that a tick at a planned lift-off or landing is in or out the
    same way at every step, not by the rounding of the plan's sums of durations.
    """
    return plan.phase_at(t + 1e-9).kind == "single"


def judge_plan(
    robot_name: Any,
    plan: Any,
    config: Any = None,
    disturbance: Any = None,
    rules: FailureRules | None = None,
    after_end: float | None = None,
) -> dict[str, Any]:
    """Walk ``plan`` under the judge until ``after_end`` past its end (or a fall).

    ``after_end`` defaults to the rest delay plus one tick, so that the rest rule is
    checked. Returns the judge's summary with ``robot`` and ``simulated_time``.
    """
    from hrpstop.robots.registry import get_robot
    from hrpstop.runs.loop import FallJudge, Loop
    from hrpstop.runs.session import Session

    robot = get_robot(robot_name)
    session = Session(robot, plan, config, disturbance=disturbance)
    judge = BalanceJudge(rules)
    after = judge.rules.rest_delay + 2 * session.dt if after_end is None else after_end
    n = round((plan.end_time + after) / session.dt)
    Loop(session, [judge, FallJudge()]).run(max_ticks=n)
    out = {"robot": robot.name, **judge.summary()}
    out["simulated_time"] = judge.last_time
    return out


def judge_walk(
    robot_name: str | None = None,
    n_steps: int = 10,
    config: Any = None,
    disturbance: Any = None,
    rules: FailureRules | None = None,
) -> dict[str, Any]:
    """The straight walk of :func:`hrpstop.runs.walk.run_walk`, judged."""
    from hrpstop.pattern.gait import straight_walk
    from hrpstop.robots.registry import get_robot
    from hrpstop.runs.walk import walk_params_for

    robot = get_robot(robot_name)
    plan = straight_walk(walk_params_for(robot, n_steps))
    # The description itself, not its name: a robot file's name is not registered.
    return judge_plan(robot, plan, config, disturbance, rules)


def main(argv: list[str] | None = None) -> None:
    """``python -m hrpstop.runs.judge [robot] [n_steps] [disturbance]``: print the summary."""
    import json
    import sys

    from hrpstop.sim.disturbances import parse_disturbance

    args = sys.argv[1:] if argv is None else argv
    robot = args[0] if args else None
    n = int(args[1]) if len(args) > 1 else 10
    dist = parse_disturbance(args[2]) if len(args) > 2 else None
    summary = judge_walk(robot, n, disturbance=dist)
    summary.pop("failure_rules")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
