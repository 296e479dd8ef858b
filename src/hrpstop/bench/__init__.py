"""Benchmarks behind ``hrpstop bench``.

Each module of this package (other than those starting with ``_``) exposes
``run(quick: bool) -> dict[str, float]``; ``hrpstop bench`` merges the dicts.
Ratios are always measured side by side in the same run.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable

__all__ = ["available", "run_all"]


def available() -> dict[str, Callable[[bool], dict[str, float]]]:
    """Return the benchmark functions by module name."""
    package = importlib.import_module(__name__)
    out = {}
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda i: i.name):
        if not info.name.startswith("_"):
            out[info.name] = importlib.import_module(f"{__name__}.{info.name}").run
    return out


def run_all(quick: bool = False, only: list[str] | None = None) -> dict[str, float]:
    """Run the benchmarks (all, or those named in ``only``) and merge their figures."""
    results: dict[str, float] = {}
    for name, fn in available().items():
        if only and name not in only:
            continue
        results.update(fn(quick))
    return results
