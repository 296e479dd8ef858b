"""Figs. 12-13: the emergent stop at t_c = 0.2 s and 0.4 s, redone in MuJoCo on kairo.

kairo (our HRP-2-class humanoid) walks steps of 0.2 m at 0.8 s single / 0.1 s
double support; a stop command comes at t_c = 0.2 s (Fig. 12) and 0.4 s
(Fig. 13) of a step's single support, and the paper's method (``map3d``: the
3-D criteria map, Fig. 11 flow) picks the step. We plot what the simulator
measured: the swing sole's path, the CoM, and the ZMP from the ankle
force/torque sensors against the support polygon.

The paper's claims (Sec. III-D): both stops succeed without falling, and the
modification is larger when the command comes earlier.

    python experiments/fig12_13_stop_trials.py --out out/experiments [--quick]

``--quick`` interrupts step 2 of a 4-step walk instead of step 4 of 8.
"""

from __future__ import annotations

import argparse
import time

NAME = "fig12_13_stop_trials"
SCRIPT = "fig12_13_stop_trials.py"
CASES = ((12, 0.2), (13, 0.4))  # (figure, t_c [s])
METHOD = "map3d"


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    from hrpstop.reproduction.results import experiment_parser

    return experiment_parser(__doc__, "shorter walk (CI)", robot=True).parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from hrpstop.maps.config import GridSpec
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
    step, n_steps = (2, 4) if args.quick else (4, 8)
    s1_floor = GridSpec().s1_min  # [m] the lower end of the map grid
    trials, figures, comparisons = {}, [], []
    for fig_no, tc in CASES:
        trial = stop_trial_with_trace(tc, step, METHOD, args.robot, n_steps)
        trials[tc] = trial
        r = trial.result
        png = figures_dir(args.out) / f"fig{fig_no}_stop_tc{tc:.2f}.png"
        plot_stop_trials(
            [trial],
            [f"{METHOD}, t_c = {tc} s"],
            png,
            f"Fig. {fig_no} — stop from t_c = {tc} s in MuJoCo ({r['robot']}, step {step}): "
            f"s1 = {r['s1']:.3f} m, T_s1 = {r['ts1']:.3f} s",
        )
        figures.append(f"figures/{png.name}")
        margin_mm = r["min_support_margin"] * 1000
        comparisons += [
            Comparison(
                f"fell_at_{tc}",
                f"Fig. {fig_no} (t_c = {tc} s): the robot falls",
                "",
                False,
                r["fell"],
                source="MuJoCo",
            ),
            Comparison(
                f"s1_at_{tc}",
                f"Fig. {fig_no}: chosen step s1, T_s1 = {r['ts1']:.3f} s ({r['rule']})",
                "m",
                "Fig. 9/10 slices; no value in the text",
                r["s1"],
                source="MuJoCo",
                note=(
                    f"the grid floor s1 = {s1_floor} m (see Fig. 9); "
                    if r["s1"] is not None and abs(r["s1"] - s1_floor) < 1e-9
                    else ""
                )
                + f"map built for {r['robot']}'s controller (z_c {trial.com_height:.3f} m)",
            ),
            Comparison(
                f"min_margin_at_{tc}",
                f"Fig. {fig_no}: least measured-ZMP margin inside the support polygon",
                "mm",
                None,
                margin_mm,
                source="MuJoCo",
                note=(
                    "negative: the measured ZMP touched the sole edge (by "
                    f"{-margin_mm:.1f} mm) without a fall; the criteria bound the cart-table "
                    "ZMP error (V_L = 50 mm), not the measured ZMP"
                    if margin_mm < 0
                    else "the measured ZMP stayed inside the support polygon"
                ),
            ),
        ]
    early, late = trials[0.2].result, trials[0.4].result
    comparisons.append(
        Comparison(
            "earlier_command_shorter_step",
            "an earlier command modifies the step more (s1 at 0.2 s < s1 at 0.4 s)",
            "",
            True,
            None if early["s1"] is None or late["s1"] is None else early["s1"] < late["s1"],
            source="MuJoCo",
        )
    )
    keys = (
        "s1", "ts1", "rule", "fell", "fall_reason", "min_support_margin", "max_zmp_error",
        "com_travel_after_command", "time_to_rest", "steps_after_command", "landing_soon",
        "command_time", "decision",
    )
    result = ExperimentResult(
        name=NAME,
        reproduces="Figs. 12-13",
        title=f"stops at t_c = 0.2 s and 0.4 s in MuJoCo ({early['robot']}, method {METHOD})",
        command=script_command(SCRIPT, args.out, args.quick),
        quick=args.quick,
        figures=figures,
        comparisons=comparisons,
        numbers={
            "robot": early["robot"],
            "com_height": trials[0.2].com_height,
            "step": step,
            "n_steps": n_steps,
            "trials": {str(tc): {k: t.result.get(k) for k in keys} for tc, t in trials.items()},
        },
        seconds=time.perf_counter() - t0,
    )
    print(f"wrote {write_result(result, args.out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
