"""The incremental oedometer test (load.schedule_pa, docs/method.md s.10): a protocol of steps.

Fast: the step times (Eq 44), Eq 39's m_v and the compression index against hand values, the
constructions on exact Terzaghi curves on the steps' own time grid, the contact count, the
phase table, the scene's errors.
Slow (end to end): on the hooke lattice every step has the same m_v (0.5 %) and the fitted
c_v equal those the same constructions read off an independent finite-volume solution of the
same discretisation (tests/reference.py); on the reduced Hertz sample m_v falls with sigma',
the unload step is stiffer, and every fitted c_v lies within 15 % of the step's c_v_input."""
import json
import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from interrupt import kill_after
from porewater.pipeline import phase_table
from porewater.protocol import protocol
from porewater.scene import DECKS, SceneError, load_scene
from postproc import cv_fit, geometry
from postproc import oedometer as oe
from reference import lattice_settlement
from remake import assert_report_remade

ROOT = DECKS.parent
STEPS_COLUMNS = ["step", "sigma_v_pa", "sigma_eff_v_pa", "void_ratio", "strain", "m_v_m2_n", "compression_index",
                 "c_v_input_m2_s", "c_v_casagrande_m2_s", "c_v_taylor_m2_s", "t50_s", "t90_s", "dem_steps", "wall_s"]


def degree(tv):
    """Eq 44 summed here: U = 1 - sum 2/M^2 exp(-M^2 T_v), M = pi (2m + 1) / 2."""
    m = np.pi * (2 * np.arange(2000) + 1) / 2
    return 1 - np.sum(2 / m**2 * np.exp(-np.outer(np.atleast_1d(tv), m**2)), axis=1)


# --- arithmetic -------------------------------------------------------------------------------

@pytest.mark.parametrize("count, first, final", [(12, 0.01, 0.999), (16, 0.005, 0.995), (6, 0.02, 0.99)])
def test_step_times_run_from_the_first_time_factor_to_the_final_degree(count, first, final):
    c_v, d = 2.3e-7, 0.03
    t = oe.step_times(c_v, d, count, first, final)
    tv = c_v * t / d**2  # Eq 41
    assert len(t) == count
    assert tv[0] == pytest.approx(first, rel=1e-12)
    assert degree(tv[-1])[0] == pytest.approx(final, abs=1e-9)
    ratios = t[1:] / t[:-1]
    np.testing.assert_allclose(ratios, ratios[0], rtol=1e-12)  # log-spaced


def test_step_times_refuse_a_first_time_past_the_last():
    with pytest.raises(ValueError):
        oe.step_times(2.3e-7, 0.03, 12, 5.0, 0.99)


def test_eq39_and_the_compression_index_by_hand():
    # loading: e 0.80 -> 0.79 from 100 to 200 kPa
    assert oe.secant_m_v(0.80, 0.79, 1e5, 2e5) == pytest.approx(0.01 / (1.8 * 1e5), rel=1e-12)
    assert oe.compression_index(0.80, 0.79, 1e5, 2e5) == pytest.approx(0.01 / np.log10(2), rel=1e-12)
    # unloading: e 0.79 -> 0.793 from 200 to 100 kPa: both stay positive (m_v, the swelling index C_s)
    assert oe.secant_m_v(0.79, 0.793, 2e5, 1e5) == pytest.approx(0.003 / (1.79 * 1e5), rel=1e-12)
    assert oe.compression_index(0.79, 0.793, 2e5, 1e5) == pytest.approx(0.003 / np.log10(2), rel=1e-12)
    assert geometry.void_ratio(1.8e-6, 1.0e-6) == pytest.approx(0.8, rel=1e-12)
    assert oe.vertical_permeability([1.0, 3.0], [1e-9, 1e-10]) == pytest.approx(4.0 / (1e9 + 3e10), rel=1e-12)


@pytest.mark.parametrize("count", [12, 16])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_both_constructions_return_the_input_cv_on_an_exact_curve(count, sign):
    """Eq 44 on the steps' own time grid (T_v 0.01 to U = 0.999), an immediate part included,
    read as a loading step (settlement) or an unloading one (heave, sign -1): Casagrande and
    Taylor both within 1 % of the c_v that made the curve."""
    c_v, d, s_f = 1.2e-7, 0.0125, 4e-5
    t = oe.step_times(c_v, d, count, 0.01, 0.999)
    s = sign * (0.02 * s_f + s_f * degree(c_v * t / d**2))
    fits = oe.fit_step(t, s, d, sign)
    assert fits.casagrande.c_v_m2_s == pytest.approx(c_v, rel=0.01)
    assert fits.taylor.c_v_m2_s == pytest.approx(c_v, rel=0.01)
    assert fits.casagrande_note == fits.taylor_note == ""
    # read with the wrong sign the curve falls: both refuse it and say why
    wrong = oe.fit_step(t, s, d, -sign)
    assert wrong.casagrande is None and wrong.taylor is None and "decrease" in wrong.casagrande_note


def test_a_step_cut_short_is_named_not_fitted():
    c_v, d = 1.2e-7, 0.0125
    t = oe.step_times(c_v, d, 12, 0.01, 0.999)[:8]  # ends near U = 0.7
    fits = oe.fit_step(t, 1e-5 * degree(c_v * t / d**2), d)
    assert fits.casagrande is None and "end of primary consolidation" in fits.casagrande_note


def test_contacts_and_overlaps_by_hand():
    r = np.full(5, 1.0)
    x = np.array([[5, 5, 0.95], [5, 5, 2.85], [5, 5, 4.75], [5, 8, 4.75], [2, 2, 8.0]])  # a chain on the base, a loose one
    walls = [0, 10, 0, 10, 0, 10]
    # grain 1 touches the base and grain 2, grain 2 two, grain 3 grains 2 and 4 (gap 3.0 > 2: no), grain 5 nothing
    np.testing.assert_array_equal(geometry.contact_counts(x, r, walls), [2, 2, 1, 0, 0])
    assert geometry.largest_overlap(x, r) == pytest.approx(0.1, rel=1e-12)


def test_the_figures_draw_the_steps_and_the_constructions(tmp_path):
    from postproc import oedometer_plots
    drawn = oedometer_plots.compression([1e4, 2e4, 4e4, 2e4, 4e4], [0.8, 0.79, 0.77, 0.775, 0.769],
                                        tmp_path / "compression.png")
    assert drawn["unloading"] == [False, False, True, False]
    assert (tmp_path / "compression.png").stat().st_size > 0
    c_v, d = 1.2e-7, 0.0125
    t = oe.step_times(c_v, d, 12, 0.01, 0.999)
    s = 1e-5 * degree(c_v * t / d**2)
    fits = oe.fit_step(t, s, d)
    drawn = oedometer_plots.step_fits(t, s, fits.casagrande, fits.taylor, "exact", tmp_path / "step.png")
    assert drawn["casagrande"]["t50_s"] == fits.casagrande.t50_s and drawn["taylor"]["t90_s"] == fits.taylor.t90_s
    np.testing.assert_allclose(drawn["settlement_mm"], 1e3 * s)


# --- the schedule's phases and scene keys ----------------------------------------------------

def test_the_phase_table_of_a_schedule():
    scene = load_scene("mini_oedometer_lattice")
    names = [p.name for p in phase_table(scene)]
    per_step = ["undrained", *(f"stage_{i:03d}" for i in range(1, scene.load.step_stages + 1)), "drained"]
    expected = ["seated", "calibrated"] + [f"step_{k:02d}.{n}" for k in range(1, 5) for n in per_step]
    assert names == expected
    assert [(s.sigma_from_pa, s.sigma_to_pa) for s in protocol(scene)] == [(1e4, 2e4), (2e4, 4e4), (4e4, 8e4),
                                                                           (8e4, 4e4)]
    # without a schedule: a one-step protocol, its stages the scene's times, no drained end
    single = load_scene("mini_predictive")
    names = [p.name for p in phase_table(single)]
    assert names == ["seated", "calibrated", "step_01.undrained"] + [
        f"step_01.stage_{i:03d}" for i in range(1, len(single.dissipation.times_s) + 1)]


@pytest.mark.parametrize("override, words", [
    ("water.model=springs", ["load.schedule_pa needs water.model = \"pressure\"", "lost its stiffness",
                             "would not load its water"]),
    ("load.schedule_pa=[2e4,-4e4]", ["load.schedule_pa", "greater than 0"]),
    ("load.schedule_pa=[2e4,0]", ["load.schedule_pa", "greater than 0"]),
    ("load.schedule_pa=[2e4,2e4]", ["load.schedule_pa[1]", "repeats"]),
    ("load.schedule_pa=[1e4]", ["load.schedule_pa[0]", "repeats"]),  # the seating stress
    ("load.schedule_pa=[]", ["load.schedule_pa"]),
    ("dissipation.mode=terzaghi", ["load.schedule_pa needs dissipation.mode = \"darcy\""]),
    ("dissipation.times_s=[10,20]", ["dissipation.times_s is not used with load.schedule_pa"]),
    ("load.step_final_degree=0.95", ["load.step_final_degree"]),
    ("load.step_stages=3", ["load.step_stages"]),
])
def test_bad_schedules_name_the_key(override, words):
    with pytest.raises(SceneError) as err:
        load_scene("mini_oedometer_lattice", [override])
    for w in words:
        assert w in str(err.value)


def test_hertz_needs_the_field_and_a_scene_needs_times_or_a_schedule(tmp_path):
    text = (DECKS / "mini_predictive.toml").read_text()
    contact = 'law = "hertz"\nyoungs_modulus_pa = 1e9\npoisson_ratio = 0.25\nfriction = 0.5\n\n'
    start, end = text.index("[contact]") + len("[contact]\n"), text.index("[load]")
    deck = tmp_path / "hertz_springs.toml"
    deck.write_text(text[:start] + contact + text[end:])
    load_scene(deck)  # the field: fine
    with pytest.raises(SceneError, match="contact.law = \"hertz\" needs water.model = \"pressure\""):
        load_scene(deck, ["water.model=springs", "dissipation.mode=terzaghi"])
    deck = tmp_path / "no_times.toml"
    deck.write_text("\n".join(line for line in text.splitlines() if not line.startswith("times_s")))
    with pytest.raises(SceneError, match="dissipation.times_s: missing value"):
        load_scene(deck)


# --- end to end -------------------------------------------------------------------------------

def run(tmp_path_factory, scene, *sets, env=None):
    out = tmp_path_factory.mktemp(scene)
    args = [sys.executable, str(ROOT / "run.py"), scene, "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    r = subprocess.run(args, capture_output=True, text=True, timeout=1800, env=env)
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="module")
def lattice(tmp_path_factory):
    out = run(tmp_path_factory, "mini_oedometer_lattice")
    return out, load_scene("mini_oedometer_lattice")


def lattice_reference(out, scene, k: int):
    """The step's settlement by an independent finite-volume solver (tests/reference.py) of the
    same discretisation: the chain's storage assembled contact by contact, the step's layers at
    its undrained state, its increment, theta and times."""
    und = json.loads((out / "state" / f"step_{k:02d}.undrained.json").read_text())["record"]
    _, settlement = lattice_settlement(scene, und, und["porosity"], und["sigma_to_pa"] - und["sigma_from_pa"],
                                       und["times_s"])
    return np.asarray(und["times_s"]), settlement


@pytest.mark.slow
def test_lattice_steps_have_one_m_v(lattice):
    out, scene = lattice
    steps = pd.read_csv(out / "steps.csv")
    assert list(steps.columns) == STEPS_COLUMNS
    assert len(steps) == len(scene.load.schedule_pa)
    m_v = steps["m_v_m2_n"].to_numpy()
    assert m_v.max() / m_v.min() - 1 <= 5e-3  # linear and homogeneous: one m_v, the unload step's too
    # and it is the spring chain's closed form (docs/method.md s.3)
    kb, kwall = scene.contact.ball_normal_stiffness_n_m, scene.contact.wall_normal_stiffness_n_m
    nz, d = scene.packing.lattice[2], 2 * scene.packing.radius_m
    closed = ((nz - 1) / (kb / 2) + 2 / (kb * kwall / (kb + kwall))) * d**2 / (nz * d)
    np.testing.assert_allclose(m_v, closed, rtol=5e-3)
    # C_c = -de/dlog10 sigma' of a linear skeleton grows with the stress it starts from
    assert np.all(np.diff(steps["compression_index"].to_numpy()[:3]) > 0)
    assert steps["strain"].iloc[3] < steps["strain"].iloc[2]  # the unload step swells


@pytest.mark.slow
def test_lattice_fits_equal_those_on_the_finite_volume_curve(lattice):
    out, scene = lattice
    steps = pd.read_csv(out / "steps.csv")
    for k, row in enumerate(steps.itertuples(), start=1):
        t, settlement = lattice_reference(out, scene, k)
        dem = pd.read_csv(out / "steps" / f"step_{k:02d}.csv")
        np.testing.assert_allclose(dem["time_s"], t, rtol=1e-9)  # the csv keeps 10 digits
        consolidation = abs(settlement[-1])
        assert np.abs(dem["settlement_m"] - settlement).max() <= 5e-3 * consolidation
        check = pd.read_csv(out / "steps_check.csv").iloc[k - 1]
        sign = 1.0 if check["sigma_to_pa"] > check["sigma_from_pa"] else -1.0
        fits = oe.fit_step(t, settlement, check["drainage_path_m"], sign)
        # the DEM's fits are the finite-volume curve's to 1 %: the constructions' own error is the same
        assert row.c_v_casagrande_m2_s == pytest.approx(fits.casagrande.c_v_m2_s, rel=0.01)
        assert row.c_v_taylor_m2_s == pytest.approx(fits.taylor.c_v_m2_s, rel=0.01)
        # that error, against c_v_input, is the discretisation's (10 layers, 12 steps): a few %
        assert fits.casagrande.c_v_m2_s / row.c_v_input_m2_s == pytest.approx(1, abs=0.04)
        assert fits.taylor.c_v_m2_s / row.c_v_input_m2_s == pytest.approx(1, abs=0.05)
        assert row.t50_s == pytest.approx(cv_fit.T_V_50 * check["drainage_path_m"] ** 2 / row.c_v_casagrande_m2_s)


@pytest.mark.slow
def test_lattice_run_resumes_to_the_same_steps(lattice, tmp_path):
    """Remove the last step's stages and drained end and the report: --resume recomputes them
    from their checkpoints and writes the same steps.csv."""
    out, scene = lattice
    copy = tmp_path / "resumed"
    shutil.copytree(out, copy)
    for path in (copy / "state").glob("step_04.stage_00[5-9]*"):
        path.unlink()
    for path in (copy / "state").glob("step_04.stage_01*"):
        path.unlink()
    for path in (copy / "state").glob("step_04.drained*"):
        path.unlink()
    (copy / "summary.json").unlink()
    r = subprocess.run([sys.executable, str(ROOT / "run.py"), "mini_oedometer_lattice", "--out", str(copy), "--resume"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "step 4 stage 5" in r.stderr and "step 4 stage 4" not in r.stderr
    a, b = pd.read_csv(out / "steps.csv"), pd.read_csv(copy / "steps.csv")
    cols = [c for c in STEPS_COLUMNS if c != "wall_s"]
    pd.testing.assert_frame_equal(a[cols], b[cols])


@pytest.mark.slow
def test_a_schedule_run_is_read_remade_and_diagnosed_as_any_run(lattice, tmp_path):
    """load_run reads steps.csv and every step's records; run.py report re-makes every output
    byte for byte; diagnose gives each step's table against its own undrained state."""
    import porewater

    out, scene = lattice
    results = porewater.load_run(out)
    assert results.steps.equals(pd.read_csv(out / "steps.csv"))
    assert results.record("step_04.drained").sigma_v_pa == 4e4
    assert sorted(results.stages["step"].unique()) == [1, 2, 3, 4]
    outputs = assert_report_remade(out, tmp_path)
    assert {"steps.csv", "steps_check.csv", "compression.png", "steps/step_04.png"} <= {str(p) for p in outputs}
    r = subprocess.run([sys.executable, str(ROOT / "run.py"), "diagnose", str(out), "--out", str(tmp_path / "diag")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    table = pd.read_csv(tmp_path / "diag" / "diagnose.csv")
    assert table.groupby("step").size().tolist() == [scene.load.step_stages] * 4
    # each step's U against its own Eq 42 estimate, as stages.csv has it
    np.testing.assert_allclose(table["U_dem"], results.stages["U_dem"], rtol=1e-12)
    # the lattice's step settles as its layers' pressures predict with the step's own m_v
    assert np.max(np.abs(table["U_dem"] - table["U_pred_uniform"])) < 0.02


@pytest.mark.slow
def test_a_schedule_run_killed_mid_step_resumes_to_the_same_steps(lattice, tmp_path):
    out, _ = lattice
    killed = tmp_path / "killed"
    cmd = [sys.executable, str(ROOT / "run.py"), "mini_oedometer_lattice", "--out", str(killed)]
    kill_after(cmd, killed / "state" / "step_02.stage_003.json")
    r = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "step 2 undrained: resumed from its checkpoint" in r.stderr
    cols = [c for c in STEPS_COLUMNS if c != "wall_s"]
    pd.testing.assert_frame_equal(pd.read_csv(out / "steps.csv")[cols], pd.read_csv(killed / "steps.csv")[cols])


@pytest.fixture(scope="module")
def hertz(tmp_path_factory, packing_cache_dir):
    import os
    env = {**os.environ, "POREWATER_CACHE": str(packing_cache_dir)}
    out = run(tmp_path_factory, "mini_oedometer_test", env=env)
    return out, load_scene("mini_oedometer_test")


@pytest.mark.slow
def test_hertz_m_v_falls_with_stress_and_the_unload_step_is_stiffer(hertz):
    out, scene = hertz
    steps = pd.read_csv(out / "steps.csv")
    loading = steps[np.diff(np.r_[scene.load.seating_stress_pa, steps["sigma_v_pa"]]) > 0]
    unloading = steps[np.diff(np.r_[scene.load.seating_stress_pa, steps["sigma_v_pa"]]) < 0]
    assert len(loading) == 3 and len(unloading) == 1
    assert np.all(np.diff(loading["m_v_m2_n"]) < 0)  # m_v falls with sigma'
    assert np.all(unloading["m_v_m2_n"].to_numpy()[:, None] < loading["m_v_m2_n"].to_numpy()[None, :])
    assert np.all(np.diff(steps["void_ratio"].to_numpy()[:3]) < 0) and steps["void_ratio"].iloc[3] > steps["void_ratio"].iloc[2]
    check = pd.read_csv(out / "steps_check.csv")
    assert check["rattlers_unbanded"].iloc[0] > 0  # a random packing has rattlers, left out of the bands
    assert np.all(check["max_overlap_m"] < check["reference_overlap_m"])  # the time step's overlap was not passed


@pytest.mark.slow
def test_hertz_fitted_cv_within_15_percent_of_the_input(hertz):
    out, _ = hertz
    steps = pd.read_csv(out / "steps.csv")
    for name in ("casagrande", "taylor"):
        ratio = steps[f"c_v_{name}_m2_s"] / steps["c_v_input_m2_s"]
        assert ratio.notna().all(), pd.read_csv(out / "steps_check.csv")[f"{name}_note"].tolist()
        assert np.all(np.abs(ratio - 1) <= 0.15), ratio.tolist()


@pytest.fixture(scope="module")
def hertz_grid(tmp_path_factory, packing_cache_dir):
    import os
    env = {**os.environ, "POREWATER_CACHE": str(packing_cache_dir)}
    out = run(tmp_path_factory, "mini_oedometer_test", "fluid.grid_cells=[1,1,6]", env=env)
    return out, load_scene("mini_oedometer_test", ["fluid.grid_cells=[1,1,6]"])


@pytest.mark.slow
def test_the_grid_reads_every_step(hertz_grid):
    """The schedule on the grid's field (docs/method.md s.12): every step's balance closes but at
    most one stage's, both constructions read every step within 15 % of its c_v_input, and each
    loading step follows its own grid's linear model (its secant m_v M) within 3 % of its
    consolidation (the unload within 6 %)."""
    out, scene = hertz_grid
    steps = pd.read_csv(out / "steps.csv")
    check = pd.read_csv(out / "steps_check.csv")
    assert len(steps) == 4 and check["balance_stalled"].sum() <= 1
    for name in ("casagrande", "taylor"):
        ratio = steps[f"c_v_{name}_m2_s"] / steps["c_v_input_m2_s"]
        assert ratio.notna().all() and np.all(np.abs(ratio - 1) <= 0.15), ratio.tolist()
    assert np.all(check["settlement_fv_max_error"].iloc[:3] <= 0.03)
    assert check["settlement_fv_max_error"].iloc[3] <= 0.06
    assert steps["void_ratio"].iloc[3] > steps["void_ratio"].iloc[2]  # the unload swells
    field = pd.read_csv(out / "field.csv")
    assert list(field.columns[:8]) == ["step", "stage", "time_s", "node", "x_m", "y_m", "z_m", "p_pa"]
    assert field.groupby("step")["stage"].nunique().tolist() == [13] * 4  # the undrained state and 12 stages
    assert (out / "field" / "step_04" / "stage_012.vtk").exists()
