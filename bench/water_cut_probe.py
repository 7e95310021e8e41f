"""From a finished run's undrained checkpoint, cut every layer's K_w by the same factors and
report the settlement and the layer pore pressures at equilibrium (one trial each, no solver).
A skeleton that settles much more than 1 - u/u0 collapses under the water (docs/validation.md).

    .venv/bin/python bench/water_cut_probe.py RUN_DIR [FACTOR ...]     (default 0.3 0.1 0.03)
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from porewater.records import Undrained
from porewater.rundir import RunDirectory
from porewater.scene import Scene
from porewater.system import OedometerSystem


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="a run's output directory (with state/undrained.restart)")
    parser.add_argument("factors", type=float, nargs="*", default=[0.3, 0.1, 0.03])
    args = parser.parse_args()
    scene = Scene(**json.loads((args.run / "scene.json").read_text()))
    run = RunDirectory(args.run)
    undrained = run.record("undrained", Undrained)
    s_f = undrained.s_final_m
    u0 = np.asarray(undrained.layer_u_pa)
    # reads the run's checkpoints and writes none; its log goes to a temporary folder
    oed = OedometerSystem(scene, run.state, Path(tempfile.mkdtemp(prefix="probe_")) / "lammps.log")
    for factor in args.factors:
        oed.restore("undrained")
        x_before = oed.engine.gather("x", 3).copy()
        oed.set_water_stiffness(np.full(scene.dissipation.layers, factor * undrained.k_w_undrained_n_m))
        steps = oed.equilibrate(f"probe K_w x {factor}")
        w = oed.walls()
        u = oed.layer_pore_pressure(oed.porosity(w["position_m"])) / u0
        settlement = undrained.height_m - (w["position_m"][5] - w["position_m"][4])
        x = oed.engine.gather("x", 3)
        lateral = np.hypot(*(x[:, :2] - x_before[:, :2]).T)
        if oed.is_root:
            print(f"K_w x {factor:g}: {steps} steps, U = {settlement / s_f:.4f}, u/u0 (top first) "
                  f"{np.array2string(u, precision=3)}, lateral motion max {lateral.max() * 1e6:.1f} um, "
                  f"mean {lateral.mean() * 1e6:.2f} um", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
