"""The result of one experiment script: its numbers against the paper's, its figures.

Output layout under an experiment's ``--out DIR`` (shared by every script and the
runner, so that ``--out docs`` gives ``docs/figures/*.png``, ``docs/data/*.json``
and ``docs/report.md``)::

    DIR/figures/<figure>.png
    DIR/data/<experiment>.json

Every number in a result comes from running the code; the paper's values are
the ones printed in its text, and a note says how a value was read or why ours
differs, never a fitted correction.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from hrpstop.atomic import atomic_write_text
from hrpstop.errors import ConfigError

__all__ = [
    "STATUSES",
    "Comparison",
    "ExperimentResult",
    "data_dir",
    "experiment_parser",
    "figures_dir",
    "jsonable",
    "load_result",
    "script_command",
    "write_result",
]

STATUSES = ("done", "pending", "failed")

Value = float | int | bool | str | None


def experiment_parser(
    doc: str | None, quick_help: str, robot: bool = False, out_default: str = "out/experiments"
) -> argparse.ArgumentParser:
    """The argument skeleton of every experiment script: ``--out``, ``--quick``, ``--robot``."""
    p = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--out", default=out_default, help="output folder (figures/, data/)")
    p.add_argument("--quick", action="store_true", help=quick_help)
    if robot:
        p.add_argument("--robot", default="kairo", help="robot (default kairo)")
    return p


def figures_dir(out: str | os.PathLike[str]) -> Path:
    """``out/figures`` (created)."""
    path = Path(out) / "figures"
    path.mkdir(parents=True, exist_ok=True)
    return path


def data_dir(out: str | os.PathLike[str]) -> Path:
    """``out/data`` (created)."""
    path = Path(out) / "data"
    path.mkdir(parents=True, exist_ok=True)
    return path


def jsonable(value: Any) -> Any:
    """Plain JSON values: numpy scalars/arrays unwrapped, non-finite floats as None."""
    import numpy as np

    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


@dataclass(frozen=True)
class Comparison:
    """One quantity, the paper's value against ours.

    Attributes:
        key: Stable identifier (e.g. ``"t_f"``).
        quantity: What it is, in words.
        unit: ``"s"``, ``"m"``, ``"mm"`` or ``""``.
        paper: The paper's value (a number, a bool for a qualitative claim, a short
            text when the paper gives a figure only, or None if it says nothing).
        ours: Our measured value (None: not defined, e.g. no admissible stop).
        tolerance: |ours - paper| that counts as a match (numbers only), in ``unit``.
        note: How the paper's value was read, or why ours differs as far as known.
        source: Where ours comes from (``"map"``, ``"pattern generator"``, ``"MuJoCo"``).
    """

    key: str
    quantity: str
    unit: str
    paper: Value
    ours: Value
    tolerance: float | None = None
    note: str = ""
    source: str = "map"

    @property
    def match(self) -> bool | None:
        """True/False when the two are comparable, None when the paper gives no value."""
        p, o = self.paper, self.ours
        if p is None or isinstance(p, str):
            return None
        if o is None or isinstance(o, str):
            return False
        if isinstance(p, bool) or isinstance(o, bool):
            return bool(p) == bool(o)
        tol = 0.0 if self.tolerance is None else self.tolerance
        return abs(float(o) - float(p)) <= tol + 1e-9

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict, with ``match``."""
        out = asdict(self)
        out["match"] = self.match
        return jsonable(out)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Comparison:
        """Inverse of :meth:`to_dict` (``match`` is recomputed)."""
        data = {k: v for k, v in data.items() if k != "match"}
        return cls(**data)


@dataclass(frozen=True)
class ExperimentResult:
    """What one experiment script produced.

    Attributes:
        name: The experiment's name (its JSON is ``data/<name>.json``).
        reproduces: The paper's item (``"Fig. 3"``, ``"Sec. IV"``).
        title: One line on what was done.
        command: The exact command that produced it.
        quick: Whether it ran with ``--quick`` (a smaller, CI-sized run).
        figures: PNG paths relative to the output folder (``figures/x.png``).
        comparisons: The numbers against the paper's.
        numbers: Everything else it measured (JSON-ready).
        status: ``"done"``, ``"pending"`` (an input it needs is not available yet, see
            ``reason``) or ``"failed"``.
        reason: Why it is pending or failed.
        seconds: Wall time of the run [s].
    """

    name: str
    reproduces: str
    title: str
    command: str
    quick: bool
    figures: list[str] = field(default_factory=list)
    comparisons: list[Comparison] = field(default_factory=list)
    numbers: dict[str, Any] = field(default_factory=dict)
    status: str = "done"
    reason: str = ""
    seconds: float = 0.0

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ConfigError(f"status={self.status!r}; valid: {STATUSES}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        out["comparisons"] = [c.to_dict() for c in self.comparisons]
        return jsonable(out)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ExperimentResult:
        """Inverse of :meth:`to_dict`."""
        data = dict(data)
        data["comparisons"] = [Comparison.from_dict(c) for c in data.get("comparisons", [])]
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"unknown key(s) {unknown} in an experiment result; valid: {known}")
        return cls(**data)


def write_result(result: ExperimentResult, out: str | os.PathLike[str]) -> Path:
    """Write ``out/data/<name>.json`` atomically; return its path."""
    path = data_dir(out) / f"{result.name}.json"
    atomic_write_text(path, json.dumps(result.to_dict(), indent=2) + "\n")
    return path


def load_result(path: str | os.PathLike[str]) -> ExperimentResult:
    """Read a result JSON written by :func:`write_result`.

    Raises:
        ConfigError: If the file is missing or not a result.
    """
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except (OSError, json.JSONDecodeError) as error:
        raise ConfigError(f"cannot read the experiment result {p}: {error}") from error
    if not isinstance(data, dict):
        raise ConfigError(f"{p} is not an experiment result (a JSON object)")
    return ExperimentResult.from_dict(data)


def script_command(script: str, out: str | os.PathLike[str], quick: bool) -> str:
    """The command line that runs ``experiments/<script>`` as it was run."""
    return f"python experiments/{script} --out {out}" + (" --quick" if quick else "")
