"""The skeleton's secant m_v (Eq 39) at a quarter, half and all of the load increment, dry and
1D, from a finished run's seated checkpoint: how far a random packing is from the linear
skeleton the finite-volume reference assumes. Writes nothing into the run.

    .venv/bin/python bench/secant_m_v.py RUN_DIR [FRACTION ...]     (default 0.25 0.5 1.0)
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from porewater.records import Seated
from porewater.rundir import RunDirectory
from porewater.scene import Scene
from porewater.system import OedometerSystem
from postproc.porosity import box_volume


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("fractions", type=float, nargs="*", default=[0.25, 0.5, 1.0])
    args = parser.parse_args()
    scene = Scene(**json.loads((args.run / "scene.json").read_text()))
    run = RunDirectory(args.run)
    seated = run.record("seated", Seated)
    system = OedometerSystem(scene, run.state, Path(tempfile.mkdtemp(prefix="secant_")) / "lammps.log")
    system.restore("seated")
    v0 = box_volume(seated.walls_m)
    s0 = seated.stress_pa
    for f in sorted(args.fractions):  # one loading path, the increments in turn
        steps, w = system.load(f"dry 1D to {f:g} of the increment", "z",
                               scene.load.seating_stress_pa + f * scene.load.stress_increment_pa)
        d_sigma = 0.5 * ((w["stress_pa"][4] - s0[4]) + (w["stress_pa"][5] - s0[5]))
        m_v = (1.0 - box_volume(w["position_m"]) / v0) / d_sigma  # Eq 39, incompressible grains
        if system.is_root:
            print(f"{f:5.2f} of the increment: d_sigma' = {d_sigma:9.1f} Pa, secant m_v = {m_v * 1e6:.5f} m2/MN "
                  f"({steps} steps)", flush=True)
    system.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
