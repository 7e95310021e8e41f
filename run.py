#!/usr/bin/env python
"""Command line: python run.py [SCENE] [--out DIR] [--set KEY=VALUE ...] [--resume] [--force]
              python run.py sweep SCENE [--out DIR] [--grid KEY=V1,V2 ...]"""
from __future__ import annotations

import os

# one BLAS thread per process: MPI ranks fill the cores, and idle BLAS threads spin
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import sys
from pathlib import Path

from porewater.engine import EngineError
from porewater.pipeline import RunExistsError, run_scene
from porewater.scene import SceneError, load_scene


def sweep(argv) -> int:
    from porewater.sweep import parse_grid, run_sweep

    parser = argparse.ArgumentParser(prog="run.py sweep", description="error against run time over the "
                                     "accuracy knobs and the resolution of a scene")
    parser.add_argument("scene", help="scene name in decks/ or a scene file")
    parser.add_argument("--out", type=Path, help="output directory (default runs/sweep_SCENE)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2",
                        help="replace the default grid (one knob at a time around the defaults)")
    parser.add_argument("--force", action="store_true", help="rerun points that are already finished")
    args = parser.parse_args(argv)
    try:
        scene = load_scene(args.scene, args.overrides)
        frame = run_sweep(args.scene, args.out or Path("runs") / f"sweep_{scene.name}", args.overrides,
                          parse_grid(args.grid), args.force)
    except (SceneError, RunExistsError, EngineError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if os.environ.get("PMI_RANK", "0") == "0":  # every rank holds the frame; rank 0 shows it
        print(frame.to_string(index=False), file=sys.stderr)
    return 0


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "sweep":
        return sweep(argv[1:])
    parser = argparse.ArgumentParser(description="DEM oedometer consolidation with water elements "
                                     "(Cui, Chan & Nouri 2017)")
    parser.add_argument("scene", nargs="?", default="loose", help="scene name in decks/ or a scene file")
    parser.add_argument("--out", type=Path, help="output directory (default runs/SCENE)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a scene key with a TOML value, e.g. packing.lattice=[10,10,8]")
    parser.add_argument("--resume", action="store_true", help="continue an interrupted run in --out")
    parser.add_argument("--force", action="store_true", help="overwrite a run in --out")
    args = parser.parse_args(argv)
    try:
        scene = load_scene(args.scene, args.overrides)
        out = args.out or Path("runs") / scene.name
        run_scene(scene, out, resume=args.resume, force=args.force)
    except (SceneError, RunExistsError, EngineError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    status = main()
    if status == 0:
        from porewater.engine import finalize_mpi

        finalize_mpi()
    sys.exit(status)
