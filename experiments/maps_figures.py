"""Figs. 4 and 6-10: the criteria maps and the minimum modified step length.

Builds the map of the paper's setup (step 0.2 m, single support 0.8 s, double
support 0.1 s, V_L = 0.05 m in x and y, 0.10 m for the 2-D map of Fig. 4; the
full 501 x 321 x 161 grid) and draws Fig. 4 (2-D map of the previous method),
Fig. 6 (backward/forward boundary surfaces in x), Fig. 7 (y criterion and the
T_s1 range), Fig. 8 (minimum step vs command time, t_f) and Figs. 9, 10 (slices
at t_c = 0.2 s and 0.4 s). The numbers the paper reads off these figures are
compared with ours.

    python experiments/maps_figures.py --out out/experiments [--quick]

``--quick`` uses a coarser grid (t_c every 20 ms, T_s1 every 10 ms, s1 every 2 mm).
"""

from __future__ import annotations

import argparse
import time

NAME = "maps_figures"
SCRIPT = "maps_figures.py"

T_F_NOTE = (
    "unstated in the paper: z_c, the preview weights Q/R, the stop ending, and whether "
    "V_max includes the closing step; t_f moves with them (variants: paper_numbers)"
)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    from hrpstop.reproduction.results import experiment_parser

    return experiment_parser(__doc__, "coarser grid (CI)").parse_args(argv)


def fig9_threshold(cmap, tc: float) -> tuple[float | None, float | None]:
    """(shortest admissible s1 over every y-admissible T_s1, the first T_s1 reaching it).

    Fig. 9's reading: "the minimum step solution is defined at T_s1 larger than about 1.1 s".
    """
    import numpy as np

    from hrpstop.maps.decision import shortest_on_grid

    i = cmap.tc_index(tc)
    grid = cmap.ts1_grid(i)
    rows = np.flatnonzero(cmap.y_mask[i])
    short = np.array(
        [shortest_on_grid(cmap.x_lo[i, j], cmap.x_hi[i, j], cmap.s1) for j in rows]
    )
    if rows.size == 0 or np.all(np.isnan(short)):
        return None, None
    best = float(np.nanmin(short))
    first = rows[np.flatnonzero(short <= best + 1e-12)[0]]
    return best, float(grid[first])


def back_step_limit(cmap) -> float | None:
    """Last t_c [s] at which some y-admissible T_s1 admits a backward step (s1 < 0)."""
    import numpy as np

    best = cmap.min_step["s1_best"]
    neg = np.flatnonzero(np.nan_to_num(best, nan=np.inf) < 0)
    return None if neg.size == 0 else float(cmap.tc[neg[-1]])


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from hrpstop.maps import GridSpec, MapConfig, build_map, choose
    from hrpstop.reproduction.results import (
        Comparison,
        ExperimentResult,
        figures_dir,
        script_command,
        write_result,
    )
    from hrpstop.viz.map_plots import plot_all

    t0 = time.perf_counter()
    grid = GridSpec(tc_step=0.02, ts1_step=0.01, s1_step=0.002) if args.quick else GridSpec()
    cfg = MapConfig(grid=grid)
    cmap = build_map(cfg)
    paths = plot_all(cmap, figures_dir(args.out))
    t_f = cmap.t_f
    decisions = {tc: choose(cmap.admissible_set(tc), t_f) for tc in (0.2, 0.4)}
    best9, ts1_9 = fig9_threshold(cmap, 0.2)
    best10, _ = fig9_threshold(cmap, 0.4)
    d10 = decisions[0.4]
    s1_floor = float(cmap.s1[0])
    floor_note = (
        f"Our backward limit at t_c = 0.2 s falls with T_s1 until it meets the grid floor "
        f"s1 = {s1_floor} m (the lower end of the paper's grid too) later than in the paper; "
        + T_F_NOTE
        if best9 is not None and abs(best9 - s1_floor) < 1e-9
        else ""
    )
    comparisons = [
        Comparison("t_f", "limit time t_f (Fig. 8)", "s", 0.28, t_f, 0.02, T_F_NOTE),
        Comparison(
            "back_step_limit",
            "last t_c admitting a step backwards (s1 < 0), Fig. 8",
            "s",
            0.28,
            back_step_limit(cmap),
            0.02,
            "the paper: 'cannot change the step length to shorter than 0 after "
            "t_c = 0.28 s'. " + T_F_NOTE,
        ),
        Comparison(
            "fig9_ts1_of_min_step",
            "Fig. 9 (t_c = 0.2 s): smallest T_s1 reaching the minimum step",
            "s",
            1.1,
            ts1_9,
            0.05,
            "the paper: 'at T_s1 larger than about 1.1 s'. " + (floor_note or T_F_NOTE),
        ),
        Comparison(
            "fig9_min_step",
            "Fig. 9 (t_c = 0.2 s): shortest admissible s1",
            "m",
            "Fig. 9, plot only",
            best9,
            note="the grid floor" if floor_note else "",
        ),
        Comparison(
            "fig10_rule_min_ts1",
            "Fig. 10 (t_c = 0.4 s): the minimum step is at min(T_s1)",
            "",
            True,
            d10.rule == "min_ts1" and d10.s1 is not None and best10 is not None
            and abs(d10.s1 - best10) < 1e-9,
        ),
        Comparison(
            "fig10_min_step",
            "Fig. 10 (t_c = 0.4 s): chosen s1 at min(T_s1)",
            "m",
            "Fig. 10, plot only",
            d10.s1,
        ),
    ]
    ms = cmap.min_step
    i05 = cmap.tc_index(0.5)
    numbers = {
        "grid": {"n_tc": grid.n_tc, "n_ts1": grid.n_ts1, "n_s1": grid.n_s1, "cells": grid.n_cells},
        "build_s": cmap.info["build_s"],
        "command_step": cmap.info["command_step"],
        "t_f": t_f,
        "decision_at_0.2": decisions[0.2].to_dict(),
        "decision_at_0.4": decisions[0.4].to_dict(),
        "ts1_range_at_0.5": [ms["ts1_min"][i05], ms["ts1_max"][i05]],
        "min_step_curves": {
            "tc": cmap.tc[:: max(1, cmap.tc.size // 40)],
            **{k: v[:: max(1, cmap.tc.size // 40)] for k, v in ms.items()},
        },
        "config": cfg.to_dict(),
    }
    result = ExperimentResult(
        name=NAME,
        reproduces="Figs. 4, 6-10",
        title="criteria maps of the paper's setup and the minimum modified step length",
        command=script_command(SCRIPT, args.out, args.quick),
        quick=args.quick,
        figures=[f"figures/{p.name}" for p in paths],
        comparisons=comparisons,
        numbers=numbers,
        seconds=time.perf_counter() - t0,
    )
    print(f"wrote {write_result(result, args.out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
