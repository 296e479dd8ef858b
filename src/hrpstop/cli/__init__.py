"""The ``hrpstop`` command line.

Each module of this package (other than those starting with ``_``) is one
command group and exposes ``register(subparsers)``. Modules import their heavy
dependencies inside the command functions, so that ``--help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from hrpstop.errors import HrpstopError

__all__ = ["build_parser", "main"]


class _Version(argparse.Action):
    """``--version``: which code this is (:mod:`hrpstop.provenance`), then exit."""

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        from hrpstop.provenance import provenance

        p = provenance()
        commit = p["commit"] or "not a git checkout"
        print(f"hrpstop {p['hrpstop']} (source {p['source']}, commit {commit})")
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser with every command group registered."""
    parser = argparse.ArgumentParser(
        prog="hrpstop",
        description="Emergent walking stop for humanoids: preview control, criteria maps, MuJoCo.",
    )
    parser.add_argument(
        "--version", action=_Version, nargs=0,
        help="print the version, the package's source digest and its git commit, and exit",
    )  # fmt: skip
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    package = importlib.import_module(__name__)
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the process exit code."""
    import os

    if not os.environ.get("DISPLAY") and "MUJOCO_GL" not in os.environ:
        os.environ["MUJOCO_GL"] = "egl"  # headless: offscreen rendering without a display
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code = args.func(args)
    except HrpstopError as error:
        print(f"hrpstop: error: {error}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into e.g. `head`
        sys.stderr.close()
        return 0
    return int(code or 0)


if __name__ == "__main__":
    sys.exit(main())
