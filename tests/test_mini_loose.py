"""The mini loose scene end to end through the command line, its physics asserted against
independent calculations (docs/method.md section 3; issue 3's acceptance)."""
import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from interrupt import kill_after
from porewater.scene import DECKS, load_scene
from remake import assert_report_remade
from test_chain import matrix_chain

pytestmark = pytest.mark.slow  # end-to-end runs (make test-fast leaves them out)

ROOT = DECKS.parent
STAGE_COLUMNS = "stage,time_s,time_factor,settlement_m,settlement_terzaghi_m,U_dem,U_terzaghi,iterations,dem_steps,wall_s"
LAYER_COLUMNS = "stage,time_s,layer,z_bottom_m,z_top_m,u_target_ratio,u_ratio,u_pa,beta,k_w_n_m,stop"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("mini_loose")
    r = subprocess.run([sys.executable, str(ROOT / "run.py"), "mini_loose", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    scene = load_scene("mini_loose")
    return {
        "out": out, "scene": scene, "stderr": r.stderr,
        "calibration": json.loads((out / "calibration.json").read_text()),
        "summary": json.loads((out / "summary.json").read_text()),
        "stages": pd.read_csv(out / "stages.csv"),
        "layers": pd.read_csv(out / "layers.csv"),
    }


def terzaghi_u(tv):
    """Eq 44, summed here independently of postproc."""
    m = np.pi / 2 * (2 * np.arange(20000) + 1)
    return 1 - np.sum(2 / m**2 * np.exp(-(m**2) * tv))


def test_output_contract(run):
    assert list(run["stages"].columns[:10]) == STAGE_COLUMNS.split(",")
    assert list(run["layers"].columns[:11]) == LAYER_COLUMNS.split(",")
    cal = run["calibration"]
    for key in ("m_v_m2_n", "m_v_closed_form_m2_n", "c_s_m2_n", "porosity", "b_value", "b_value_1d",
                "k_w_undrained_n_m", "u_initial_pa", "c_v_m2_s", "height_m", "scene"):
        assert key in cal
    for key in ("settlement_rms_error", "settlement_max_error", "layer_u_max_error", "undrained_b_error",
                "m_v_error", "wall_s_total", "dem_steps_total", "n_particles"):
        assert key in run["summary"]
    assert run["summary"]["n_particles"] == 180
    assert len(run["stages"]) == len(run["scene"].dissipation.times_s)


def test_the_figures_draw_the_run_and_the_report_remakes_them(run, tmp_path):
    """The settlement figure draws the DEM's settlement and Eq 44 (summed here); the layer
    figure each layer's u/u0; run.py report makes every output again, byte for byte."""
    from postproc import plots

    stages, cal, s_f = run["stages"], run["calibration"], run["summary"]["s_final_m"]
    drawn = plots.settlement(stages, cal, s_f, tmp_path / "settlement.png")
    np.testing.assert_allclose(drawn["dem_mm"], 1e3 * stages["settlement_m"], rtol=1e-12)
    np.testing.assert_allclose(drawn["error_terzaghi_pct"],
                               100 * (stages["settlement_m"] - stages["settlement_terzaghi_m"]) / s_f, rtol=1e-12)
    layers = plots.layer_pore_pressure(run["layers"], cal, tmp_path / "pore_pressure.png")
    for layer, values in layers.items():
        np.testing.assert_allclose(values, run["layers"].query(f"layer == {layer}")["u_ratio"], rtol=1e-12)
    outputs = assert_report_remade(run["out"], tmp_path)
    assert {"settlement.png", "pore_pressure.png", "isochrones.png"} <= {p.name for p in outputs}


def test_m_v_against_closed_form(run):
    s = run["scene"]
    kb = s.contact.ball_normal_stiffness_n_m
    kw = s.contact.wall_normal_stiffness_n_m
    nz, d = s.packing.lattice[2], 2 * s.packing.radius_m
    closed = ((nz - 1) / (kb / 2) + 2 / (kb * kw / (kb + kw))) * d**2 / (nz * d)
    assert run["calibration"]["m_v_m2_n"] == pytest.approx(closed, rel=5e-3)


def test_b_value_and_undrained_share(run):
    cal, s = run["calibration"], run["scene"]
    cw = s.fluid.water_compressibility_m2_n
    assert cal["b_value"] == pytest.approx(1 / (1 + cal["porosity"] * cw / cal["c_s_m2_n"]), rel=1e-12)  # Eq 23
    assert cal["b_value_1d"] == pytest.approx(1 / (1 + cal["porosity"] * cw / cal["m_v_m2_n"]), rel=1e-12)
    assert cal["porosity"] == pytest.approx(1 - np.pi / 6, abs=2e-3)  # a seated simple-cubic lattice
    share = cal["u_undrained_pa"] / s.load.stress_increment_pa
    assert abs(share - cal["b_value"]) / cal["b_value"] <= 5e-3
    assert run["summary"]["undrained_b_error"] <= 5e-3


def test_dem_matches_independent_spring_chain(run):
    """Columns are independent chains: for the K_w each stage used, a stiffness-matrix solve
    gives the water forces (so each row's u/u0) and the settlement."""
    s, cal = run["scene"], run["calibration"]
    kb, kwall = s.contact.ball_normal_stiffness_n_m, s.contact.wall_normal_stiffness_n_m
    nz = s.packing.lattice[2]
    d = 2 * s.packing.radius_m
    force = s.load.stress_increment_pa * d**2
    k_bw = kb * kwall / (kb + kwall)
    solid = np.array([k_bw] + [kb / 2] * (nz - 1) + [k_bw])

    def chain(kw_rows):
        water = np.r_[kw_rows[0], kw_rows[:-1] * kw_rows[1:] / np.maximum(kw_rows[:-1] + kw_rows[1:], 1e-300),
                      kw_rows[-1]]
        c = matrix_chain(solid + water, force)
        fw = water * c
        return fw[:-1] + fw[1:], c.sum()  # row water force sums (branch ~ r), column shortening

    kw0 = np.full(nz, cal["k_w_undrained_n_m"])
    u0_rows, h0 = chain(kw0)
    s_f = run["summary"]["s_final_m"]
    layers = run["layers"]
    for stage, group in layers.groupby("stage"):
        kw_rows = group.sort_values("layer")["k_w_n_m"].to_numpy()  # one row per layer here
        rows, h = chain(kw_rows)
        u_chain = rows / u0_rows
        assert np.max(np.abs(group.sort_values("layer")["u_ratio"].to_numpy() - u_chain)) <= 5e-3
        settlement = run["stages"].set_index("stage").loc[stage, "settlement_m"]
        assert abs(settlement - (h - h0)) <= 5e-3 * s_f


def test_settlement_against_terzaghi(run):
    st = run["stages"]
    s_f = run["summary"]["s_final_m"]
    cal = run["calibration"]
    assert s_f == pytest.approx(cal["m_v_m2_n"] * cal["u_initial_pa"] * cal["height_m"], rel=1e-12)  # Eq 42
    u_terz = np.array([terzaghi_u(tv) for tv in st["time_factor"]])
    assert np.allclose(st["U_terzaghi"], u_terz, atol=1e-9)
    tv = cal["c_v_m2_s"] * st["time_s"] / cal["height_m"] ** 2
    assert np.allclose(st["time_factor"], tv, rtol=1e-12)
    err = np.abs(st["settlement_m"] / s_f - u_terz)
    assert np.all(err[st["time_factor"] >= 0.2] <= 6e-3)
    assert np.all(err <= 3e-2)
    assert run["summary"]["settlement_max_error"] == pytest.approx(err.max(), rel=1e-6)


def test_layers_within_tolerance_or_flagged(run):
    layers, d = run["layers"], run["scene"].dissipation
    err = np.abs(layers["u_ratio"] - layers["u_target_ratio"])
    assert set(layers["stop"]) <= {"tolerance", "floor", "best_attainable"}
    assert np.all(err[layers["stop"] == "tolerance"] <= d.tolerance * layers["u_target_ratio"][layers["stop"] == "tolerance"])
    assert np.all(err[layers["stop"] == "floor"] <= d.absolute_floor)
    late = layers["stage"].isin(run["stages"]["stage"][run["stages"]["time_factor"] >= 0.3])
    assert not (layers["stop"][late] == "best_attainable").any()  # attainable targets are met
    assert np.all((layers["beta"] >= 0) & (layers["beta"] <= 1))


def test_dump_opens_in_ovito(run):
    """Each stage's particles and contact network, read by OVITO's own module: the cell is the
    walls, the frame's time the consolidation time, and the contacts' forces are those the
    positions imply (Hooke kn delta; the water spring K_w/2 c with c from the activation state)."""
    from ovito.io import import_file
    from ovito.modifiers import LoadTrajectoryModifier
    from scipy.spatial import cKDTree

    dumps = sorted(p for p in (run["out"] / "dumps").glob("stage_*.dump") if ".contacts." not in p.name)
    assert len(dumps) == len(run["stages"])
    pipeline = import_file(str(dumps[-1]))
    contacts = LoadTrajectoryModifier()
    contacts.source.load(str(dumps[-1]).replace(".dump", ".contacts.dump"),
                         columns=["Particle Identifiers.1", "Particle Identifiers.2", "Solid Normal Force", "Water Force"])
    pipeline.modifiers.append(contacts)
    data = pipeline.compute()
    assert data.particles.count == 180
    assert {"Position", "Radius", "Velocity", "Force", "d_kw", "v_pore_pressure", "i_layer"} <= set(data.particles.keys())
    assert np.all(np.asarray(data.particles["Radius"]) == pytest.approx(1.5e-3))
    assert data.attributes["Time"] == pytest.approx(run["scene"].dissipation.times_s[-1])
    walls = json.loads((run["out"] / "state" / f"step_01.stage_{len(dumps):03d}.json").read_text())["record"]
    cell = np.asarray(data.cell[:])
    height = cell[2, 2]
    assert run["calibration"]["height_m"] - height == pytest.approx(walls["settlement_m"], rel=1e-6)  # the walls
    x = np.asarray(data.particles["Position"])
    ids = np.asarray(data.particles["Particle Identifier"])
    pairs = cKDTree(x).query_pairs(3e-3, output_type="ndarray")  # touching or overlapping
    assert data.particles.bonds.count == len(pairs)
    kb = run["scene"].contact.ball_normal_stiffness_n_m
    topo = np.asarray(data.particles.bonds.topology)
    overlap = 3e-3 - np.linalg.norm(x[topo[:, 0]] - x[topo[:, 1]], axis=1)
    np.testing.assert_allclose(np.asarray(data.particles.bonds["Solid Normal Force"]), 0.5 * kb * overlap, rtol=1e-6)
    assert set(ids[topo].ravel()) <= set(ids)


def test_a_stage_that_runs_out_of_steps_resumes_with_more(run, tmp_path):
    """Following the advice of 'no equilibrium within N steps ... raise dem.max_steps' resumes
    from the last checkpoint: the run ends as the uninterrupted one, exactly."""
    out = tmp_path / "short"
    cmd = [sys.executable, str(ROOT / "run.py"), "mini_loose", "--out", str(out)]
    r = subprocess.run(cmd + ["--set", "dem.max_steps=1000"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "raise dem.max_steps" in r.stderr
    r = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "seat: resumed from its checkpoint" in r.stderr
    resumed = pd.read_csv(out / "stages.csv")
    np.testing.assert_array_equal(resumed["settlement_m"], run["stages"]["settlement_m"])
    r = subprocess.run(cmd + ["--resume", "--set", "dissipation.times_s=[10, 50]"], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2 and "dissipation.times_s: [10.0, 40.0" in r.stderr  # each refused key, old -> new


def test_results_load_in_a_notebook(run):
    import porewater

    results = porewater.load_run(run["out"])
    assert results.stages.equals(run["stages"]) and results.summary == run["summary"]
    assert results.calibration["m_v_m2_n"] == run["calibration"]["m_v_m2_n"] and len(results.dumps) == 8
    with pytest.raises(porewater.RunNotFinishedError):
        porewater.load_run(run["out"] / "state")


def test_no_overwrite_without_force(run):
    r = subprocess.run([sys.executable, str(ROOT / "run.py"), "mini_loose", "--out", str(run["out"])],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert "finished run" in r.stderr
    r = subprocess.run([sys.executable, str(ROOT / "run.py"), "mini_loose", "--out", str(run["out"]), "--resume"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "nothing to do" in r.stderr  # make run's second call
    r = subprocess.run([sys.executable, str(ROOT / "run.py"), "mini_loose", "--out", str(run["out"]), "--resume",
                        "--set", "fluid.permeability_m_s=2e-10"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "scene differs" in r.stderr


def test_killed_run_resumes_to_the_same_result(run, tmp_path):
    """SIGKILL mid-run, then --resume: every stage starts from the previous stage's restart in
    both runs, so the resumed run repeats the uninterrupted one exactly."""
    out = tmp_path / "killed"
    kill_after([sys.executable, str(ROOT / "run.py"), "mini_loose", "--out", str(out)],
               out / "state" / "step_01.stage_002.json", poll_s=0.05)
    assert not (out / "summary.json").exists()
    r = subprocess.run([sys.executable, str(ROOT / "run.py"), "mini_loose", "--out", str(out)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--resume" in r.stderr  # an unfinished run is never overwritten
    r = subprocess.run([sys.executable, str(ROOT / "run.py"), "mini_loose", "--out", str(out), "--resume"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    resumed = pd.read_csv(out / "stages.csv")
    assert resumed["stage"].tolist() == run["stages"]["stage"].tolist()
    assert np.allclose(resumed["settlement_m"], run["stages"]["settlement_m"], rtol=1e-9, atol=0)
