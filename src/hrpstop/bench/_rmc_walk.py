"""Closed-loop walk with chosen IK gains, measuring what issue 13 asks (not a registered bench).

``run_plan``/``Session`` build their controller with the default IK gains, so this
module repeats :class:`hrpstop.runs.session.Session`'s tick (controller, servos,
sensors, stabilizer feedback) with ``WalkingController(..., ik_gains=...)``.

Run: ``python -m hrpstop.bench._rmc_walk --robot kairo --steps 10 [--free-angular-momentum]
[--gains JSON] [--no-stabilizer]`` (without ``--free-angular-momentum`` the L task is on).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from typing import Any

import numpy as np

from hrpstop.control.ik_interface import IkGains
from hrpstop.control.momentum import centroidal_angular_momentum
from hrpstop.control.walking import WalkingController
from hrpstop.control.walking_config import WalkingConfig
from hrpstop.pattern.gait import straight_walk
from hrpstop.robots import loading
from hrpstop.robots.registry import get_robot
from hrpstop.runs.session import SETTLE_TIME
from hrpstop.runs.walk import REST_AFTER, walk_params_for
from hrpstop.sim.simulator import Simulator

__all__ = ["walk_with_gains"]


def walk_with_gains(
    robot_name: str,
    n_steps: int,
    gains: IkGains | None = None,
    config: WalkingConfig | None = None,
) -> dict[str, Any]:
    """Walk ``n_steps`` straight in MuJoCo with ``gains``; return the issue-13 figures."""
    robot = get_robot(robot_name)
    pin_model = loading.pinocchio_model(robot)
    pin_data = pin_model.createData()
    mapping = loading.joint_mapping(robot)
    plan = straight_walk(walk_params_for(robot, n_steps))
    c = WalkingController(robot, pin_model, plan, config, ik_gains=gains)
    sim = Simulator(robot, control_dt=c.dt)
    sim.reset(c.initial_q)
    hold = c.ik.joint_angles()
    for _ in range(round(SETTLE_TIME / c.dt)):
        sim.step(hold)
    mj = sim.model
    lo = np.array([mj.jnt_range[mj.joint(n).id] for n in robot.joint_names])
    qadr = np.array([mj.jnt_qposadr[mj.joint(n).id] for n in robot.joint_names])
    vadr = np.array([mj.jnt_dofadr[mj.joint(n).id] for n in robot.joint_names])
    vmax = np.asarray(robot.velocity_limits)
    n_ticks = round((plan.end_time + REST_AFTER) / c.dt)
    ang, zmp_err, margin, residual, tick_ns = [], [], [], [], []
    ik_ang = []
    relaxed = limited = 0
    pos_excess = vel_excess = ik_pos_excess = 0.0
    fell, reason = False, None
    for _ in range(n_ticks):
        t0 = time.perf_counter_ns()
        out = c.tick()
        tick_ns.append(time.perf_counter_ns() - t0)
        sim.step(out.ik.joint_angles, out.ik.joint_velocities)
        meas = sim.measure()
        c.feedback(meas)
        qpos, qvel = sim.data.qpos.copy(), sim.data.qvel.copy()
        q = mapping.qpos_to_q(qpos)
        v = mapping.qvel_to_v(qpos, qvel)
        ang.append(centroidal_angular_momentum(pin_model, pin_data, q, v))
        ik_ang.append(c.ik.data.Ag[3:] @ out.ik.v)  # the IK's own L at the start of the tick
        zmp_err.append(float(np.linalg.norm(meas.zmp_in_world - out.pattern.zmp_ref_in_world)))
        margin.append(meas.support_margin)
        residual.append(out.ik.foot_task_residual)
        relaxed += out.ik.feet_relaxed
        limited += bool(out.ik.limited_joints)
        ja = qpos[qadr]
        pos_excess = max(pos_excess, float(np.max(np.maximum(lo[:, 0] - ja, ja - lo[:, 1]))))
        ref = out.ik.joint_angles
        ik_pos_excess = max(
            ik_pos_excess, float(np.max(np.maximum(lo[:, 0] - ref, ref - lo[:, 1])))
        )
        vel_excess = max(vel_excess, float(np.max(np.abs(qvel[vadr]) / vmax)))
        if meas.fell:
            fell, reason = True, meas.fall_reason
            break
    ang_a = np.asarray(ang)
    ik_ang_a = np.asarray(ik_ang)
    start = plan.feet_before_step(0)
    mid = 0.5 * (start["left"].xy + start["right"].xy)
    return {
        "robot": robot.name,
        "steps": n_steps,
        "solver": c.ik.gains.solver,
        "free_angular_momentum": c.ik.gains.free_angular_momentum,
        "fell": fell,
        "fall_reason": reason,
        "distance": float(meas.com_in_world[0] - mid[0]),
        "angular_momentum_rms": float(np.sqrt(np.mean(np.sum(ang_a**2, axis=1)))),
        "angular_momentum_rms_xyz": np.sqrt(np.mean(ang_a**2, axis=0)).tolist(),
        "ik_angular_momentum_rms": float(np.sqrt(np.mean(np.sum(ik_ang_a**2, axis=1)))),
        "max_foot_task_residual": float(np.max(residual)),
        "relaxed_ticks": int(relaxed),
        "ik_limited_ticks": int(limited),
        "max_zmp_tracking_error": float(np.nanmax(zmp_err)),
        "min_support_margin": float(np.nanmin(margin)),
        "max_position_limit_excess_measured": pos_excess,  # [rad], > 0: outside the range
        "max_position_limit_excess_reference": ik_pos_excess,  # [rad]
        "max_velocity_ratio_measured": vel_excess,  # |qvel| / limit, > 1: over
        "tick_ms_median": float(np.median(tick_ns)) / 1e6,  # WalkingController.tick alone
        "tick_ms_p99": float(np.percentile(tick_ns, 99)) / 1e6,
        "ticks": len(tick_ns),
    }


def main() -> None:
    """Parse arguments, walk, print JSON."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", default="kairo")
    p.add_argument("--steps", type=int, default=10)
    p.add_argument(
        "--free-angular-momentum", action="store_true", help="L not controlled (else L task on)"
    )
    p.add_argument(
        "--gains", default="{}", help='more IkGains fields as JSON, e.g. \'{"solver": "pinv"}\''
    )
    p.add_argument("--no-stabilizer", action="store_true")
    args = p.parse_args()
    gains = IkGains(
        **{"free_angular_momentum": args.free_angular_momentum, **json.loads(args.gains)}
    )
    config = WalkingConfig(stabilizer=not args.no_stabilizer)
    result = walk_with_gains(args.robot, args.steps, gains, config)
    result["gains"] = dataclasses.asdict(gains)
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
