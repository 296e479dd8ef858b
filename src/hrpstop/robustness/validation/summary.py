"""What a validation found: map verdict against physical verdict, boundaries, and V_L per robot.

A cell is **safe** when its forced stop did not fail by the balance rule
(``failed`` false: no fall, no tilted or slipping loaded foot, no ZMP on the
support hull's edge for more than 0.05 s, at rest in time). A cell the swing
could not make (the stop controller's landing-soon rule kept the original step)
was not the forced stop: it is counted apart (``not_executed``) and judged by
neither side.
"""

from __future__ import annotations

import math
import re
from collections import defaultdict
from typing import Any

from hrpstop.robustness.wilson import Rate

__all__ = [
    "DEFAULT_VLS",
    "boundary_table",
    "confusion",
    "failure_profile",
    "summarize",
    "vl_table",
]

DEFAULT_VLS = tuple(round(0.005 * k, 3) for k in range(1, 21))  # [m] 0.005 .. 0.10


def _safe(line: dict[str, Any]) -> bool:
    return not line["failed"]


def confusion(lines: list[dict[str, Any]], verdict_key: str = "map_admissible") -> dict[str, Any]:
    """Counts of (map admissible?, physically safe?) over the executed cells, with rates.

    ``safe_if_admissible`` is P(safe | admissible) and ``failed_if_inadmissible`` is
    P(failed | inadmissible), each with its 95 % Wilson interval.
    """
    ran = [ln for ln in lines if ln["executed"]]
    n = {(a, s): 0 for a in (True, False) for s in (True, False)}
    for ln in ran:
        n[(bool(ln[verdict_key]), _safe(ln))] += 1
    return {
        "cells": len(lines),
        "executed": len(ran),
        "not_executed": len(lines) - len(ran),
        "matrix": {
            "admissible": {"safe": n[(True, True)], "failed": n[(True, False)]},
            "inadmissible": {"safe": n[(False, True)], "failed": n[(False, False)]},
        },
        "false_safe": n[(True, False)],
        "false_unsafe": n[(False, True)],
        "safe_if_admissible": Rate(n[(True, True)], n[(True, True)] + n[(True, False)]).to_dict(),
        "failed_if_inadmissible": Rate(
            n[(False, False)], n[(False, False)] + n[(False, True)]
        ).to_dict(),
    }


def _physical_edge(cells: list[dict[str, Any]], side: str) -> dict[str, Any]:
    """The physical boundary on one side of one (t_c, T_s1) from its tested step lengths.

    Walking from the cell deepest inside the map's interval outwards, the last
    safe s1 before the first failure. ``censored`` means no tested cell failed
    (the physical boundary lies beyond the last tested s1); ``None`` means the
    innermost tested cell failed already.
    """
    ran = sorted((c for c in cells if c["executed"]), key=lambda c: c["s1"], reverse=side == "lo")
    edge, censored = None, True
    for c in ran:
        if not _safe(c):
            censored = False
            break
        edge = c["s1"]
    return {"s1": edge, "censored": censored and edge is not None, "tested": len(ran)}


def boundary_table(lines: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (t_c, T_s1, side): the map's boundary, the physical one, and the disagreements."""
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for ln in lines:
        groups[(ln["tc"], ln["ts1"], ln["boundary"])].append(ln)
    rows = []
    for (tc, ts1, side), cells in sorted(groups.items()):
        ref = cells[0]
        phys = _physical_edge(cells, side)
        ran = [c for c in cells if c["executed"]]
        rows.append({
            "tc": tc, "ts1": ts1, "side": side, "map_s1": ref[side],
            "physical_s1": phys["s1"], "censored": phys["censored"], "tested": phys["tested"],
            "not_executed": len(cells) - len(ran),
            "false_safe": sum(1 for c in ran if c["map_admissible"] and not _safe(c)),
            "false_unsafe": sum(1 for c in ran if not c["map_admissible"] and _safe(c)),
        })  # fmt: skip
    return rows


def vl_table(lines: list[dict[str, Any]], verdicts: dict[float, list[bool]]) -> dict[str, Any]:
    """False-safe and false-unsafe counts of the tested cells at each V_L.

    Args:
        lines: The validation's cell lines.
        verdicts: Per V_L [m], the map's verdict on each line (built at that V_L).

    ``largest_vl`` is the largest V_L whose map admits no failed cell, with every
    smaller candidate admitting none either; ``bounded`` says whether a larger
    candidate did admit one (else the tested cells do not bound V_L from above).
    """
    rows, largest, bounded = [], None, False
    for vl in sorted(verdicts):
        tagged = [dict(ln, _v=v) for ln, v in zip(lines, verdicts[vl], strict=True)]
        c = confusion(tagged, verdict_key="_v")
        rows.append({"vl": vl, "false_safe": c["false_safe"], "false_unsafe": c["false_unsafe"],
                     "admissible": c["matrix"]["admissible"]["safe"]
                     + c["matrix"]["admissible"]["failed"]})  # fmt: skip
    for r in rows:
        if r["false_safe"] == 0 and not bounded:
            largest = r["vl"]
        elif r["false_safe"] > 0:
            bounded = True
            break
    return {"rows": rows, "largest_vl": largest, "bounded": bounded}


def _side_counts(lines: list[dict], table: list[dict], side: str) -> dict[str, int]:
    """False safe / unsafe at one boundary side, with its executed cells inside and outside."""
    ran = [ln for ln in lines if ln["executed"] and ln["boundary"] == side]
    return {
        "false_safe": sum(r["false_safe"] for r in table if r["side"] == side),
        "false_unsafe": sum(r["false_unsafe"] for r in table if r["side"] == side),
        "inside": sum(1 for ln in ran if ln["map_admissible"]),
        "outside": sum(1 for ln in ran if not ln["map_admissible"]),
    }


def failure_profile(lines: list[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    """Where the physics fails: executed cells by s1 (0.05 m bins) and by T_s1 - t_c (0.1 s).

    Counted whatever the map said about each cell.
    """

    def bins(key, width: float) -> list[dict[str, Any]]:
        got: dict[float, list[int]] = defaultdict(lambda: [0, 0])
        for ln in lines:
            if ln["executed"]:
                b = round(math.floor(key(ln) / width + 1e-9) * width, 6)
                got[b][0] += 1
                got[b][1] += int(ln["failed"])
        return [{"from": b, "to": round(b + width, 6), "cells": n, "failed": f}
                for b, (n, f) in sorted(got.items())]  # fmt: skip

    return {
        "by_s1": bins(lambda ln: ln["s1"], 0.05),
        "by_lead": bins(lambda ln: ln["ts1"] - ln["tc"], 0.1),
    }


def _reason_kind(text: str) -> str:
    """A failure reason without its numbers (``ZMP at the support edge for # s``)."""
    return "; ".join(sorted({re.sub(r"[-+]?\d+(\.\d+)?", "#", part.strip())
                             for part in text.split(";")}))  # fmt: skip


def summarize(
    lines: list[dict[str, Any]], verdicts: dict[float, list[bool]] | None = None
) -> dict[str, Any]:
    """The validation's summary: confusion, per-t_c counts, the worst t_c, boundaries, V_L."""
    out = confusion(lines)
    table = boundary_table(lines)
    per_tc: dict[float, dict[str, int]] = defaultdict(lambda: {"false_safe": 0, "false_unsafe": 0,
                                                              "cells": 0})  # fmt: skip
    for r in table:
        d = per_tc[r["tc"]]
        d["false_safe"] += r["false_safe"]
        d["false_unsafe"] += r["false_unsafe"]
        d["cells"] += r["tested"] + r["not_executed"]
    worst = max(per_tc, key=lambda t: (per_tc[t]["false_safe"] + per_tc[t]["false_unsafe"],
                                      per_tc[t]["false_safe"], -t), default=None)  # fmt: skip
    failed = [ln for ln in lines if ln["executed"] and not _safe(ln)]
    reasons: dict[str, int] = defaultdict(int)
    for ln in failed:
        reasons[_reason_kind(str(ln["failure_reason"]))] += 1
    margins = [ln["min_support_margin"] for ln in lines if ln["executed"]]
    margins = [m for m in margins if m is not None and math.isfinite(m)]
    by_side = {side: _side_counts(lines, table, side) for side in ("lo", "hi")}
    out.update(
        by_side=by_side,
        profile=failure_profile(lines),
        per_tc=[{"tc": t, **per_tc[t]} for t in sorted(per_tc)],
        worst_tc=worst,
        boundaries=table,
        failure_reasons=dict(sorted(reasons.items())),
        min_support_margin=min(margins) if margins else None,
    )
    if verdicts:
        out["vl"] = vl_table(lines, verdicts)
        for side in ("lo", "hi"):  # the same, with the cells of one boundary only
            keep = [k for k, ln in enumerate(lines) if ln["boundary"] == side]
            out["vl"][side] = vl_table(
                [lines[k] for k in keep], {v: [d[k] for k in keep] for v, d in verdicts.items()}
            )
    return out
