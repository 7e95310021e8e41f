"""Two run directories of one scene, column by column: the largest relative difference of each
numeric column of stages.csv, layers.csv and steps.csv (wall times left out) and the DEM steps,
the check that a change of the code leaves a run's results as they were (docs/validation.md).

    .venv/bin/python bench/compare_runs.py BEFORE_DIR AFTER_DIR    # prints worst_relative_difference=X
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

TABLES = ("stages.csv", "layers.csv", "steps.csv")
UNTIMED = {"wall_s"}


def column_differences(before: pd.DataFrame, after: pd.DataFrame) -> dict[str, float]:
    """Max |a - b| / |a| per shared numeric column (NaN where both are NaN counts as equal); a text
    column that differs counts as inf."""
    out = {}
    for c in before.columns:
        if c not in after.columns or c in UNTIMED:
            continue
        a, b = before[c], after[c]
        if not (pd.api.types.is_numeric_dtype(a) and pd.api.types.is_numeric_dtype(b)):
            out[c] = 0.0 if (a.astype(str) == b.astype(str)).all() else float("inf")
            continue
        x, y = a.to_numpy(float), b.to_numpy(float)
        keep = ~(np.isnan(x) & np.isnan(y))
        d = np.abs(x - y)[keep] / np.maximum(np.abs(x[keep]), 1e-300)
        out[c] = float(d.max()) if d.size else 0.0
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before", type=Path)
    parser.add_argument("after", type=Path)
    args = parser.parse_args()
    worst = 0.0
    for name in TABLES:
        if not (args.before / name).exists():
            continue
        before, after = pd.read_csv(args.before / name), pd.read_csv(args.after / name)
        if len(before) != len(after):
            print(f"{name}: {len(before)} rows before, {len(after)} after")
            worst = float("inf")
            continue
        missing = [c for c in before.columns if c not in after.columns]
        if missing:
            print(f"{name}: columns gone: {', '.join(missing)}")
        for column, diff in column_differences(before, after).items():
            if diff > 0:
                print(f"{name:12s} {column:28s} {diff:.3g}")
            worst = max(worst, diff)
    steps = [json.loads((d / "summary.json").read_text())["dem_steps_total"] for d in (args.before, args.after)]
    print(f"dem_steps_total={steps[0]} -> {steps[1]}")
    print(f"worst_relative_difference={worst:.3g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
