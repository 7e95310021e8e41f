#!/usr/bin/env python
"""The dry skeleton's 1D loading curve on a finished run's own seated sample, and the consolidation
it predicts (docs/validation.md, the grid's continuum limit).

The run's m_v is one secant, seating -> seating + increment (Eq 39); Terzaghi assumes it holds at
every stress. This loads the same seated sample dry, laterally fixed, in increments (each from
the last, as a point of the sample is loaded during consolidation), and solves 1D consolidation
with that measured curve eps(sigma') (postproc.nonlinear_consolidation): an independent model of
what the skeleton's own non-linearity does to U(t), beside the run's DEM and Terzaghi.

Usage: bench/dry_loading_curve.py RUN_DIR [--fractions 0.05,0.1,...] [--set KEY=VALUE ...]
(one DEM process; the run's state/ is copied to $TMPDIR/dry_curve/RUN_NAME, never written).
Prints the curve, then per stage U from the DEM, Terzaghi and the non-linear model, and the
last lines `dem_vs_nonlinear_max=X` and `dem_vs_terzaghi_max=X` (fractions of s_f)."""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from postproc import geometry, terzaghi  # noqa: E402
from postproc.nonlinear_consolidation import consolidate  # noqa: E402
from porewater.grid_calibration import one_d_faces  # noqa: E402
from porewater.protocol import SEATED  # noqa: E402
from porewater.scene import load_scene  # noqa: E402
from porewater.system import OedometerSystem  # noqa: E402


def loading_curve(system, scene, seated_stress_pa: float, fractions) -> pd.DataFrame:
    """(sigma'_pa, strain): the loaded axis's strain from the seated state, each load from the last."""
    axis = geometry.face_axis(scene.load.face)
    system.restore(SEATED)
    w0 = np.asarray(system.walls()["position_m"])
    h0 = w0[2 * axis + 1] - w0[2 * axis]
    rows = [dict(sigma_pa=seated_stress_pa, strain=0.0, steps=0)]
    for f in fractions:
        sigma = seated_stress_pa + f * scene.load.stress_increment_pa
        steps, w = system.load(f"dry curve {sigma:.0f} Pa", one_d_faces(scene, sigma))
        x = np.asarray(w["position_m"])
        stress = 0.5 * (w["stress_pa"][2 * axis] + w["stress_pa"][2 * axis + 1])
        rows.append(dict(sigma_pa=float(stress), strain=float((h0 - (x[2 * axis + 1] - x[2 * axis])) / h0), steps=steps))
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", type=Path)
    ap.add_argument("--fractions", default="0.05,0.1,0.2,0.35,0.5,0.7,0.85,1.0",
                    help="loads as fractions of the increment above seating")
    ap.add_argument("--set", action="append", default=[], dest="sets", metavar="KEY=VALUE")
    a = ap.parse_args(argv)
    run = a.run
    scene_data = json.loads((run / "scene.json").read_text())
    work = Path(os.environ.get("TMPDIR", "/tmp")) / "dry_curve" / run.name
    if work.exists():
        shutil.rmtree(work)
    shutil.copytree(run / "state", work / "state")
    scene = load_scene(scene_data["name"], a.sets)
    system = OedometerSystem(scene, work / "state", work / "lammps.log")
    seated = json.loads((run / "state" / "seated.json").read_text())["record"]
    axis = geometry.face_axis(scene.load.face)
    sig0 = 0.5 * (seated["stress_pa"][2 * axis] + seated["stress_pa"][2 * axis + 1])
    curve = loading_curve(system, scene, sig0, [float(f) for f in a.fractions.split(",")])
    print(curve.to_string(index=False))

    summary = json.loads((run / "summary.json").read_text())
    cal = json.loads((run / "calibration.json").read_text())
    stages = pd.read_csv(run / "stages.csv")
    u0 = summary["u_initial_pa"]
    height = cal["height_m"]
    drained = len(scene.fluid.drained()) == 2
    path = height / (2 if drained else 1)
    k = scene.fluid.permeability_m_s
    nonlinear = consolidate(curve.sigma_pa.to_numpy(), curve.strain.to_numpy(), sig0, u0, height,
                            k / scene.fluid.water_unit_weight_n_m3, stages.time_s.to_numpy(),
                            both_faces=drained)
    s_f = summary["s_final_m"]
    m_v = cal["m_v_m2_n"]
    c_v = terzaghi.consolidation_coefficient(k, m_v, scene.fluid.water_unit_weight_n_m3)
    u_terz = terzaghi.degree_of_consolidation(terzaghi.time_factor(stages.time_s.to_numpy(), c_v, path))
    table = pd.DataFrame(dict(time_s=stages.time_s, U_dem=stages.settlement_m / s_f, U_terzaghi=u_terz,
                              U_nonlinear=nonlinear["settlement_m"] / s_f))
    print(table.round(4).to_string(index=False))
    print(f"s_final_nonlinear_over_s_f={nonlinear['final_settlement_m'] / s_f:.4f}")
    print(f"dem_vs_nonlinear_rms={np.sqrt(np.mean((table.U_dem - table.U_nonlinear) ** 2)):.4f}")
    print(f"dem_vs_nonlinear_max={np.max(np.abs(table.U_dem - table.U_nonlinear)):.4f}")
    print(f"dem_vs_terzaghi_max={np.max(np.abs(table.U_dem - table.U_terzaghi)):.4f}")
    print(f"nonlinear_vs_terzaghi_max={np.max(np.abs(table.U_nonlinear - table.U_terzaghi)):.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
