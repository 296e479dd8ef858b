"""Map files: ``.npz`` arrays plus a JSON metadata entry, versioned and hashed, no pickle.

The metadata records the format name and version, every parameter of the
:class:`~hrpstop.maps.config.MapConfig` that built the map, the build facts and
a SHA-256 over the metadata and every array. Loading checks all of it, so a
truncated, corrupted or foreign file raises :class:`~hrpstop.errors.MapError`
instead of returning garbage; writing goes through a temporary file and a
rename, so a failed write never destroys a good map.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from hrpstop.atomic import atomic_path
from hrpstop.errors import HrpstopError, MapError
from hrpstop.maps.build import CriteriaMap
from hrpstop.maps.config import MapConfig, config_from_dict
from hrpstop.pattern.gait import WalkParams
from hrpstop.pattern.preview import PreviewParams

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "check_compatible", "load_map", "save_map"]

FORMAT_NAME = "hrpstop-criteria-map"
FORMAT_VERSION = 1
_META = "metadata"
_BOOL_ARRAYS = ("valid",)


def _digest(meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    h.update(json.dumps(meta, sort_keys=True).encode())
    for name in sorted(arrays):
        arr = np.ascontiguousarray(arrays[name])
        h.update(f"{name}|{arr.dtype.str}|{arr.shape}".encode())
        h.update(arr.tobytes())
    return h.hexdigest()


def save_map(cmap: CriteriaMap, path: str | os.PathLike[str]) -> Path:
    """Write ``cmap`` to ``path`` atomically; return the path."""
    arrays = {name: np.asarray(getattr(cmap, name)) for name in CriteriaMap.ARRAYS}
    meta = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "config": cmap.config.to_dict(),
        "info": cmap.info,
    }
    meta["content_hash"] = _digest(meta, arrays)
    blob = np.frombuffer(json.dumps(meta, sort_keys=True).encode(), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **arrays, **{_META: blob})
    target = Path(path)
    with atomic_path(target) as tmp:
        tmp.write_bytes(buf.getvalue())
    return target


def load_map(
    path: str | os.PathLike[str],
    controller: PreviewParams | None = None,
    walk: WalkParams | None = None,
    config: MapConfig | None = None,
) -> CriteriaMap:
    """Read a map file and check it.

    Args:
        path: The ``.npz`` file.
        controller: If given, the map must have been built for these controller parameters.
        walk: If given, the map must have been built for this walk (``n_steps`` ignored).
        config: If given, every map parameter must match.

    Raises:
        MapError: Missing, unreadable, truncated, corrupted or foreign file, another
            format version, or a map built for other parameters (the message names
            the differing fields).
    """
    p = Path(path)
    if not p.is_file():
        raise MapError(f"map file {p} does not exist")
    try:
        with np.load(p, allow_pickle=False) as npz:
            if not isinstance(npz, np.lib.npyio.NpzFile):
                raise MapError(f"{p} is a single .npy array, not an hrpstop criteria map")
            names = set(npz.files)
            if _META not in names:
                raise MapError(f"{p} has no '{_META}' entry: not an hrpstop criteria map")
            raw = npz[_META]
            missing = sorted(set(CriteriaMap.ARRAYS) - names)
            arrays = {n: npz[n] for n in CriteriaMap.ARRAYS if n in names}
    except MapError:
        raise
    except Exception as error:
        # A damaged zip or .npy header fails in many ways (BadZipFile, ValueError,
        # EOFError, struct.error, ...); all of them mean "not a readable map".
        raise MapError(
            f"{p} is not a readable map file (truncated or corrupted?): "
            f"{type(error).__name__}: {error}"
        ) from error
    if raw.dtype != np.uint8 or raw.ndim != 1:
        raise MapError(f"{p}: the metadata entry is not UTF-8 JSON bytes")
    try:
        meta = json.loads(bytes(raw).decode())
    except (UnicodeDecodeError, json.JSONDecodeError, TypeError, ValueError) as error:
        raise MapError(f"{p}: the metadata entry is not valid JSON: {error}") from error
    if not isinstance(meta, dict) or meta.get("format") != FORMAT_NAME:
        raise MapError(f"{p} is not an hrpstop criteria map (format={_get(meta, 'format')!r})")
    if meta.get("format_version") != FORMAT_VERSION:
        raise MapError(
            f"{p} has map format version {meta.get('format_version')!r}; this hrpstop reads "
            f"version {FORMAT_VERSION}; rebuild it with `hrpstop map build`"
        )
    if missing:
        raise MapError(f"{p} lacks the array(s) {missing}")
    stored = meta.pop("content_hash", None)
    if stored != _digest(meta, arrays):
        raise MapError(f"{p} is corrupted: its content hash does not match its contents")
    try:
        cfg = config_from_dict(meta["config"])
    except (HrpstopError, KeyError, TypeError) as error:
        raise MapError(f"{p}: the recorded parameters are invalid: {error}") from error
    _check_shapes(p, cfg, arrays)
    kwargs = {
        n: np.asarray(a, dtype=bool if n in _BOOL_ARRAYS else float) for n, a in arrays.items()
    }
    for a in kwargs.values():
        a.setflags(write=False)
    cmap = CriteriaMap(config=cfg, info=dict(meta.get("info") or {}), **kwargs)
    check_compatible(cmap, controller=controller, walk=walk, config=config)
    return cmap


def _get(meta: Any, key: str) -> Any:
    return meta.get(key) if isinstance(meta, dict) else None


def _check_shapes(p: Path, cfg: MapConfig, arrays: dict[str, np.ndarray]) -> None:
    g = cfg.grid
    grid2 = (g.n_tc, g.n_ts1)
    want = {"tc": (g.n_tc,), "ts1_offset": (g.n_ts1,), "s1": (g.n_s1,)}
    want.update({n: grid2 for n in ("x_lo", "x_hi", "y_vmax_left", "y_vmax_right", "valid")})
    want.update({n: (g.n_tc,) for n in ("lo_2d", "hi_2d", "lo_const", "hi_const")})
    for name, shape in want.items():
        if arrays[name].shape != shape:
            raise MapError(
                f"{p}: array {name} has shape {arrays[name].shape}, the recorded grid needs {shape}"
            )


def _diff(prefix: str, have: Any, want: Any, skip: tuple[str, ...] = ()) -> list[str]:
    out = []
    for f in dataclasses.fields(want):
        if f.name in skip:
            continue
        a, b = getattr(have, f.name), getattr(want, f.name)
        if dataclasses.is_dataclass(a):
            out += _diff(f"{prefix}{f.name}.", a, b, skip)
        elif a != b:
            out.append(f"{prefix}{f.name} (map {a!r}, wanted {b!r})")
    return out


def check_compatible(
    cmap: CriteriaMap,
    controller: PreviewParams | None = None,
    walk: WalkParams | None = None,
    config: MapConfig | None = None,
) -> None:
    """Raise :class:`MapError` naming every field where ``cmap`` was built for other parameters."""
    diffs: list[str] = []
    if controller is not None:
        diffs += _diff("controller.", cmap.config.controller, controller)
    if walk is not None:
        diffs += _diff("walk.", cmap.config.walk, walk, skip=("n_steps",))
    if config is not None:
        diffs += _diff("", cmap.config, config, skip=("n_steps",))
    if diffs:
        unique = list(dict.fromkeys(diffs))
        raise MapError("the map was built for other parameters: " + "; ".join(unique))
