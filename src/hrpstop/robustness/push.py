"""Pushes at the waist in mid single support while walking, judged: does the robot survive?

One trial (:func:`push_walk`) walks a straight plan, pushes the waist during one
step's single support, and judges the run with the balance failure rule until
its rest delay after the plan's end. The grid (:func:`push_grid`, ``python -m
hrpstop.robustness.push``) runs forward and both sideways directions over a range of
impulses with the controller's push recovery by stepping off and on
(:mod:`hrpstop.control.step_adjustment`), and writes the rows as JSON and a
Markdown table.

"Survives" is "does not fall". The failure rule is reported too, but for a push
it fails almost always by its edge time: a push of I over 0.1 s at the waist
(about 0.8 m up) is a moment of 8 I N m, which the standing sole can hold with its
CoP inside it only while 8 I is below the weight times the CoP's reach (kairo:
569 N x 0.158 m forward, 0.069 m sideways): over about 11 N s forward and 5 N s
sideways the CoP sits on the sole's edge for the whole push.

    python -m hrpstop.robustness.push --robot kairo --robot talos --out docs/data/push_recovery
    python -m hrpstop.robustness.push --robot kairo --robot talos --hip-strategy \
        --out docs/data/push_recovery_hip
    MUJOCO_GL=egl python -m hrpstop.robustness.push --film docs/figures/push_recovery_kairo.png
"""

from __future__ import annotations

import argparse
import json
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from hrpstop.errors import ConfigError

__all__ = ["DIRECTIONS", "push_grid", "push_walk"]

#: Push directions [deg] in the horizontal plane: 0 forward, 90 to the left.
DIRECTIONS = {"forward": 0.0, "left": 90.0, "right": -90.0}
_JUDGED = ("fell", "failed", "failure_reason", "min_support_margin", "edge_time",
           "max_foot_tilt", "max_slip")  # fmt: skip


def push_walk(
    robot: Any = "kairo",
    impulse: float = 20.0,
    direction: float = 0.0,
    step: int = 3,
    phase: float = 0.3,
    n_steps: int = 6,
    step_adjustment: bool = False,
    observers: list[Any] | None = None,
    hip_strategy: bool = False,
) -> dict[str, Any]:
    """Walk ``n_steps``, push the waist at ``phase`` of step ``step``'s single support.

    Args:
        robot: Robot name or description.
        impulse: The push [N s] (over the disturbance's 0.1 s).
        direction: Its direction [deg], 0 forward, 90 to the left.
        step: The step whose swing is pushed (0-based).
        phase: Where in that swing [1], 0 lift-off, 1 landing.
        n_steps: Full-length steps of the walk.
        step_adjustment: The controller's push recovery by stepping.
        observers: More observers of the run (e.g. a trace).
        hip_strategy: The controller's hip strategy (:mod:`hrpstop.control.hip_strategy`).

    Returns the judge's figures, ``fell`` and the step moves (time [s], step, offset [m],
    landing made sooner by [s]).
    """
    from hrpstop.control.walking_config import WalkingConfig
    from hrpstop.pattern.gait import straight_walk
    from hrpstop.robots.registry import get_robot
    from hrpstop.runs.judge import BalanceJudge
    from hrpstop.runs.loop import FallJudge, Loop
    from hrpstop.runs.session import Session
    from hrpstop.runs.walk import walk_params_for
    from hrpstop.sim.disturbances import Disturbance

    desc = get_robot(robot)
    plan = straight_walk(walk_params_for(desc, n_steps))
    if not 0 <= step < len(plan.steps) - 1:
        raise ConfigError(f"step={step}; valid: 0..{len(plan.steps) - 2} for {n_steps} steps")
    if not 0.0 <= phase < 1.0:
        raise ConfigError(f"phase={phase}; valid: [0, 1)")
    s = plan.steps[step]
    t_push = s.liftoff_time + phase * (s.landing_time - s.liftoff_time)
    push = Disturbance(push=impulse, push_dir=math.radians(direction), push_time=t_push)
    config = WalkingConfig(step_adjustment=step_adjustment, hip_strategy=hip_strategy)
    session = Session(desc, plan, config, disturbance=push)
    judge, fall = BalanceJudge(), FallJudge()
    after = judge.rules.rest_delay + 2 * session.dt
    ticks = round((plan.end_time + after) / session.dt)
    Loop(session, [*(observers or []), judge, fall]).run(max_ticks=ticks)
    summary = judge.summary()
    adjuster = session.controller.step_adjustment
    moves = [] if adjuster is None else adjuster.adjustments
    return {
        "robot": desc.name,
        "impulse": impulse,
        "direction": direction,
        "step": step,
        "phase": phase,
        "push_time": t_push,
        "step_adjustment": step_adjustment,
        "hip_strategy": hip_strategy,
        **{k: summary[k] for k in _JUDGED if k != "fell"},
        "fell": bool(fall.fell),
        "moves": [
            {
                "time": m.time,
                "step": m.step_index,
                "offset": list(m.offset_in_world),
                "sooner": m.planned_landing_time - m.landing_time,
            }
            for m in moves
        ],
    }


def _row(args: tuple) -> dict[str, Any]:
    robot, impulse, direction, adjust, hip = args
    return push_walk(robot, impulse, direction, step_adjustment=adjust, hip_strategy=hip)


def push_grid(
    robots: list[str],
    impulses: dict[str, list[float]],
    workers: int = 2,
    hip_strategy: bool = False,
) -> list[dict[str, Any]]:
    """Every robot x direction x impulse, with the push recovery off and on."""
    jobs = [
        (robot, impulse, DIRECTIONS[name], adjust, hip_strategy)
        for robot in robots
        for name, values in impulses.items()
        for impulse in values
        for adjust in (False, True)
    ]
    with ProcessPoolExecutor(workers) as pool:
        return list(pool.map(_row, jobs))


def _table(rows: list[dict[str, Any]]) -> str:
    names = {v: k for k, v in DIRECTIONS.items()}
    lines = [
        "| robot | push | recovery | fell | tilt [°] | edge [s] | slip [mm] | moves |",
        "|---|---|---|---|---|---|---|---|",
    ]
    if any(r.get("hip_strategy") for r in rows):
        lines.insert(0, "The hip strategy on in every run (`--hip-strategy`).\n")
    for r in rows:
        moves = "; ".join(
            f"{m['time']:.3f} s: step {m['step']} ({1e3 * m['offset'][0]:+.0f}, "
            f"{1e3 * m['offset'][1]:+.0f}) mm, {1e3 * m['sooner']:.0f} ms sooner"
            for m in r["moves"]
        )
        lines.append(
            f"| {r['robot']} | {r['impulse']:g} N s {names[r['direction']]} | "
            f"{'on' if r['step_adjustment'] else 'off'} | {'**yes**' if r['fell'] else 'no'} | "
            f"{r['max_foot_tilt']:.2f} | {r['edge_time']:.3f} | {1e3 * r['max_slip']:.1f} | "
            f"{moves or '-'} |"
        )
    return "\n".join(lines) + "\n"


def film(path: str, robot: str = "kairo", impulse: float = 20.0, direction: float = 90.0) -> None:
    """Front-view filmstrips of one push without and with the recovery step, one PNG each.

    ``path`` gets ``_off`` and ``_on`` before its suffix; frames from 0.1 s before the
    push to 1.0 s after it.
    """
    import numpy as np

    from hrpstop.robots import loading
    from hrpstop.robots.registry import get_robot
    from hrpstop.runs.trace import TraceObserver
    from hrpstop.viz.filmstrip import render_filmstrip

    model = loading.mujoco_model(get_robot(robot))
    for adjust, tag in ((False, "off"), (True, "on")):
        tracer = TraceObserver()
        row = push_walk(robot, impulse, direction, step_adjustment=adjust, observers=[tracer])
        times = np.asarray(tracer.trace.time)
        keep = (times >= row["push_time"] - 0.1) & (times <= row["push_time"] + 1.0)
        out = Path(path)
        render_filmstrip(
            model, np.asarray(tracer.trace.qpos)[keep], times[keep],
            out.with_name(f"{out.stem}_{tag}{out.suffix}"), n_frames=8,
            title=f"{robot}: {impulse:g} N s push at {direction:g} deg, recovery step {tag}"
            f" ({'fell' if row['fell'] else 'no fall'})",
            azimuth=180.0,
        )  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """``python -m hrpstop.robustness.push``: the grid, as JSON and a Markdown table."""
    from hrpstop.atomic import atomic_write_text

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--robot", action="append", default=None, help="robot (repeatable; kairo)")
    p.add_argument("--out", default=None, help="folder for push_recovery.{json,md}")
    p.add_argument("--film", default=None, metavar="PNG", help="filmstrips of a 20 N s side push")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--quick", action="store_true", help="one impulse per direction")
    p.add_argument(
        "--scale", type=float, default=1.0,
        help="multiply every impulse (e.g. 0.5 for a robot of half kairo's 58 kg)",
    )  # fmt: skip
    p.add_argument(
        "--hip-strategy", action="store_true",
        help="the controller's hip strategy on in every run (default: off; docs/balance.md)",
    )  # fmt: skip
    args = p.parse_args(argv)
    if not (math.isfinite(args.scale) and args.scale > 0):
        p.error(f"--scale {args.scale}: valid: a positive number")
    if args.film is not None:
        film(args.film, (args.robot or ["kairo"])[0])
    if args.out is None:
        if args.film is None:
            p.error("give --out DIR (the grid) or --film PNG")
        return 0
    if args.quick:
        impulses = {"forward": [40.0], "left": [20.0], "right": [20.0]}
    else:
        impulses = {
            "forward": [20.0, 30.0, 40.0],
            "left": [10.0, 15.0, 20.0, 25.0],
            "right": [10.0, 15.0, 20.0, 25.0],
        }
    impulses = {name: [args.scale * i for i in values] for name, values in impulses.items()}
    rows = push_grid(args.robot or ["kairo"], impulses, args.workers, args.hip_strategy)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "push_recovery.json", json.dumps(rows, indent=1) + "\n")
    atomic_write_text(out / "push_recovery.md", _table(rows))
    print(_table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
