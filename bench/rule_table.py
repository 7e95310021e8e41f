#!/usr/bin/env python
"""The grid field's face treatments side by side (docs/validation.md, issue 20's table): on each
sample, Terzaghi's exact p(z, t) prescribed at the grid's nodes (dissipation.mode = "terzaghi":
only the skeleton is tested), the settlement's RMS and largest error in % of s_f and the last
stage's U, for the nodes at the cells' centres, p = 0 at the drained wall, p = 0 at the top grains'
centres, and the band rule (water.model = "pressure" on layers). One DEM job at a time.

    .venv/bin/python bench/rule_table.py --out runs/rule_table [--only LABEL ...]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TALL_TIMES = [50, 120, 250, 450, 750, 1200, 1900, 3000, 4500, 6500, 9500, 14000, 20000, 30000, 45000]


def geometric(diameters: int) -> list[str]:
    """predictive_tall's deck cut to a height of `diameters` (the same base, the same T_v)."""
    n = round(2200 * diameters / 20)
    scale = (diameters / 20) ** 2
    times = [float(f"{t * scale:.4g}") for t in TALL_TIMES]
    # 0.44: within reach of the generator on all three heights (5 diameters: 0.429 at best)
    return ["predictive_tall", f"packing.n_particles={n}", "packing.porosity_target=0.44",
            f"dissipation.times_s={times}"], diameters


SAMPLES = {
    "geometric 5 d (550)": geometric(5),
    "geometric 10 d (1100)": geometric(10),
    "geometric 20 d (2200)": geometric(20),
    "dense (3879)": (["predictive_dense"], 5),
    "mini_dense seed 7 (300)": (["mini_dense", "packing.seed=7", "water.model=pressure",
                                 "dissipation.pore_pressure_measure=vertical"], 6),
    "loose 300 (compaction friction 0.10)": (["loose_300"], 6),
}
TREATMENTS = {
    "cell_centres": ["fluid.drained_boundary=cell_centres"],
    "wall": ["fluid.drained_boundary=wall"],
    "grain_centres": ["fluid.drained_boundary=grain_centres"],
}


def without_grid(scene: str, out: Path) -> str:
    """The deck without its fluid.grid_cells (the band rule's run): a copy in the run's folder."""
    from porewater.scene import resolve_path

    text = resolve_path(scene).read_text()
    out.mkdir(parents=True, exist_ok=True)
    copy = out.parent / f"{out.name}.toml"
    copy.write_text("\n".join(line for line in text.splitlines() if not line.startswith("grid_cells")) + "\n")
    return str(copy)


def run(out: Path, args: list[str]) -> dict | None:
    if (out / "summary.json").exists():
        return json.loads((out / "summary.json").read_text())
    cmd = [sys.executable, str(ROOT / "run.py"), args[0], "--out", str(out), "--force"]
    for s in args[1:]:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    if r.returncode:
        print(f"{out.name}: failed\n{r.stderr[-2000:]}", file=sys.stderr)
        return None
    return json.loads((out / "summary.json").read_text())


def last_u(out: Path) -> float:
    import pandas as pd

    return float(pd.read_csv(out / "stages.csv")["U_dem"].iloc[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=ROOT / "runs" / "rule_table")
    parser.add_argument("--only", nargs="*", default=None, help="sample labels (substrings)")
    args = parser.parse_args()
    rows = []
    for label, (scene, diameters) in SAMPLES.items():
        if args.only and not any(o in label for o in args.only):
            continue
        cells = max(3, diameters)
        base = scene + ["output.dump=false", "dissipation.mode=terzaghi"]
        for name, sets in TREATMENTS.items():
            out = args.out / f"{label.split(' (')[0].replace(' ', '_')}_{name}"
            summary = run(out, base + sets + [f"fluid.grid_cells=[1,1,{cells}]"])
            if summary:
                rows.append((label, f"grid [1,1,{cells}], {name}", summary["settlement_rms_error"],
                             summary["settlement_max_error"], last_u(out)))
        layers = 3 if diameters < 8 else max(3, diameters // 2)
        out = args.out / f"{label.split(' (')[0].replace(' ', '_')}_bands"
        summary = run(out, [without_grid(base[0], out)] + base[1:] + [f"dissipation.layers={layers}"])
        if summary:
            rows.append((label, f"band rule, {layers} layers", summary["settlement_rms_error"],
                         summary["settlement_max_error"], last_u(out)))
        for row in rows[-4:]:
            print(f"| {row[0]} | {row[1]} | {100 * row[2]:.2f} / {100 * row[3]:.2f} | {row[4]:.3f} |", flush=True)


if __name__ == "__main__":
    main()
