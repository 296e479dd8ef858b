"""Helpers shared by the command modules."""

from __future__ import annotations

import json
import sys
from typing import Any

from hrpstop.jsonable import to_jsonable


def emit_json(obj: Any) -> None:
    """Print ``obj`` as indented JSON on standard output."""
    json.dump(to_jsonable(obj), sys.stdout, indent=2)
    sys.stdout.write("\n")


def add_trial_outputs(p: Any) -> None:
    """The options ``walk`` and ``stop`` share: IK choice and what a run writes."""
    p.add_argument("--rrd", default=None, help="write a Rerun recording to this path")
    p.add_argument("--frames", default=None, help="write a filmstrip PNG of MuJoCo renders")
    add_angular_momentum_switch(p)
    add_controller_switches(p)
    p.add_argument("--video", default=None, help="write an MP4 of MuJoCo renders to this path")
    p.add_argument(
        "--states",
        default=None,
        metavar="PATH.npz",
        help="write the per-tick MuJoCo state trajectory and the scene MJCF to this .npz "
        "(replay it with `hrpstop replay --states PATH.npz --frames F.png`)",
    )


def add_feedforward_option(p: Any) -> None:
    """``--[no-]momentum-feedforward``: the CoM stage that cancels the predicted L̇ ZMP shift."""
    _add_switch(
        p,
        "--momentum-feedforward",
        "add (or, with --no-..., leave out) the CoM offset that cancels the predicted "
        "ZMP shift of the whole body's angular momentum (default: on; docs/balance.md)",
    )


def add_servo_ramp_option(p: Any) -> None:
    """``--[no-]ramp-feedforward``: the servos ramp (or hold) the velocity feed-forward."""
    _add_switch(
        p,
        "--ramp-feedforward",
        "ramp the servos' velocity feed-forward over each control tick with the joint "
        "references (default), or with --no-... hold it over the tick (the servo model "
        "before 2026-12-17; docs/balance.md)",
    )


def add_deflection_option(p: Any) -> None:
    """``--deflection off|measured|planned``: the servo-deflection compensation's loads."""
    from hrpstop.control.walking_config import DEFLECTION_MODES

    p.add_argument(
        "--deflection",
        choices=DEFLECTION_MODES,
        default=None,
        help="add the expected servo deflection tau/kp to the joint references, for the "
        "F/T-measured loads or the stabilizer's planned ones (default: off; docs/balance.md)",
    )


def add_angular_momentum_switch(p: Any, scope: str = "") -> None:
    """``--[no-]angular-momentum-task`` and its alias ``--free-angular-momentum`` (= ``--no-...``).

    ``scope`` starts the help text (e.g. "gait-cycle sweep: ").
    """
    import argparse

    p.add_argument(
        "--angular-momentum-task",
        action=argparse.BooleanOptionalAction,
        default=None,
        help=f"{scope}control (or, with --no-..., leave free) the centroidal angular momentum "
        "L in the whole-body IK (default: the robot's, L free unless its file says otherwise)",
    )
    p.add_argument(
        "--free-angular-momentum",
        dest="angular_momentum_task",
        action="store_false",
        help="the same as --no-angular-momentum-task: the L task off, for comparison",
    )


def add_controller_switches(p: Any) -> None:
    """The controller options every physics command takes (see walking_config_from)."""
    add_feedforward_option(p)
    add_servo_ramp_option(p)
    add_deflection_option(p)
    _add_switch(
        p,
        "--step-adjustment",
        "push recovery by stepping: a DCM error beyond the ankle's reach in single support "
        "moves the swinging step to where the DCM will be and lands it sooner (default: on; "
        "--no-step-adjustment: the steps as planned; docs/balance.md)",
    )
    _add_switch(
        p,
        "--late-liftoff",
        "a foot the F/T sensor still sees on the floor early in its planned swing stays a "
        "support foot for the stabilizer until it leaves (default: off; docs/balance.md)",
    )
    _add_switch(
        p,
        "--hip-strategy",
        "the hip strategy: the DCM feedback's ZMP beyond the standing sole becomes a rate "
        "of the centroidal angular momentum the whole-body IK turns the upper body for "
        "(default: off; docs/balance.md)",
    )


def _add_switch(p: Any, flag: str, text: str) -> None:
    """A ``--flag/--no-flag`` option whose absence (None) leaves the WalkingConfig default."""
    import argparse

    p.add_argument(flag, action=argparse.BooleanOptionalAction, default=None, help=text)


def walking_config_from(args: Any, **fields: Any) -> Any:
    """The WalkingConfig of the controller options (IK choice, feed-forwards, deflection)."""
    from hrpstop.control.walking_config import WalkingConfig

    switches = (
        "momentum_feedforward", "ramp_feedforward", "step_adjustment", "late_liftoff",
        "hip_strategy",
    )  # fmt: skip
    for name in switches:
        if getattr(args, name, None) is not None:
            fields[name] = getattr(args, name)
    mode = getattr(args, "deflection", None)
    if mode is not None:
        fields["deflection"] = False if mode == "off" else mode
    return WalkingConfig(ik_gains=ik_gains_from(args), **fields)


def ik_gains_from(args: Any) -> Any:
    """IkGains for ``--[no-]angular-momentum-task``; None (the robot's) when not given."""
    if args.angular_momentum_task is None:
        return None
    from hrpstop.control.ik_interface import IkGains

    return IkGains(free_angular_momentum=not args.angular_momentum_task)


def trial_observers(args: Any) -> list[Any]:
    """The observers ``--states`` and ``--rrd`` ask for (the state file's suffix is checked now)."""
    observers: list[Any] = []
    if args.states is not None:
        from hrpstop.runs.states import StateRecorder

        observers.append(StateRecorder(args.states))
    if args.rrd is not None:
        from hrpstop.viz.rerun_observer import RerunObserver

        observers.append(RerunObserver(args.rrd))
    return observers


def write_renders(
    args: Any, model: Any, trace: Any, out: dict, title: str, marks: dict | None = None
) -> None:
    """``--frames`` and ``--video`` of a finished run's trace; their paths go into ``out``."""
    import numpy as np

    if args.frames:
        from hrpstop.viz.filmstrip import render_filmstrip

        render_filmstrip(
            model, np.asarray(trace.qpos), np.asarray(trace.time), args.frames,
            marks=marks or {}, title=title,
        )  # fmt: skip
        out["frames"] = args.frames
    if args.video:
        from hrpstop.viz.video import render_video

        render_video(
            model, np.asarray(trace.qpos), np.asarray(trace.time), args.video, size=(480, 360)
        )
        out["video"] = args.video
