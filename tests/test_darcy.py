"""Darcy mode on the lattice against a finite-volume solution of the same discretisation,
written here independently of the code under test (tests/reference.py): the same layers,
theta and times, the storage of the spring chain (a contact between two layers follows the
mean of their pressures). The pressure field must agree to 0.5 % of s_f at every stage, for
either or both drained faces and a layered permeability; the springs to 1 %."""
import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from interrupt import kill_after
from porewater.scene import DECKS, load_scene
from reference import lattice_settlement
from remake import assert_report_remade

pytestmark = pytest.mark.slow  # end-to-end runs (make test-fast leaves them out)
ROOT = DECKS.parent


def run(tmp_path_factory, name, *sets):
    out = tmp_path_factory.mktemp(name)
    args = [sys.executable, str(ROOT / "run.py"), "mini_predictive", "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    r = subprocess.run(args, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    scene = load_scene("mini_predictive", list(sets))
    undrained = json.loads((out / "state" / "step_01.undrained.json").read_text())["record"]
    return {"scene": scene, "out": out, "stderr": r.stderr, "undrained": undrained,
            "calibration": json.loads((out / "calibration.json").read_text()),
            "summary": json.loads((out / "summary.json").read_text()),
            "stages": pd.read_csv(out / "stages.csv"), "layers": pd.read_csv(out / "layers.csv")}


def reference(result):
    """The independent finite-volume settlement of the run's own discretisation."""
    s = result["scene"]
    return lattice_settlement(s, result["undrained"], result["calibration"]["porosity"], s.load.stress_increment_pa,
                              s.dissipation.times_s)


CASES = {
    "top": [],
    "bottom": ["fluid.drainage=bottom"],
    "both": ["fluid.drainage=both"],
    "layered": ["fluid.permeability_m_s=[1e-10,1e-10,3e-10,3e-10,3e-10]"],
}


@pytest.fixture(scope="module", params=list(CASES))
def field(request, tmp_path_factory):
    return run(tmp_path_factory, f"field_{request.param}", *CASES[request.param])


def test_the_field_equals_the_finite_volume_solution(field):
    u0, settlement = reference(field)
    s_f = field["summary"]["s_final_m"]
    dem = field["stages"]["settlement_m"].to_numpy()
    assert np.abs(dem - settlement).max() <= 5e-3 * s_f
    # the undrained field: each layer's water compression equals its pore-volume decrease
    np.testing.assert_allclose(field["undrained"]["layer_u_pa"], u0, rtol=2e-3)
    # the report's own reference (postproc.finite_volume) says the same
    np.testing.assert_allclose(field["stages"]["settlement_fv_m"], settlement, rtol=1e-9, atol=1e-6 * s_f)


def test_the_water_balance_closes(field):
    # the solver's own residual (a convergence figure, below its tolerance by its stopping rule)
    assert field["summary"]["balance_solver_residual"] < 1e-3
    assert (field["layers"]["stop"] == "balance").all()
    # what drained through the faces is the settlement plus the water's own expansion
    last = field["stages"].iloc[-1]
    assert last["drained_volume_m3"] > 0.9 * field["summary"]["s_final_m"] * 0.018**2


def test_the_report_is_remade_offline(field, tmp_path):
    outputs = assert_report_remade(field["out"], tmp_path)
    assert {"stages.csv", "layers.csv", "summary.json", "settlement.png"} <= {p.name for p in outputs}


def test_a_run_killed_during_a_stage_resumes_to_the_uninterrupted_one(field, tmp_path):
    """SIGKILL once stage 2 is recorded (a later stage under way: a stage takes about 25 ms, so
    which one is the poll's luck), then --resume: the stage restarts from the last checkpoint and
    the run ends where the uninterrupted one did (1e-6 of s_f)."""
    if field["scene"].fluid.drainage != "top" or field["scene"].fluid.permeability_m_s != 1e-10:
        pytest.skip("one case is enough")
    out = tmp_path / "killed"
    cmd = [sys.executable, str(ROOT / "run.py"), "mini_predictive", "--out", str(out)]
    kill_after(cmd, out / "state" / "step_01.stage_002.json")
    last = len(field["stages"])
    assert not (out / "state" / f"step_01.stage_{last:03d}.json").exists(), "killed too late: every stage had ended"
    r = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    resumed = pd.read_csv(out / "stages.csv")
    s_f = field["summary"]["s_final_m"]
    np.testing.assert_allclose(resumed["settlement_m"], field["stages"]["settlement_m"], rtol=0, atol=1e-6 * s_f)
    assert resumed["dem_steps"].tolist() == field["stages"]["dem_steps"].tolist()


def test_drainage_sets_which_layers_drain_first(field):
    first = field["layers"].query("stage == 1").sort_values("layer")["u_ratio"].to_numpy()
    drainage = field["scene"].fluid.drainage
    if drainage == "bottom":
        assert first[-1] < 0.8 and first[0] > 0.95
    elif drainage == "both":
        assert first[0] < 0.8 and first[-1] < 0.8 and first[2] > 0.95
    else:
        assert first[0] < 0.8 and first[-1] > 0.95


def test_terzaghi_applies_only_to_a_uniform_soil(field):
    st, summary = field["stages"], field["summary"]
    if field["scene"].fluid.permeability_m_s == 1e-10:
        d = field["calibration"]["height_m"] / (2 if field["scene"].fluid.drainage == "both" else 1)
        c_v = field["calibration"]["c_v_m2_s"]
        np.testing.assert_allclose(st["time_factor"], c_v * st["time_s"] / d**2, rtol=1e-9)  # Eq 41
        # what the DEM misses of Terzaghi is the discretisation's own error (5 layers, these steps)
        fv_error = np.abs(st["settlement_fv_m"] - st["settlement_terzaghi_m"]).max() / summary["s_final_m"]
        assert summary["settlement_max_error"] == pytest.approx(fv_error, abs=5e-3)
    else:
        assert st["U_terzaghi"].isna().all() and summary["settlement_rms_error"] is None


def test_the_field_b_is_the_1d_undrained_value(field):
    """The field's undrained pressure is an outcome of C_w and the skeleton: B = 1/(1 + n C_w / m_v)
    (Eq 23 in 1D), here to the spread of the consistent storage's layer values."""
    cal, und = field["calibration"], field["undrained"]
    assert und["u_measured_pa"] / und["increment_pa"] == pytest.approx(cal["b_value_1d"], rel=5e-4)


def test_the_springs_equal_the_finite_volume_solution_to_one_percent(tmp_path_factory):
    """Two rows per layer (one row cannot hold a layer's pressure against its neighbours'
    series contacts, Eq 18) and backward Euler (the springs cannot follow Crank-Nicolson's
    negative overshoots)."""
    springs = run(tmp_path_factory, "springs", "water.model=springs", "packing.lattice=[6,6,10]",
                  "dissipation.theta=1.0", "dissipation.times_s=[40,160,400,800,1600,2800,4800,12000]")
    _, settlement = reference(springs)
    s_f = springs["summary"]["s_final_m"]
    assert np.abs(springs["stages"]["settlement_m"].to_numpy() - settlement).max() <= 1e-2 * s_f
    assert springs["summary"]["mass_balance_error"] < 1e-3
    assert springs["layers"]["k_w_n_m"].notna().all()
