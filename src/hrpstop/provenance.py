"""Which code produced a result: the package's source digest and, in a git checkout, its commit.

A study's key (Monte Carlo, map validation) holds the controller's configuration,
but a change of the code that adds no configuration field (a fixed bug, a new
default inside a module) changes the results without changing the key. The
**source digest** closes that hole: the SHA-256 of every file of the installed
``hrpstop`` package (its Python modules and package data, by relative path), so
that two runs with the same digest ran the same code, wherever it was installed.
It is part of those keys: a folder cannot be resumed by other code. Sweeps, walks
and stops carry it in their summaries, and the reproduction report says whether
the data it reads came from the code that writes the report.

The **commit** is only a pointer for a reader (``git show``): the checkout's HEAD,
with ``+dirty`` when the package's files differ from it; None when the package was
not imported from a git checkout (an installed wheel).
"""

from __future__ import annotations

import functools
import hashlib
import subprocess
from pathlib import Path
from typing import Any

__all__ = ["provenance", "source_commit", "source_digest", "source_note"]

_PACKAGE = Path(__file__).resolve().parent


def _source_files(root: Path) -> list[Path]:
    """Every file of the package under ``root``, without bytecode caches, sorted by path."""
    return sorted(
        p
        for p in root.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts and p.suffix not in (".pyc", ".pyo")
    )


def digest_of(root: Path) -> str:
    """16 hex digits of the SHA-256 over the relative paths and bytes of ``root``'s files."""
    h = hashlib.sha256()
    for path in _source_files(root):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


def source_digest() -> str:
    """The digest of the ``hrpstop`` package's files when this process imported this module.

    Taken at import, not at the end of a run: a checkout edited while a long run goes on
    must not lend the run its new digest.
    """
    return _DIGEST


_DIGEST = digest_of(_PACKAGE)


def _git(*args: str) -> str | None:
    try:
        proc = subprocess.run(
            ["git", "-C", str(_PACKAGE), *args],
            capture_output=True, text=True, timeout=10, check=False,
        )  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return proc.stdout.strip() if proc.returncode == 0 else None


@functools.lru_cache(maxsize=1)
def source_commit() -> str | None:
    """The git commit the package was imported from (``+dirty`` if changed), else None.

    None unless the package's own ``__init__.py`` is tracked by the checkout that
    holds it: a wheel installed into a virtual environment inside a checkout is not
    that checkout's code.
    """
    if _git("ls-files", "--error-unmatch", "__init__.py") is None:
        return None
    head = _git("rev-parse", "--short=12", "HEAD")
    if head is None:
        return None
    changed = _git("status", "--porcelain", "--untracked-files=normal", "--", ".")
    return head + ("+dirty" if changed else "")


def provenance() -> dict[str, Any]:
    """``{"hrpstop": version, "source": digest, "commit": commit or None}``."""
    from hrpstop import __version__

    return {"hrpstop": __version__, "source": source_digest(), "commit": source_commit()}


def source_note(recorded: dict[str, Any] | None, what: str = "these data") -> str:
    """One sentence for a report: did ``recorded`` (a :func:`provenance`) come from this code?"""
    if not recorded or not recorded.get("source"):
        return (
            f"the source digest of {what} is not recorded (run before it was kept), so "
            "whether they came from this code is not known"
        )
    commit = recorded.get("commit")
    at = f" (commit {commit})" if commit else ""
    if recorded["source"] == source_digest():
        return f"{what} came from this code: source {recorded['source']}{at}"
    return (
        f"**{what} came from other code than this report's**: source {recorded['source']}"
        f"{at}, this code {source_digest()}; rerun the command above to measure this one"
    )
