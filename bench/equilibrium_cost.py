"""Steps per equilibrium of a scene's consolidation stages against its floor: the same
scene cut to one column of spheres (a lattice's columns are independent spring chains,
docs/method.md s.3, so one column meets the same criterion through the same stages with
nothing the other columns could add). Both run here, one after the other, on one rank.

    .venv/bin/python bench/equilibrium_cost.py [SCENE] [--set KEY=VALUE ...]   (default loose)

The last line is `column_floor_ratio=X`: the scene's stage steps over the column's.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import pandas as pd

from porewater.pipeline import run_scene
from porewater.scene import load_scene


def stage_steps(scene, out: Path) -> pd.DataFrame:
    run_scene(scene, out, force=True)
    stages = pd.read_csv(out / "stages.csv")
    return stages[["stage", "time_factor", "iterations", "dem_steps"]]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", nargs="?", default="loose")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args()
    scene = load_scene(args.scene, args.overrides)
    if scene.packing.kind != "lattice":
        print(f"{scene.name}: a column floor is defined for lattice scenes only", file=sys.stderr)
        return 2
    nz = scene.packing.lattice[2]
    column = load_scene(args.scene, [*args.overrides, f"packing.lattice=[1,1,{nz}]"])
    with tempfile.TemporaryDirectory(prefix="equilibrium_cost_") as tmp:
        full = stage_steps(scene, Path(tmp) / "scene")
        floor = stage_steps(column, Path(tmp) / "column")
    table = full.merge(floor[["stage", "iterations", "dem_steps"]], on="stage", suffixes=("", "_column"))
    table["steps_per_equilibrium"] = table.dem_steps / table.iterations
    table["column_steps_per_equilibrium"] = table.dem_steps_column / table.iterations_column
    print(table.to_string(index=False))
    print(f"stage steps {table.dem_steps.sum()} over {table.iterations.sum()} equilibria "
          f"({table.dem_steps.sum() / table.iterations.sum():.0f} each); one column "
          f"{table.dem_steps_column.sum()} over {table.iterations_column.sum()} "
          f"({table.dem_steps_column.sum() / table.iterations_column.sum():.0f} each)")
    print(f"column_floor_ratio={table.dem_steps.sum() / table.dem_steps_column.sum():.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
