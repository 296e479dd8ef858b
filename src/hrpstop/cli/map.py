"""``hrpstop map``: build, query and plot ZMP modification criteria maps."""

from __future__ import annotations

import argparse

from hrpstop.pattern.ending import ENDING_KINDS


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``map`` command group (build, query, plot)."""
    from hrpstop.cli.gains import add_controller_arguments

    p = subparsers.add_parser("map", help="ZMP modification criteria maps (paper Sec. III)")
    sub = p.add_subparsers(dest="map_command", metavar="ACTION")
    sub.required = True

    b = sub.add_parser("build", help="build a full-resolution map file (.npz)")
    b.add_argument("--out", required=True, help="map file to write (.npz)")
    b.add_argument(
        "--robot",
        default=None,
        metavar="NAME|PATH.toml",
        help="build for this robot: its gait, cart-table z_c, V_L and single support "
        "(default: the paper's HRP-2 parameters, or --config's)",
    )
    b.add_argument(
        "--config",
        default=None,
        help="MapConfig TOML (or .json) file; with --robot, its grid resolution, s1 range, "
        "vl_2d, ending and settling (the robot gives the rest; without --config, vl_2d is "
        "2 x V_L, the paper's ratio)",
    )
    b.add_argument(
        "--vl",
        type=float,
        default=None,
        help="permissible ZMP error V_L, x and y [m] (default: the robot's, else the config's)",
    )
    b.add_argument("--ending", choices=ENDING_KINDS, default=None, help="stop ending")
    add_controller_arguments(b)
    b.add_argument("--no-progress", action="store_true", help="no progress bar")
    b.set_defaults(func=_build)

    q = sub.add_parser("query", help="the admissible stop at a command time")
    q.add_argument("path", help="map file")
    q.add_argument("--tc", type=float, required=True, help="command time on the phase clock [s]")
    q.add_argument("--ts1", type=float, default=None, help="landing time for s1_interval [s]")
    q.add_argument("--s1", type=float, default=None, help="requested foothold [m]")
    q.add_argument("--json", action="store_true", help="print JSON")
    q.set_defaults(func=_query)

    pl = sub.add_parser("plot", help="write PNGs in the manner of Figs. 4, 6-10")
    pl.add_argument("path", help="map file")
    pl.add_argument("--out", required=True, help="output folder")
    pl.set_defaults(func=_plot)

    from hrpstop.cli import map_validate

    map_validate.register(sub)


def _config_from(args: argparse.Namespace):
    import dataclasses

    from hrpstop.maps.config import MapConfig

    cfg = MapConfig.load(args.config) if args.config else MapConfig()
    names = {"zc": "com_height", "dt": "dt", "preview": "preview_time", "qe": "qe", "r": "r"}
    ctrl = {f: getattr(args, a) for a, f in names.items() if getattr(args, a) is not None}
    if args.robot is not None:
        from hrpstop.control.walking_config import WalkingConfig
        from hrpstop.robots.registry import get_robot
        from hrpstop.runs.spec import TrialSpec

        preview = None
        if ctrl:  # the robot's z_c unless --zc, the defaults unless given
            preview = WalkingConfig().preview_params(get_robot(args.robot))
            preview = dataclasses.replace(preview, **ctrl)
        spec = TrialSpec(
            robot=args.robot,
            method=None,
            controller=WalkingConfig(preview=preview),
            ending=args.ending,
        )
        # Without --config the robot's V_L also sets the previous method's (vl_2d).
        return spec.map_config(vl=args.vl, base=cfg if args.config else None)
    if ctrl:
        cfg = dataclasses.replace(cfg, controller=dataclasses.replace(cfg.controller, **ctrl))
    if args.vl is not None:
        cfg = dataclasses.replace(cfg, vl_x=args.vl, vl_y=args.vl)
    if args.ending is not None:
        cfg = dataclasses.replace(cfg, ending=args.ending)
    return cfg


def _build(args: argparse.Namespace) -> int:
    import sys

    from tqdm import tqdm

    from hrpstop.cli._common import emit_json
    from hrpstop.maps.build import MapBuilder
    from hrpstop.maps.io import save_map

    cfg = _config_from(args)
    builder = MapBuilder(cfg)
    with tqdm(
        total=cfg.grid.n_tc, desc="map t_c", unit="t_c", file=sys.stderr, disable=args.no_progress
    ) as bar:
        cmap = builder.build(progress=lambda done, total: bar.update(done - bar.n))
    path = save_map(cmap, args.out)
    emit_json(
        {
            "path": str(path),
            "cells_x": cfg.grid.n_cells,
            "build_s": cmap.info["build_s"],
            "t_f": cmap.t_f,
            "command_step": cmap.info["command_step"],
            "robot": args.robot,
            "z_c": cfg.controller.com_height,  # [m]
            "vl": cfg.vl_x,  # [m]
            "tc_max": cfg.grid.tc_max,  # [s]
        }
    )
    return 0


def _query(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json
    from hrpstop.maps.decision import choose
    from hrpstop.maps.io import load_map

    cmap = load_map(args.path)
    adm = cmap.admissible_set(args.tc)
    decision = choose(adm, cmap.t_f, s1_request=args.s1)
    out = decision.to_dict()
    if args.ts1 is not None:
        j = cmap.ts1_index(cmap.tc_index(args.tc), args.ts1)
        iv = adm.s1_interval(j)
        out["ts1"] = float(adm.ts1[j])
        out["s1_interval"] = None if iv is None else list(iv)
    else:
        out["ts1"] = decision.ts1
    if args.json:
        emit_json(out)
    else:
        for key, value in out.items():
            print(f"{key:12s} {value}")
    return 0


def _plot(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json
    from hrpstop.maps.io import load_map
    from hrpstop.viz.map_plots import plot_all

    paths = plot_all(load_map(args.path), args.out)
    emit_json({"written": [str(p) for p in paths]})
    return 0
