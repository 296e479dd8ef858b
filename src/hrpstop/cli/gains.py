"""``hrpstop gains``: print the preview-control gains."""

from __future__ import annotations

import argparse


def add_controller_arguments(p: argparse.ArgumentParser) -> None:
    """Add the preview-controller parameters (shared by several commands)."""
    p.add_argument("--zc", type=float, default=None, help="CoM height z_c [m] (default 0.814)")
    p.add_argument("--dt", type=float, default=None, help="sampling period [s] (default 0.005)")
    p.add_argument("--preview", type=float, default=None, help="preview horizon [s] (default 1.6)")
    p.add_argument("--qe", type=float, default=None, help="ZMP error weight Qe (default 1)")
    p.add_argument("--r", type=float, default=None, help="jerk-increment weight R (default 1e-6)")


def controller_params_from(args: argparse.Namespace):
    """Build :class:`~hrpstop.pattern.preview.PreviewParams` from parsed arguments."""
    from hrpstop.pattern.preview import PreviewParams

    names = {"zc": "com_height", "dt": "dt", "preview": "preview_time", "qe": "qe", "r": "r"}
    given = {
        field: getattr(args, arg) for arg, field in names.items() if getattr(args, arg) is not None
    }
    return PreviewParams(**given)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``gains`` command."""
    p = subparsers.add_parser("gains", help="preview-control gains (Kajita 2003 convention)")
    add_controller_arguments(p)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json
    from hrpstop.pattern.preview import PreviewGains

    gains = PreviewGains.from_params(controller_params_from(args))
    out = {
        "integral_gain": gains.integral_gain,
        "state_gain": gains.state_gain,
        "preview_gain": gains.kajita_preview_gain,
        "closed_loop_spectral_radius": gains.spectral_radius,
    }
    if args.json:
        emit_json(out)
    else:
        print(f"G_i = {out['integral_gain']:.6g}")
        print(f"G_x = {gains.state_gain}")
        gp = gains.kajita_preview_gain
        print(f"G_p = {gp.size} gains, G_p(1) = {gp[0]:.6g}")
        print(f"closed-loop spectral radius = {gains.spectral_radius:.6f}")
    return 0
