"""Sec. IV (Fig. 14): the stop at t_c = 0.5 s of the 3rd step, proposed vs previous method.

The paper's experiment on HRP-2: steps of 0.2 m, 0.8 s / 0.1 s, stop command at
t_c = 0.5 s, the 3rd step is changed. As t_c is later than t_f (0.28 s), T_s1 =
min(T_s1) = 0.69 s (Fig. 8) and s1 = 0.082 m (Fig. 6); with the landing time
unchanged s1 = 0.12 m, which the paper calls the previous method's. That 0.12 m
is the landing time kept at the 3-D map's V_L (0.05 m): ``constant-timing``.
The previous method proper, Fig. 4's 2-D map at its V_L of 0.10 m (``map2d``),
admits a shorter step there. We redo the three in MuJoCo on kairo: ``map3d``
(this paper), ``constant-timing`` and ``map2d``, each on a map built for
kairo's own controller (its z_c and step width), and plot the stops together.

    python experiments/sec4_tc05.py --out out/experiments [--quick]

``--quick`` walks 4 steps instead of 8 (the 3rd step is interrupted either way).
"""

from __future__ import annotations

import argparse
import time

NAME = "sec4_tc05"
SCRIPT = "sec4_tc05.py"
TC = 0.5  # [s]
STEP = 2  # the 3rd step (0-based)
ROBOT_NOTE = (
    "kairo's map: its z_c = {zc:.3f} m and step width {width:.2f} m, the paper's are unstated "
    "(paper setup: paper_numbers)"
)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    from hrpstop.reproduction.results import experiment_parser

    return experiment_parser(__doc__, "shorter walk (CI)", robot=True).parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from hrpstop.reproduction.figures import plot_stop_trials
    from hrpstop.reproduction.results import (
        Comparison,
        ExperimentResult,
        figures_dir,
        script_command,
        write_result,
    )
    from hrpstop.reproduction.trials import stop_trial_with_trace

    t0 = time.perf_counter()
    n_steps = 4 if args.quick else 8
    new = stop_trial_with_trace(TC, STEP, "map3d", args.robot, n_steps)
    old = stop_trial_with_trace(TC, STEP, "constant-timing", args.robot, n_steps)
    prev = stop_trial_with_trace(TC, STEP, "map2d", args.robot, n_steps)
    a, b, c = new.result, old.result, prev.result
    width = abs(new.plan.steps[STEP].target.y - new.plan.support_pose(STEP).y)
    note = ROBOT_NOTE.format(zc=new.com_height, width=width)
    png = figures_dir(args.out) / f"{NAME}.png"
    plot_stop_trials(
        [new, old, prev],
        [f"map3d: s1 {a['s1']:.3f} m, T_s1 {a['ts1']:.3f} s",
         f"constant-timing: s1 {b['s1']:.3f} m, T_s1 {b['ts1']:.3f} s",
         f"map2d (Fig. 4, V_L {c['decision']['vl']:.2f} m): s1 {c['s1']:.3f} m, "
         f"T_s1 {c['ts1']:.3f} s"],
        png,
        f"Sec. IV — stop at t_c = {TC} s of the 3rd step in MuJoCo ({a['robot']}): "
        "proposed (map3d) vs constant timing and the previous method (map2d)",
    )
    shorter = None if a["s1"] is None or b["s1"] is None else a["s1"] < b["s1"]
    comparisons = [
        Comparison("t_f", "t_f of the map used", "s", 0.28, a["decision"].get("t_f"), 0.02,
                   note, "MuJoCo"),
        Comparison("rule", "t_c > t_f, so T_s1 = min(T_s1)", "", True, a["rule"] == "min_ts1",
                   source="MuJoCo"),
        Comparison("ts1", "T_s1 chosen (map3d)", "s", 0.69, a["ts1"], 0.01, note, "MuJoCo"),
        Comparison("s1", "s1 chosen (map3d)", "m", 0.082, a["s1"], 0.005, note, "MuJoCo"),
        Comparison("s1_const", "s1 with the landing time kept (constant-timing, map3d's V_L)",
                   "m", 0.12, b["s1"], 0.005, note, "MuJoCo"),
        Comparison("shorter", "the proposed method stops shorter than constant timing", "",
                   True, shorter, source="MuJoCo"),
        Comparison("s1_map2d", "s1 with the previous method (map2d: Fig. 4, V_L "
                   f"{c['decision']['vl']:.2f} m)", "m", None, c["s1"], source="MuJoCo"),
        Comparison("fell_map3d", "falls (map3d)", "", False, a["fell"], source="MuJoCo"),
        Comparison("fell_constant_timing", "falls (constant-timing)", "", False, b["fell"],
                   source="MuJoCo"),
        Comparison("fell_map2d", "falls (map2d)", "", False, c["fell"], source="MuJoCo",
                   note="the paper shows the previous method's run (Fig. 14(a)) standing"),
        Comparison("margin_map3d", "least measured-ZMP margin (map3d)", "mm", None,
                   a["min_support_margin"] * 1000, source="MuJoCo"),
        Comparison("margin_constant_timing", "least measured-ZMP margin (constant-timing)",
                   "mm", None, b["min_support_margin"] * 1000, source="MuJoCo"),
        Comparison("margin_map2d", "least measured-ZMP margin (map2d)", "mm", None,
                   c["min_support_margin"] * 1000, source="MuJoCo"),
    ]
    keys = (
        "s1", "ts1", "rule", "fell", "fall_reason", "min_support_margin", "max_zmp_error",
        "com_travel_after_command", "time_to_rest", "landing_soon", "command_time", "decision",
    )
    result = ExperimentResult(
        name=NAME,
        reproduces="Sec. IV (Fig. 14)",
        title=f"t_c = {TC} s of the 3rd step in MuJoCo ({a['robot']}): map3d vs "
        "constant-timing and map2d",
        command=script_command(SCRIPT, args.out, args.quick),
        quick=args.quick,
        figures=[f"figures/{png.name}"],
        comparisons=comparisons,
        numbers={
            "robot": a["robot"],
            "com_height": new.com_height,
            "step_width": width,
            "n_steps": n_steps,
            "map3d": {k: a.get(k) for k in keys},
            "constant-timing": {k: b.get(k) for k in keys},
            "map2d": {k: c.get(k) for k in keys},
        },
        seconds=time.perf_counter() - t0,
    )
    print(f"wrote {write_result(result, args.out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
