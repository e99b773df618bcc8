"""The paper's Tables 2 and 3 (hover autonomy) regenerated for the shipped designs.

Table 2: X4, H6, O8 with 4045_2_BN, 4045_3_BN, 5030_2, 5040_2 on every rotor. Table 3: Y6, X8
with coaxial pairs (upper/puller, lower/pusher) 4045_2_BN/4045_2_BN, 5030_2/5030_2, 5030_2/5040_2,
5040_2/5040_2 and the lower rotor in the upper one's wake (coax model, default momentum theory).
Each cell is mjrotor's analytic hover autonomy (``mjrotor.performance.design``) beside the paper's number and
their ratio. Then the paper's conclusions are checked (single beats coaxial for every pair; 5-inch
beats 4-inch) and a bar chart is written.

Nothing here is fitted to the paper: the airframes, batteries and propeller data are the shipped
ones (``airframes/*.yaml``, ``assets/propellers.yaml``); the paper's masses, batteries and its own
propeller measurements are not published.

    python scripts/paper_tables.py [--out runs/paper_tables] [--coax momentum] [--json]
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mjrotor.model.airframe import load_airframe  # noqa: E402
from mjrotor.performance.design import analyze, with_coax, with_propeller  # noqa: E402
from mjrotor.propulsion.coax import COAX_MODELS  # noqa: E402
from mjrotor.util.atomic import atomic_path, atomic_write_text  # noqa: E402
from mjrotor.util.errors import MjrotorError  # noqa: E402
from mjrotor.util.jsonable import jsonable  # noqa: E402

SINGLE_FRAMES = ("x4", "h6", "o8")
COAX_FRAMES = ("y6", "x8")
SAME_MOTOR_COUNT = {"y6": "h6", "x8": "o8"}
SINGLE_PROPS = ("4045_2_BN", "4045_3_BN", "5030_2", "5040_2")
COAX_PAIRS = (("4045_2_BN", "4045_2_BN"), ("5030_2", "5030_2"), ("5030_2", "5040_2"), ("5040_2", "5040_2"))
# the paper's Tables 2 and 3, hover autonomy in minutes (None: not given)
PAPER_T2 = {
    "4045_2_BN": {"x4": 11.0, "h6": 10.5, "o8": 10.8},
    "4045_3_BN": {"x4": 10.6, "h6": 10.5, "o8": 11.3},
    "5030_2": {"x4": 16.2, "h6": 15.0, "o8": 14.6},
    "5040_2": {"x4": 15.5, "h6": 15.7, "o8": 15.5},
}
PAPER_T3 = {
    ("4045_2_BN", "4045_2_BN"): {"y6": 6.7, "x8": 6.0},
    ("5030_2", "5030_2"): {"y6": None, "x8": 7.4},
    ("5030_2", "5040_2"): {"y6": 9.0, "x8": 7.9},
    ("5040_2", "5040_2"): {"y6": 9.0, "x8": 8.1},
}


@functools.cache
def base(frame: str):
    """The shipped airframe (read once: YAML parsing is the slow part)."""
    return load_airframe(frame)


def is_five_inch(prop: str) -> bool:
    return prop.startswith("5")


def single_table() -> dict[str, dict[str, float]]:
    return {
        p: {f: analyze(with_propeller(base(f), p)).autonomy_min for f in SINGLE_FRAMES} for p in SINGLE_PROPS
    }


def coax_table(model: str) -> dict[tuple[str, str], dict[str, float]]:
    out = {}
    for top, low in COAX_PAIRS:
        out[(top, low)] = {
            f: analyze(with_coax(with_propeller(base(f), top, low), model)).autonomy_min for f in COAX_FRAMES
        }
    return out


def _cell(ours: float, paper: float | None) -> str:
    if paper is None:
        return f"{ours:6.2f} (  - )      "
    return f"{ours:6.2f} ({paper:4.1f}) {ours / paper:5.2f}"


def format_tables(t2: dict, t3: dict, model: str) -> str:
    lines = ["Table 2. Hover autonomy (min), single FMRC: mjrotor (paper) ratio mjrotor/paper"]
    lines.append(f"{'propeller':<12}" + "".join(f"{f.upper():<21}" for f in SINGLE_FRAMES))
    for p in SINGLE_PROPS:
        lines.append(f"{p:<12}" + "".join(f"{_cell(t2[p][f], PAPER_T2[p][f]):<21}" for f in SINGLE_FRAMES))
    lines.append("")
    lines.append(f"Table 3. Hover autonomy (min), coaxial FMRC (wake model: {model}): mjrotor (paper) ratio")
    lines.append(f"{'puller/pusher':<22}" + "".join(f"{f.upper():<21}" for f in COAX_FRAMES))
    for pair in COAX_PAIRS:
        cells = "".join(f"{_cell(t3[pair][f], PAPER_T3[pair][f]):<21}" for f in COAX_FRAMES)
        lines.append(f"{'/'.join(pair):<22}" + cells)
    return "\n".join(lines)


def check_conclusions(t2: dict, t3: dict) -> tuple[list[str], bool]:
    """The paper's conclusions, checked on mjrotor's numbers: (report lines, all hold)."""
    lines, ok = [], True
    # 1. single beats coaxial: every coax entry below the flat frame with the same motor count,
    #    with each of the pair's propellers on every rotor
    worst = 0.0
    for pair in COAX_PAIRS:
        for f in COAX_FRAMES:
            flat = SAME_MOTOR_COUNT[f]
            singles = [t2[p][flat] for p in set(pair) if p in t2]
            if not singles:
                continue
            ratio = t3[pair][f] / min(singles)
            worst = max(worst, ratio)
            if ratio >= 1.0:
                ok = False
                lines.append(
                    f"  FAILS: {f.upper()} {'/'.join(pair)} {t3[pair][f]:.2f} min >= {flat.upper()} {min(singles):.2f}"
                )
    lines.insert(
        0,
        f"single beats coaxial for every pair: {'yes' if worst < 1.0 else 'NO'} (coax / flat with the same motor count "
        f"and propeller: at most {worst:.2f}; the paper's tables imply 0.51-0.64)",
    )
    lines.append("  the same at the flat frame's mass and battery (the wake penalty alone): " + same_mass_ratios())
    # 2. 5-inch beats 4-inch, per frame
    five_four = []
    for f in SINGLE_FRAMES:
        five = min(t2[p][f] for p in SINGLE_PROPS if is_five_inch(p))
        four = max(t2[p][f] for p in SINGLE_PROPS if not is_five_inch(p))
        five_four.append((f, five / four))
    for f in COAX_FRAMES:
        five = min(t3[pr][f] for pr in COAX_PAIRS if is_five_inch(pr[0]))
        four = max(t3[pr][f] for pr in COAX_PAIRS if not is_five_inch(pr[0]))
        five_four.append((f, five / four))
    holds = all(r > 1.0 for _, r in five_four)
    ok = ok and holds
    text = ", ".join(f"{f.upper()} {r:.2f}" for f, r in five_four)
    lines.append(f"5-inch beats 4-inch on every frame: {'yes' if holds else 'NO'} (worst 5-inch / best 4-inch: {text})")
    return lines, ok


def same_mass_ratios(model: str = "momentum") -> str:
    """Coax / flat autonomy with the coax frame given the flat frame's mass and battery."""
    import copy

    from mjrotor.model.airframe import parse_airframe

    parts = []
    for f, flat_name in SAME_MOTOR_COUNT.items():
        flat = base(flat_name)
        ratios = []
        for prop in ("4045_2_BN", "5030_2", "5040_2"):
            spec = copy.deepcopy(with_coax(with_propeller(base(f), prop), model).spec)
            spec["mass"], spec["battery"] = flat.spec["mass"], flat.spec["battery"]
            coax = analyze(parse_airframe(spec, source=f"{f} at {flat_name}'s mass")).autonomy_min
            ratios.append(coax / analyze(with_propeller(flat, prop)).autonomy_min)
        parts.append(f"{f.upper()}/{flat_name.upper()} {min(ratios):.2f}-{max(ratios):.2f}")
    return ", ".join(parts) + " (4045_2_BN, 5030_2, 5040_2)"


def differences(t2: dict, t3: dict) -> list[str]:
    ratios2 = [t2[p][f] / PAPER_T2[p][f] for p in SINGLE_PROPS for f in SINGLE_FRAMES]
    ratios3 = [t3[pr][f] / PAPER_T3[pr][f] for pr in COAX_PAIRS for f in COAX_FRAMES if PAPER_T3[pr][f]]

    def stats(r: list[float]) -> str:
        gm = math.exp(sum(math.log(x) for x in r) / len(r))
        return f"ratio mjrotor/paper {min(r):.2f}-{max(r):.2f}, geometric mean {gm:.2f} ({len(r)} cells)"

    four = [t2[p][f] / PAPER_T2[p][f] for p in SINGLE_PROPS for f in SINGLE_FRAMES if not is_five_inch(p)]
    five = [t2[p][f] / PAPER_T2[p][f] for p in SINGLE_PROPS for f in SINGLE_FRAMES if is_five_inch(p)]
    return [
        f"Table 2: {stats(ratios2)}; 4-inch {stats(four)}; 5-inch {stats(five)}",
        f"Table 3: {stats(ratios3)}",
    ]


def sensitivity(models: list[str]) -> list[str]:
    lines = ["Table 3 under each coax wake model (min, Y6 / X8):"]
    for m in models:
        t = coax_table(m)
        cells = "  ".join(f"{'/'.join(pr)} {t[pr]['y6']:.2f}/{t[pr]['x8']:.2f}" for pr in COAX_PAIRS)
        lines.append(f"  {m:<20} {cells}")
    return lines


def bar_chart(t2: dict, t3: dict, path: Path, model: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(1, 2, figsize=(13, 5), dpi=110, gridspec_kw={"width_ratios": [3, 2]})
    for ax, title, rows, frames, paper in (
        (axes[0], "Table 2: single FMRC", SINGLE_PROPS, SINGLE_FRAMES, PAPER_T2),
        (axes[1], f"Table 3: coaxial FMRC (wake: {model})", COAX_PAIRS, COAX_FRAMES, PAPER_T3),
    ):
        table = t2 if rows is SINGLE_PROPS else t3
        x = np.arange(len(frames))
        width = 0.8 / len(rows)
        for k, row in enumerate(rows):
            label = row if isinstance(row, str) else "/".join(row)
            ours = [table[row][f] for f in frames]
            theirs = [paper[row][f] if paper[row][f] is not None else np.nan for f in frames]
            pos = x - 0.4 + (k + 0.5) * width
            bars = ax.bar(pos, ours, width * 0.95, label=f"{label} mjrotor")
            ax.scatter(pos, theirs, marker="_", s=300, color="black", zorder=3, label="paper" if k == 0 else None)
            ax.bar_label(bars, fmt="%.1f", fontsize=6)
            del bars
        ax.set_xticks(x, [f.upper() for f in frames])
        ax.set_ylabel("hover autonomy (min)")
        ax.set_title(title)
        ax.grid(axis="y", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Hover autonomy: mjrotor (bars) against Kotarski et al. Tables 2-3 (black marks)")
    fig.tight_layout()
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png")
    finally:
        plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="runs/paper_tables", help="folder for the PNG and JSON (default %(default)s)")
    parser.add_argument("--coax", default="momentum", choices=sorted(COAX_MODELS), help="wake model of Table 3")
    parser.add_argument("--json", action="store_true", help="also write paper_tables.json")
    parser.add_argument("--no-plot", action="store_true", help="skip the bar chart")
    args = parser.parse_args(argv)
    try:
        t2, t3 = single_table(), coax_table(args.coax)
    except MjrotorError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(format_tables(t2, t3, args.coax))
    print()
    lines, ok = check_conclusions(t2, t3)
    print("\n".join(lines))
    print("\n".join(differences(t2, t3)))
    print("\n".join(sensitivity([m for m in COAX_MODELS if m != args.coax])))
    out = Path(args.out)
    if not args.no_plot:
        try:
            bar_chart(t2, t3, out / "paper_tables.png", args.coax)
        except ImportError:
            print("error: the bar chart needs matplotlib: pip install 'mjrotor[plot]' (or --no-plot)", file=sys.stderr)
            return 2
        print(f"wrote {out / 'paper_tables.png'}")
    if args.json:
        data = {
            "coax_model": args.coax,
            "table2": {p: {f: {"mjrotor": t2[p][f], "paper": PAPER_T2[p][f]} for f in SINGLE_FRAMES} for p in t2},
            "table3": {
                "/".join(pr): {f: {"mjrotor": t3[pr][f], "paper": PAPER_T3[pr][f]} for f in COAX_FRAMES} for pr in t3
            },
            "conclusions_hold": ok,
        }
        atomic_write_text(out / "paper_tables.json", json.dumps(jsonable(data), indent=2, allow_nan=False) + "\n")
        print(f"wrote {out / 'paper_tables.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
