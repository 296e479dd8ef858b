"""Fig. 3: the pattern generator's stop by swapping the previewed ZMP reference (no physics).

The paper walks 4 steps of 0.2 m (single support 0.8 s, double support 0.1 s);
a stop command at t = 2.9 s shortens the 3rd step to 0.1 m. Because eq. (1)'s
input increment depends only on the current state and the previewed reference,
the swap is instantaneous and the ZMP error grows gradually from the command
(Fig. 3(b)). We run the same case with :func:`hrpstop.pattern.demo.run_stop_demo`.

    python experiments/fig03_pattern_swap.py --out out/experiments [--quick]
"""

from __future__ import annotations

import argparse
import time

NAME = "fig03_pattern_swap"
SCRIPT = "fig03_pattern_swap.py"


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    from hrpstop.reproduction.results import experiment_parser

    return experiment_parser(__doc__, "CI run (the same: it takes 1 s)").parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from hrpstop.pattern.demo import run_stop_demo
    from hrpstop.reproduction.results import (
        Comparison,
        ExperimentResult,
        figures_dir,
        script_command,
        write_result,
    )

    t0 = time.perf_counter()
    png = figures_dir(args.out) / f"{NAME}.png"
    summary = run_stop_demo(command_time=2.9, s1=0.1, plot_path=png)
    err = summary["max_zmp_error_x_after_command"]
    err0 = summary["max_zmp_error_x_after_command_unmodified"]
    peak_s = _time_to_peak_error(2.9, 0.1)
    slow_r = 1e-2  # a heavier input weight than ours, to test the explanation below
    peak_slow_s = _time_to_peak_error(2.9, 0.1, r=slow_r)
    comparisons = [
        Comparison(
            "swap_identical_before",
            "CoM identical to the unmodified walk before the command",
            "",
            True,
            summary["identical_before_command"],
            note="eq. (1): the past is untouched by the swap",
            source="pattern generator",
        ),
        Comparison(
            "command_tc",
            "phase of the command in the 3rd step's single support (t = 2.9 s)",
            "s",
            None,
            summary["tc"],
            note="the paper gives t = 2.9 s on the plan clock only",
            source="pattern generator",
        ),
        Comparison(
            "max_zmp_error_x",
            "max |ZMP - reference| in x after the command",
            "m",
            "Fig. 3(b), plot only",
            err,
            note=f"the unmodified walk's error is {err0:.4f} m; the swap raises it "
            f"{err / err0:.1f}-fold",
            source="pattern generator",
        ),
        Comparison(
            "time_to_peak_error",
            "time from the command to the largest ZMP error",
            "s",
            "Fig. 3(b): the error 'increases gradually'",
            peak_s,
            note="ours peaks within a few ticks of the swap and then decays; the paper "
            "describes a gradual rise. Its preview weights are not stated (ours: Q_e = 1, "
            f"R = 1e-6); with R = {slow_r:g} ours peaks {peak_slow_s:.3f} s after the "
            "command, so heavier input weighting is a likely cause.",
            source="pattern generator",
        ),
    ]
    result = ExperimentResult(
        name=NAME,
        reproduces="Fig. 3",
        title="stop by swapping the previewed ZMP reference: 3rd step 0.2 -> 0.1 m at t = 2.9 s",
        command=script_command(SCRIPT, args.out, args.quick),
        quick=args.quick,
        figures=[f"figures/{png.name}"],
        comparisons=comparisons,
        numbers=summary
        | {"time_to_peak_error": peak_s, "time_to_peak_error_r_1e-2": peak_slow_s},
        seconds=time.perf_counter() - t0,
    )
    print(f"wrote {write_result(result, args.out)}")
    return 0


def _time_to_peak_error(command_time: float, s1: float, r: float | None = None) -> float:
    """Seconds from the swap to the largest |ZMP - reference| in x (the demo's case)."""
    import numpy as np

    from hrpstop.pattern.gait import WalkParams, straight_walk
    from hrpstop.pattern.generator import PatternGenerator
    from hrpstop.pattern.preview import PreviewGains, PreviewParams

    gains = PreviewGains.from_params(None if r is None else PreviewParams(r=r))
    dt = gains.params.dt
    plan = straight_walk(WalkParams(n_steps=4))
    phase = plan.phase_at(command_time)
    stopped = plan.with_stop(phase.step_index, s1, plan.steps[phase.step_index].landing_time
                             - plan.steps[phase.step_index].liftoff_time)
    gen = PatternGenerator(gains, plan.zmp_reference())
    gen.run(round(command_time / dt))
    gen.replace_reference(stopped.zmp_reference())
    tail = gen.run(round(2.0 / dt))
    err = np.abs(tail["zmp"][:, 0] - tail["zmp_ref"][:, 0])
    return float((int(np.argmax(err)) + 1) * dt)


if __name__ == "__main__":
    raise SystemExit(main())
