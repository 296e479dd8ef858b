"""Criteria maps built once per parameter set and kept on disk, keyed by the config's hash.

The key is the SHA-256 of the :class:`~hrpstop.maps.config.MapConfig` JSON with the
walk's ``n_steps`` left out (the map never uses it). A cached file is checked on
load against the full config; a damaged or foreign file is rebuilt. Writes go
through :func:`hrpstop.maps.io.save_map` (temporary file, then rename), so
concurrent builders (sweep workers) never see a half-written map.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
from pathlib import Path

from hrpstop.errors import MapError
from hrpstop.maps.build import CriteriaMap, build_map
from hrpstop.maps.config import MapConfig
from hrpstop.maps.io import load_map, save_map

__all__ = ["cached_map", "config_key", "map_cache_dir"]


def config_key(config: MapConfig) -> str:
    """16 hex digits identifying everything the map depends on."""
    data = config.to_dict()
    data["walk"] = {k: v for k, v in data["walk"].items() if k != "n_steps"}
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def map_cache_dir(explicit: str | os.PathLike[str] | None = None) -> Path:
    """``explicit``, else ``<hrpstop cache>/maps`` (``$HRPSTOP_CACHE_DIR`` or the XDG cache)."""
    if explicit is not None:
        return Path(explicit)
    from hrpstop.cache import cache_dir

    return cache_dir() / "maps"


def cached_map(
    config: MapConfig, cache: str | os.PathLike[str] | None = None
) -> tuple[CriteriaMap, Path, bool]:
    """The map of ``config``: from the cache if there, else built and stored.

    Returns:
        (map, its file, whether it was built now).
    """
    path = map_cache_dir(cache) / f"criteria-{config_key(config)}.npz"
    wanted = dataclasses.replace(config, walk=dataclasses.replace(config.walk, n_steps=0))
    if path.is_file():
        try:
            return load_map(path, config=wanted), path, False
        except MapError:
            pass  # damaged or stale: rebuild below
    cmap = build_map(wanted)
    save_map(cmap, path)
    return cmap, path, True
