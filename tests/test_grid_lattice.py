"""The grid's field end to end on the regular lattice (docs/method.md s.12): the DEM equals an
independent numpy model of the same discretisation (tests/grid_reference.py: the spring chains,
the field's forces and their transpose, the grid's flow solved monolithically) within 0.5 % of
s_f, with the nodes at the cells' centres (the default; 5 cells, a row each, and 4, cells across
the rows) and at the walls; the water balance closes every step within a bounded number of
equilibria; the report writes field.csv, the VTK files and p_center_pa."""
import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from grid_reference import LatticeGrid
from porewater.contacts import ContactStiffness
from porewater.scene import DECKS, load_scene

pytestmark = pytest.mark.slow  # end-to-end runs (make test-fast leaves them out)
ROOT = DECKS.parent
CASES = {
    "cell centres, 5 cells": ["fluid.grid_cells=[1,1,5]"],
    "cell centres, 4 cells": ["fluid.grid_cells=[1,1,4]"],
    "walls, 5 cells": ["fluid.grid_cells=[1,1,5]", "fluid.drained_boundary=wall"],
}


@pytest.fixture(scope="module", params=list(CASES))
def lattice(request, tmp_path_factory):
    sets = CASES[request.param] + ["output.dump=false"]
    out = tmp_path_factory.mktemp("grid_lattice")
    args = [sys.executable, str(ROOT / "run.py"), "mini_predictive", "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    r = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return {"name": request.param, "scene": load_scene("mini_predictive", sets), "out": out,
            "undrained": json.loads((out / "state" / "step_01.undrained.json").read_text())["record"],
            "calibration": json.loads((out / "calibration.json").read_text()),
            "summary": json.loads((out / "summary.json").read_text()), "stages": pd.read_csv(out / "stages.csv")}


def reference(run):
    s = run["scene"]
    f = s.fluid
    k = ContactStiffness.of_scene(s)
    model = LatticeGrid(s.packing.lattice, s.packing.radius_m, run["undrained"]["walls_m"], f.grid_cells,
                        k.ball_ball_n_m, k.ball_wall_n_m, average=f.grain_average,
                        centred=f.drained_boundary == "cell_centres")
    return model.solve(f.permeability_m_s, f.water_unit_weight_n_m3, run["calibration"]["porosity"],
                       f.water_compressibility_m2_n, s.load.stress_increment_pa, s.dissipation.times_s,
                       s.dissipation.theta, tuple(f.drained()))


def test_the_lattice_equals_the_same_discretisation_in_numpy(lattice):
    p0, steps = reference(lattice)
    s_f = lattice["summary"]["s_final_m"]
    settlement = np.array([s for _, s in steps])
    dem = lattice["stages"]["settlement_m"].to_numpy()
    assert np.abs(dem - settlement).max() <= 5e-3 * s_f
    np.testing.assert_allclose(lattice["undrained"]["nodal_pressure_pa"], p0, rtol=3e-3)


def test_every_step_closes_its_water_balance_in_a_few_equilibria(lattice):
    records = [json.loads((lattice["out"] / "state" / f"step_01.stage_{i:03d}.json").read_text())["record"]
               for i in range(1, len(lattice["stages"]) + 1)]
    assert all(r["model"]["stop"] == "balance" for r in records)
    assert lattice["stages"]["iterations"].max() <= 6
    assert lattice["undrained"]["model"]["stop"] == "balance"


def test_the_report_writes_the_field(lattice):
    out = lattice["out"]
    field = pd.read_csv(out / "field.csv")
    assert list(field.columns[:7]) == ["stage", "time_s", "node", "x_m", "y_m", "z_m", "p_pa"]
    assert "p_analytic_pa" in field and field["stage"].nunique() == len(lattice["stages"]) + 1
    vtk = (out / "field" / "stage_001.vtk").read_text().splitlines()
    assert vtk[3] == "DATASET STRUCTURED_GRID" and vtk[4].startswith("DIMENSIONS 2 2")
    stages = lattice["stages"]
    # p_center_pa: the field at the box's centre, between the two middle node layers' values
    last = field[field["stage"] == 1]
    z_mid = 0.5 * (last["z_m"].min() + last["z_m"].max())
    lower, upper = last[last["z_m"] <= z_mid + 1e-12], last[last["z_m"] >= z_mid - 1e-12]
    below = lower[lower["z_m"] == lower["z_m"].max()]["p_pa"].iloc[0]  # the node layers either side of it
    above = upper[upper["z_m"] == upper["z_m"].min()]["p_pa"].iloc[0]
    assert min(below, above) - 1e-6 <= stages["p_center_pa"].iloc[0] <= max(below, above) + 1e-6
    assert {"settlement_reference_m", "p_center_analytic_pa"} <= set(stages.columns)
    for name in ("centre_pressure.png", "pressure_profiles.png", "settlement.png"):
        assert (out / name).stat().st_size > 10_000
