#!/usr/bin/env python
"""Command line: python run.py [SCENE] [--out DIR] [--set KEY=VALUE ...] [--resume] [--force]"""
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


def main(argv=None) -> int:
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
    sys.exit(main())
