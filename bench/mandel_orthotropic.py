#!/usr/bin/env python
"""A finished Mandel run against Mandel's solution for its own skeleton's measured anisotropy
(postproc/mandel_orthotropic.py; docs/validation.md, the grid).

The calibration's two dry tests (porewater.grid_calibration.plate_test and
plane_strain_compliances) on the run's seated sample with its own faces, repeated offline with a
pressure of choice: the plates' increment (a33, a13) and a uniform pore pressure P (a11, and how
far -eps_zz / P is from a13 + a33: the skeleton's distance from a linear elastic one); for a run
made before the calibration measured them.
Then p0, the centre pressure and the plates' settlement from the orthotropic closed form beside
the run's stages.csv.

Usage: bench/mandel_orthotropic.py RUN_DIR [P_PA] (one DEM process; the run's state/ is copied to
$TMPDIR/mandel_orthotropic/RUN_NAME). Last lines: p0_error=, centre_max_error= (of p0),
peak_over_undrained=, peak_analytic=, settlement_max_error= (of its final value)."""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from postproc.mandel_orthotropic import OrthotropicMandel  # noqa: E402
from porewater.grid_calibration import plane_strain_compliances, plate_test  # noqa: E402
from porewater.records import Seated  # noqa: E402
from porewater.scene import load_scene  # noqa: E402
from porewater.system import OedometerSystem  # noqa: E402


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    run = Path(argv[0])
    pressure = float(argv[1]) if len(argv) > 1 else 1.5e4
    scene_name = json.loads((run / "scene.json").read_text())["name"]
    work = Path(os.environ.get("TMPDIR", "/tmp")) / "mandel_orthotropic" / run.name
    if work.exists():
        shutil.rmtree(work)
    shutil.copytree(run / "state", work / "state")
    scene = load_scene(scene_name)
    system = OedometerSystem(scene, work / "state", work / "lammps.log")
    seat, d_sigma = scene.load.seating_stress_pa, scene.load.stress_increment_pa
    seated = Seated.from_dict(json.loads((run / "state" / "seated.json").read_text())["record"])
    plate = plate_test(system, seated, seat + d_sigma)  # the calibration's own two dry tests
    (a11, a13, a33), reciprocity, steps_b = plane_strain_compliances(system, seated, plate, pressure)
    steps_a = plate[3]

    cal = json.loads((run / "calibration.json").read_text())
    summary = json.loads((run / "summary.json").read_text())
    stages = pd.read_csv(run / "stages.csv")
    f = scene.fluid
    walls = seated.walls_m
    half_width = 0.5 * (walls[1] - walls[0])
    height = walls[5] - walls[4]
    m = OrthotropicMandel(a11, a13, a33, cal["porosity"] * f.water_compressibility_m2_n,
                          f.permeability_m_s / f.water_unit_weight_n_m3, half_width)
    p0 = m.initial_pressure_pa(d_sigma)
    t = m.time_factor(stages.time_s.to_numpy())
    p_centre = p0 * m.centre_pressure_ratio(t)
    eps0 = m.undrained_vertical_strain(d_sigma)
    settle = height * (m.vertical_strain(t, d_sigma) - eps0)
    final = height * (m.a33_1_pa * d_sigma - eps0)
    p0_dem = summary.get("mandel_p0_dem_pa", summary["u_initial_pa"])
    peak, t_peak = m.peak()
    table = pd.DataFrame(dict(time_s=stages.time_s, T=t, p_center_dem_pa=stages.p_center_pa, p_center_ortho_pa=p_centre,
                              settlement_dem_m=stages.settlement_m, settlement_ortho_m=settle))
    print(json.dumps(dict(a11_1_pa=a11, a13_1_pa=a13, a33_1_pa=a33, reciprocity_error=reciprocity,
                          steps=[steps_a, steps_b], ratio_k=m.ratio, c_m2_s=m.consolidation_coefficient_m2_s,
                          c_isotropic_m2_s=summary.get("mandel", {}).get("c_m2_s"), p0_ortho_pa=p0, p0_dem_pa=p0_dem,
                          peak_time_factor=t_peak), indent=1))
    print(table.to_string(index=False))
    print(f"p0_error={p0_dem / p0 - 1:.4f}")
    print(f"centre_max_error={np.max(np.abs(table.p_center_dem_pa - table.p_center_ortho_pa)) / p0:.4f}")
    print(f"centre_max_error_own_p0={np.max(np.abs(table.p_center_dem_pa / p0_dem - table.p_center_ortho_pa / p0)):.4f}")
    print(f"peak_over_undrained={summary.get('mandel_peak_over_undrained')}")
    print(f"peak_analytic={peak:.4f}")
    print(f"settlement_max_error={np.max(np.abs(table.settlement_dem_m - table.settlement_ortho_m)) / final:.4f}")
    print(f"settlement_final_dem_over_ortho={table.settlement_dem_m.iloc[-1] / final:.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
