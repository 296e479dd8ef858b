"""A resumable run's output folder: refuse other results, read the lines already there.

The Monte Carlo and the map validation both stream one JSON line per finished
item and resume from them; the folder's ``params.json`` holds the run's key.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from hrpstop.robustness.config import (
    _FOREIGN,
    PARAMS_FILE,
    TRIALS_FILE,
    MonteCarloConfig,
    OutputFolderError,
)

__all__ = ["check_folder", "load_trials"]


def _differences(old: dict[str, Any], new: dict[str, Any]) -> str:
    keys = sorted(set(old) | set(new))
    diffs = [f"{k}: {old.get(k)!r} -> {new.get(k)!r}" for k in keys if old.get(k) != new.get(k)]
    return "; ".join(diffs) or "(hash differs)"


def check_folder(
    out: Path,
    cfg: MonteCarloConfig | Any,
    what: str = "Monte Carlo",
    foreign: tuple[str, ...] = _FOREIGN,
) -> None:
    """Refuse a folder with results of other parameters (or results without ``params.json``).

    Args:
        out: The folder.
        cfg: The run's config (its ``key()`` and ``params()``).
        what: The run's kind, for the messages.
        foreign: Result files that, without ``params.json``, mean another run's folder.

    Raises:
        OutputFolderError: What differs, and what to do.
    """
    params = out / PARAMS_FILE
    if params.is_file():
        try:
            head = json.loads(params.read_text())
            old_key, old_params = head["key"], head["params"]
        except (ValueError, KeyError, TypeError) as error:
            raise OutputFolderError(
                f"{params} is not a {what} parameters file ({error}); use another --out"
            ) from None
        if old_key != cfg.key():
            raise OutputFolderError(
                f"{out} holds {what} results of other parameters "
                f"({_differences(old_params, cfg.params())}); use another --out, or rerun "
                "with the same parameters to resume"
            )
        return
    present = [name for name in foreign if (out / name).exists()]
    if present:
        raise OutputFolderError(
            f"{out} holds results ({', '.join(present)}) but no {PARAMS_FILE}: they are not "
            f"from this {what}; use another --out"
        )


def load_trials(
    out: str | os.PathLike[str],
    key: str | None = None,
    file: str = TRIALS_FILE,
    index: str = "trial",
) -> dict[int, dict]:
    """The finished lines in ``out/<file>`` by their ``index`` field (first copy of each).

    Unparsable lines (a line cut off mid-write) are skipped.

    Raises:
        OutputFolderError: A line of another run (``key`` differs).
    """
    path = Path(out) / file
    found: dict[int, dict] = {}
    if not path.is_file():
        return found
    for text in path.read_text().splitlines():
        try:
            line = json.loads(text)
            number = int(line[index])
        except (ValueError, KeyError, TypeError):
            continue
        if key is not None and line.get("key") != key:
            raise OutputFolderError(
                f"{path} has a line of another run (key {line.get('key')!r}, expected "
                f"{key!r}); use another --out"
            )
        found.setdefault(number, line)
    return found
