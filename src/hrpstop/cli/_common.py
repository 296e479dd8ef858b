"""Helpers shared by the command modules."""

from __future__ import annotations

import json
import sys
from typing import Any

from hrpstop.jsonable import to_jsonable


def emit_json(obj: Any) -> None:
    """Print ``obj`` as indented JSON on standard output."""
    json.dump(to_jsonable(obj), sys.stdout, indent=2)
    sys.stdout.write("\n")
