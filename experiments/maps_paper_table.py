"""Paper vs ours: the numbers of Sec. III-B and IV from our criteria maps.

Reproduces t_f (paper 0.28 s), min(T_s1) at t_c = 0.5 s (0.69 s), s1 at
(0.5 s, 0.69 s) (0.082 m) vs constant timing (0.12 m), and the min-step
reductions at t_c = 0.2 s and 0.4 s (0.122 m, 0.032 m), for our default setup
and for variants of what the paper leaves open: the CoM height z_c, the step
width, the stop ending and how many steps were walked before the command (the
steady periodic walk, or the paper's experiment: the 3rd step from standing).
Nothing here is tuned toward the paper's numbers.

    python experiments/maps_paper_table.py --out out/maps_paper_table [--quick]
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import math
import time
from pathlib import Path

PAPER = {
    "t_f": 0.28,
    "ts1_min_at_0.5": 0.69,
    "s1_at_0.5_0.69": 0.082,
    "s1_const_at_0.5": 0.12,
    "reduction_at_0.2": 0.122,
    "reduction_at_0.4": 0.032,
}
TOLERANCE = {  # what counts as "matches": a grid-scale tolerance, not a fit
    "t_f": 0.02,
    "ts1_min_at_0.5": 0.01,
    "s1_at_0.5_0.69": 0.005,
    "s1_const_at_0.5": 0.005,
    "reduction_at_0.2": 0.01,
    "reduction_at_0.4": 0.005,
}


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--out", default="out/maps_paper_table", help="output folder")
    p.add_argument("--quick", action="store_true", help="a few variants only (CI)")
    return p.parse_args(argv)


def metrics(sets, t_of_set) -> dict[str, float | None]:
    """The paper's numbers from a list of admissible sets, one per t_c (in t_c order)."""
    from hrpstop.maps.decision import choose

    def nan_none(v):
        return None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v)

    tcs = [t_of_set(a) for a in sets]
    at_max, at_min = [], []
    for adm in sets:
        rng = adm.ts1_range_y
        if rng is None:
            at_max.append(math.inf)
            at_min.append(math.inf)
            continue
        a = adm.shortest(adm.index_of(rng[1]))
        b = adm.shortest(adm.index_of(rng[0]))
        at_max.append(math.inf if math.isnan(a) else a)
        at_min.append(math.inf if math.isnan(b) else b)
    t_f = next((t for t, a, b in zip(tcs, at_max, at_min, strict=True) if b < a), None)
    neg = [t for t, a, b in zip(tcs, at_max, at_min, strict=True) if min(a, b) < 0]
    back_step_limit = max(neg) if neg else None

    def at(tc):
        return sets[min(range(len(tcs)), key=lambda i: abs(tcs[i] - tc))]

    out: dict[str, float | None] = {"t_f": t_f, "back_step_limit": back_step_limit}
    a5 = at(0.5)
    rng = a5.ts1_range_y
    out["ts1_min_at_0.5"] = None if rng is None else rng[0]
    # the paper reads Fig. 6 (x criterion) at T_s1 = 0.69 s whatever our y range says
    out["s1_at_0.5_0.69"] = _shortest_x(a5, a5.index_of(0.69))
    out["s1_at_0.5_ts1min"] = None if rng is None else nan_none(a5.shortest(a5.index_of(rng[0])))
    # constant timing: the x criterion alone, as the previous method used it
    j8 = a5.index_of(0.8)
    out["s1_const_at_0.5"] = _shortest_x(a5, j8)
    for tc in (0.2, 0.4):
        adm = at(tc)
        d = choose(adm, t_f)
        const = _shortest_x(adm, adm.index_of(0.8))
        red = None if (d.s1 is None or const is None) else const - d.s1
        out[f"choice_at_{tc}"] = None if d.s1 is None else d.s1
        out[f"choice_ts1_at_{tc}"] = d.ts1
        out[f"const_at_{tc}"] = const
        out[f"reduction_at_{tc}"] = red
    return out


def _shortest_x(adm, j):
    from hrpstop.maps.decision import shortest_on_grid

    lo, hi = float(adm.x_lo[j]), float(adm.x_hi[j])
    v = shortest_on_grid(max(lo, adm.s1_grid[0]), min(hi, adm.s1_grid[-1]), adm.s1_grid)
    return None if math.isnan(v) else v


def steady_variant(cfg):
    from hrpstop.maps.build import build_map

    cmap = build_map(cfg)
    sets = [cmap.admissible_set(float(tc)) for tc in cmap.tc]
    return metrics(sets, lambda a: a.tc), {"command_step": cmap.info["command_step"]}


def from_standing_variant(cfg, step_index=2):
    """The paper's experiment: the 3rd step of a walk from standing (online criteria)."""
    from hrpstop.maps.online import OnlineCriteria
    from hrpstop.pattern.gait import straight_walk
    from hrpstop.pattern.generator import PatternGenerator
    from hrpstop.pattern.preview import PreviewGains

    walk = dataclasses.replace(cfg.walk, n_steps=step_index + 4)
    plan = straight_walk(walk)
    gains = PreviewGains.from_params(cfg.controller)
    crit = OnlineCriteria(cfg)
    gen = PatternGenerator(gains, plan.zmp_reference())
    gen.run(round(plan.steps[step_index].liftoff_time / cfg.dt))
    sets = []
    for k in cfg.tc_ticks:
        while gen.tick < round(plan.steps[step_index].liftoff_time / cfg.dt) + k:
            gen.step()
        sets.append(crit.admissible_set(gen, plan, step_index, full=True))
    return metrics(sets, lambda a: a.tc), {"command_step": step_index}


def matches(ours: dict) -> dict[str, bool | None]:
    return {
        k: None if ours.get(k) is None else abs(ours[k] - v) <= TOLERANCE[k] + 1e-9
        for k, v in PAPER.items()
    }


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from hrpstop.maps.config import MapConfig
    from hrpstop.pattern.gait import WalkParams
    from hrpstop.pattern.preview import PreviewParams

    out = Path(args.out)
    if args.quick:
        zcs, widths, endings, befores = (0.814, 0.7), (0.19,), ("close",), ("steady", "3rd step")
    else:
        zcs = (0.7, 0.75, 0.8, 0.814)
        widths = (0.16, 0.19, 0.21)
        endings = ("close", "direct")
        befores = ("steady", "3rd step")
    rows = []
    for zc, width, ending, before in itertools.product(zcs, widths, endings, befores):
        cfg = MapConfig(
            controller=PreviewParams(com_height=zc),
            walk=WalkParams(step_width=width),
            ending=ending,
        )
        t0 = time.perf_counter()
        if before == "steady":
            ours, extra = steady_variant(cfg)
        else:
            ours, extra = from_standing_variant(cfg)
        m = matches(ours)
        rows.append(
            {
                "z_c": zc,
                "step_width": width,
                "ending": ending,
                "walked_before": before,
                **extra,
                "ours": ours,
                "matches": m,
                "n_match": sum(bool(v) for v in m.values()),
                "seconds": time.perf_counter() - t0,
            }
        )
        print(f"z_c={zc} width={width} {ending} {before}: {m} ({rows[-1]['seconds']:.1f} s)")
    result = {"paper": PAPER, "tolerance": TOLERANCE, "variants": rows}
    from hrpstop.atomic import atomic_write_text

    atomic_write_text(out / "maps_paper_table.json", json.dumps(result, indent=2))
    atomic_write_text(out / "maps_paper_table.md", to_markdown(result))
    print(f"wrote {out / 'maps_paper_table.md'}")
    return 0


def _fmt(v) -> str:
    return "—" if v is None else f"{v:.3f}"


def to_markdown(result: dict) -> str:
    keys = list(PAPER)
    head = "| z_c | width | ending | before | " + " | ".join(keys)
    head += " | back-step limit | matches |"
    lines = [
        "# Paper vs ours (criteria maps)",
        "",
        "Values in s and m; ✓ = within the tolerance of the paper's value "
        f"({', '.join(f'{k} ±{v}' for k, v in TOLERANCE.items())}).",
        "",
        "| | " + " | ".join(keys) + " |",
        "|---|" + "---|" * len(keys),
        "| paper | " + " | ".join(_fmt(PAPER[k]) for k in keys) + " |",
        "",
        head,
        "|---|---|---|---|" + "---|" * (len(keys) + 2),
    ]
    for r in result["variants"]:
        cells = [
            _fmt(r["ours"][k]) + (" ✓" if r["matches"][k] else "") for k in keys
        ]
        lines.append(
            f"| {r['z_c']} | {r['step_width']} | {r['ending']} | {r['walked_before']} | "
            + " | ".join(cells)
            + f" | {_fmt(r['ours']['back_step_limit'])} | {r['n_match']}/{len(keys)} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    raise SystemExit(main())
