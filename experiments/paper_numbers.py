"""The paper's numbers (Sec. III-B and IV) against ours, over what the paper leaves open.

Runs ``maps_paper_table.py`` (t_f, min(T_s1) at t_c = 0.5 s, s1 at (0.5, 0.69),
constant timing, the min-step reductions at t_c = 0.2 and 0.4 s; for variants of
z_c, step width, stop ending and steps walked before), then compares our
default setup with the paper number by number, names the variant closest to
the paper, and draws paper vs default vs closest variant.

    python experiments/paper_numbers.py --out out/experiments [--quick]

``--quick`` runs the table's quick variant set (2 CoM heights, 1 width, 1 ending).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import time
from pathlib import Path

NAME = "paper_numbers"
SCRIPT = "paper_numbers.py"
DEFAULT = {"z_c": 0.814, "step_width": 0.19, "ending": "close", "walked_before": "steady"}

QUANTITY = {
    "t_f": ("limit time t_f (Fig. 8)", "s"),
    "ts1_min_at_0.5": ("min(T_s1) at t_c = 0.5 s (Fig. 7, Sec. IV)", "s"),
    "s1_at_0.5_0.69": ("s1 at (t_c, T_s1) = (0.5, 0.69) s (Fig. 6, Sec. IV)", "m"),
    "s1_const_at_0.5": ("s1 at t_c = 0.5 s, constant timing (Sec. IV)", "m"),
    "reduction_at_0.2": ("min-step reduction vs constant timing, t_c = 0.2 s (Fig. 9)", "m"),
    "reduction_at_0.4": ("min-step reduction vs constant timing, t_c = 0.4 s (Fig. 10)", "m"),
}
OPEN_PARAMS = (
    "unstated in the paper: z_c, the preview weights Q/R, the stop ending, and whether "
    "V_max includes the closing step (see the variants below)"
)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    from hrpstop.reproduction.results import experiment_parser

    return experiment_parser(__doc__, "fewer variants (CI)").parse_args(argv)


def load_table_module():
    """``experiments/maps_paper_table.py`` as a module (it sits next to this script)."""
    path = Path(__file__).with_name("maps_paper_table.py")
    spec = importlib.util.spec_from_file_location("hrpstop_experiment_maps_paper_table", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def note_for(key: str, row: dict, s1_floor: float) -> str:
    """Why our default differs from the paper on ``key``, as far as it is known."""
    ours = row["ours"]
    if key == "reduction_at_0.2" and ours.get("choice_at_0.2") is not None:
        if abs(ours["choice_at_0.2"] - s1_floor) < 1e-9:
            return (
                f"our choice at t_c = 0.2 s is the grid floor s1 = {s1_floor} m, so the "
                "reduction measures where the grid ends as much as the criterion (constant "
                f"timing gives {ours['const_at_0.2']:.3f} m); " + OPEN_PARAMS
            )
    if key == "ts1_min_at_0.5":
        return "our y criterion is evaluated on the 5 ms T_s1 grid; " + OPEN_PARAMS
    return OPEN_PARAMS


def plot(path: Path, paper: dict, default: dict, best: dict, best_label: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from hrpstop.atomic import atomic_path

    groups = (("s", [k for k in QUANTITY if QUANTITY[k][1] == "s"]),
              ("m", [k for k in QUANTITY if QUANTITY[k][1] == "m"]))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [2, 4]})
    for ax, (unit, keys) in zip(axes, groups, strict=True):
        x = np.arange(len(keys))
        bars = (
            ("paper", paper, "0.3"),
            ("ours, default", default, "C0"),
            (f"ours, {best_label}", best, "C1"),
        )
        for off, (label, vals, color) in zip((-0.27, 0.0, 0.27), bars, strict=True):
            y = [np.nan if vals.get(k) is None else vals[k] for k in keys]
            ax.bar(x + off, y, width=0.26, color=color, label=label)
        ax.set_xticks(x, [k.replace("_at_", "\n@ ") for k in keys], fontsize=8)
        ax.set_ylabel(f"[{unit}]")
        ax.grid(axis="y", alpha=0.3)
    axes[1].legend(fontsize=8)
    fig.suptitle("Paper vs ours: the numbers of Sec. III-B and IV (criteria maps)")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from hrpstop.maps.config import GridSpec
    from hrpstop.reproduction.results import (
        Comparison,
        ExperimentResult,
        data_dir,
        figures_dir,
        script_command,
        write_result,
    )

    t0 = time.perf_counter()
    table = load_table_module()
    table_dir = data_dir(args.out)
    table.main(["--out", str(table_dir)] + (["--quick"] if args.quick else []))
    data = json.loads((table_dir / "maps_paper_table.json").read_text())
    rows = data["variants"]
    default = next(r for r in rows if all(r[k] == v for k, v in DEFAULT.items()))
    best = max(rows, key=lambda r: r["n_match"])  # the first of the best on a tie
    label = (
        f"z_c {best['z_c']}, width {best['step_width']}, {best['ending']}, "
        f"{best['walked_before']}"
    )
    s1_floor = GridSpec().s1_min
    comparisons = [
        Comparison(
            key,
            QUANTITY[key][0],
            QUANTITY[key][1],
            data["paper"][key],
            default["ours"][key],
            data["tolerance"][key],
            "" if default["matches"][key] else note_for(key, default, s1_floor),
        )
        for key in QUANTITY
    ]
    comparisons.append(
        Comparison(
            "best_variant_matches",
            f"numbers matched by the closest variant ({label})",
            "",
            None,
            f"{best['n_match']}/{len(QUANTITY)}",
            note=f"the default setup matches {default['n_match']}/{len(QUANTITY)}; "
            "no variant is tuned, they span what the paper leaves open",
        )
    )
    png = figures_dir(args.out) / f"{NAME}.png"
    plot(png, data["paper"], default["ours"], best["ours"], label)
    result = ExperimentResult(
        name=NAME,
        reproduces="Sec. III-B, IV (numbers)",
        title="t_f, T_s1, s1 and the min-step reductions: paper vs our default and variants",
        command=script_command(SCRIPT, args.out, args.quick),
        quick=args.quick,
        figures=[f"figures/{png.name}"],
        comparisons=comparisons,
        numbers={
            "default": default,
            "closest_variant": best,
            "variants": len(rows),
            "table_json": "data/maps_paper_table.json",
            "table_markdown": "data/maps_paper_table.md",
        },
        seconds=time.perf_counter() - t0,
    )
    print(f"wrote {write_result(result, args.out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
