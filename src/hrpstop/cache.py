"""Where hrpstop keeps what it generates (robot models, criteria maps)."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["cache_dir"]


def cache_dir(explicit: Path | str | None = None) -> Path:
    """Where generated models go: ``explicit``, ``$HRPSTOP_CACHE_DIR``, or the XDG cache."""
    if explicit is not None:
        return Path(explicit)
    if os.environ.get("HRPSTOP_CACHE_DIR"):
        return Path(os.environ["HRPSTOP_CACHE_DIR"])
    xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(xdg) / "hrpstop"
