"""``hrpstop replay PATH``: open a recording in the Rerun viewer, check it, or screenshot it."""

from __future__ import annotations

import argparse

STOP_ENTITIES = ("stop/command", "stop/s1", "stop/ts1")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``replay`` command."""
    p = subparsers.add_parser(
        "replay",
        help="open an .rrd recording (Rerun viewer) or --check it; or render a --states file",
    )
    p.add_argument("path", nargs="?", default=None, help="recording file (.rrd)")
    p.add_argument(
        "--states",
        metavar="PATH.npz",
        default=None,
        help="a state file (`hrpstop walk/stop --states`): render it with --frames, "
        "offscreen, without rerunning the controller",
    )
    p.add_argument(
        "--frames",
        metavar="PNG",
        default=None,
        help="with --states: write a filmstrip PNG of MuJoCo renders of the recorded states",
    )
    p.add_argument(
        "--check",
        action="store_true",
        help="validate the entities (robot, CoM, ZMP, polygon, feet, events), no viewer",
    )
    p.add_argument(
        "--screenshot",
        metavar="PNG",
        default=None,
        help="serve the recording with Rerun's web viewer, open it in headless Chromium "
        "(/usr/bin/chromium) and save what it shows (takes 30 s to minutes without a GPU)",
    )
    p.add_argument(
        "--wait",
        type=float,
        default=300.0,
        help="with --screenshot: longest wait for the viewer to load [s] (default 300)",
    )
    p.add_argument("--json", action="store_true", help="print the check or screenshot as JSON")
    p.set_defaults(func=_run)


def _viewer() -> str | None:
    import shutil
    import sys
    from pathlib import Path

    local = Path(sys.executable).with_name("rerun")
    return str(local) if local.is_file() else shutil.which("rerun")


def check_recording(path: str) -> dict:
    """Which required entities the recording holds and which it lacks."""
    from hrpstop.viz.recording import ENTITIES, recorded_entities

    found = recorded_entities(path)
    want = list(ENTITIES)
    missing = [e for e in want if e not in found]
    robot = sorted(e for e in found if e.startswith("world/robot/"))
    stop = [e for e in STOP_ENTITIES if e in found]
    return {
        "path": path,
        "ok": not missing and bool(robot),
        "missing": missing,
        "robot_links": len([e for e in robot if "/geom_" not in e]),
        "stop_annotations": stop,
        "entities": len(found),
    }


def _run(args: argparse.Namespace) -> int:
    import os
    import subprocess
    from pathlib import Path

    from hrpstop.cli._common import emit_json
    from hrpstop.errors import ConfigError

    if args.states is not None or args.frames is not None:
        return _replay_states(args)
    if args.path is None:
        raise ConfigError(
            "give a recording: `hrpstop replay PATH.rrd [--check|--screenshot PNG]`, "
            "or a state file: `hrpstop replay --states PATH.npz --frames PNG`"
        )
    path = Path(args.path)
    if not path.is_file():
        raise ConfigError(f"recording {path} does not exist; make one with `hrpstop stop --rrd`")
    if args.screenshot:
        from hrpstop.errors import check_positive
        from hrpstop.viz.screenshot import screenshot_recording

        check_positive("--wait", args.wait)
        stats = screenshot_recording(path, args.screenshot, wait=args.wait)
        report = {"path": str(path), "screenshot": args.screenshot, **stats.to_dict()}
        if args.json:
            emit_json(report)
        else:
            print(f"wrote {args.screenshot} ({stats.width}x{stats.height} px)")
        return 0
    if args.check:
        try:
            report = check_recording(str(path))
        except Exception as error:  # a damaged file fails inside rerun in many ways
            raise ConfigError(f"{path} is not a readable Rerun recording: {error}") from error
        if args.json:
            emit_json(report)
        else:
            state = "ok" if report["ok"] else f"missing {report['missing']}"
            print(
                f"{path}: {state}; {report['entities']} entities, stop {report['stop_annotations']}"
            )
        return 0 if report["ok"] else 1
    viewer = _viewer()
    command = f"{viewer or 'rerun'} {path}"
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        print(
            "hrpstop replay: no display here (DISPLAY/WAYLAND_DISPLAY unset); on a machine "
            f"with one, run:\n  {command}\n(or `hrpstop replay {path} --check` to validate it)"
        )
        return 0
    if viewer is None:
        raise ConfigError("the `rerun` viewer is not installed; `pip install rerun-sdk`")
    subprocess.Popen([viewer, str(path)])  # the viewer outlives this command
    print(f"opened {path} in the Rerun viewer")
    return 0


def _replay_states(args: argparse.Namespace) -> int:
    """``--states PATH.npz --frames PNG``: a filmstrip of the recorded states."""
    from pathlib import Path

    from hrpstop.cli._common import emit_json
    from hrpstop.errors import ConfigError
    from hrpstop.runs.states import load_states

    if args.states is None or args.frames is None:
        raise ConfigError("--states PATH.npz and --frames PNG go together")
    if args.path is not None or args.check or args.screenshot:
        raise ConfigError("--states does not take an .rrd PATH, --check or --screenshot")
    if Path(args.frames).suffix.lower() != ".png":
        raise ConfigError(f"--frames {args.frames} must end in .png")
    states = load_states(args.states)
    from hrpstop.viz.filmstrip import render_states_filmstrip

    render_states_filmstrip(states, args.frames)
    report = {
        "states": args.states,
        "frames": args.frames,
        "robot": states.robot,
        "ticks": states.n_ticks,
        "time": [float(states.time[0]), float(states.time[-1])],
    }
    if args.json:
        emit_json(report)
    else:
        print(f"wrote {args.frames} ({states.robot}, {states.n_ticks} ticks)")
    return 0
