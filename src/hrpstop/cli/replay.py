"""``hrpstop replay PATH``: open a recording in the Rerun viewer, check it, or screenshot it."""

from __future__ import annotations

import argparse

STOP_ENTITIES = ("stop/command", "stop/s1", "stop/ts1")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``replay`` command."""
    p = subparsers.add_parser("replay", help="open an .rrd recording (Rerun viewer) or --check it")
    p.add_argument("path", help="recording file (.rrd)")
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
