"""mini_mandel end to end (docs/method.md s.12): the undrained loading's one uniform pressure is the
state the consolidation starts from, so the centre pressure rises from it as Mandel's solution
says, not by the release of the node-by-node residuals the uniform pressure leaves (which drove
the centre 24 % above the undrained pressure in the first stage, at T = 0.007, where Mandel's rise
is 4 %). Checked against the closed form with the run's own undrained pressure, so that the
skeleton's anisotropy (the isotropic p0 from E and nu, docs/validation.md, the grid) does not enter."""
import json
import subprocess
import sys

import pandas as pd
import pytest

from porewater.scene import DECKS
from postproc import mandel

pytestmark = pytest.mark.slow  # an end-to-end run (400 spheres, seconds)
ROOT = DECKS.parent


@pytest.fixture(scope="module")
def run(tmp_path_factory, packing_cache_dir):
    out = tmp_path_factory.mktemp("mini_mandel")
    r = subprocess.run([sys.executable, str(ROOT / "run.py"), "mini_mandel", "--out", str(out), "--set",
                        "output.dump=false"], capture_output=True, text=True, timeout=900,
                       env={**__import__("os").environ, "POREWATER_CACHE": str(packing_cache_dir)})
    assert r.returncode == 0, r.stderr
    return {"summary": json.loads((out / "summary.json").read_text()), "stages": pd.read_csv(out / "stages.csv")}


def test_the_first_stage_starts_from_the_uniform_undrained_pressure(run):
    s, stages = run["summary"], run["stages"]
    m = s["mandel"]
    first = stages.iloc[0]
    rise = first["p_center_pa"] / s["mandel_p0_dem_pa"]
    expected = mandel.centre_pressure_ratio(first["time_factor_mandel"], m["nu"], m["nu_u"])
    assert abs(rise - expected) <= 0.1, (rise, expected)


def test_the_centre_rises_above_the_undrained_pressure_as_mandel_says(run):
    s = run["summary"]
    assert s["mandel_peak_over_undrained"] > 1.0
    assert abs(s["mandel_peak_over_undrained"] - s["mandel"]["peak_ratio"]) <= 0.1, s["mandel_peak_over_undrained"]


@pytest.fixture(scope="module")
def lattice_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("mini_mandel_lattice")
    r = subprocess.run([sys.executable, str(ROOT / "run.py"), "mini_mandel_lattice", "--out", str(out), "--set",
                        "output.dump=false"], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    return {"summary": json.loads((out / "summary.json").read_text()), "stages": pd.read_csv(out / "stages.csv"),
            "calibration": json.loads((out / "calibration.json").read_text())}


def test_the_lattice_is_an_elastic_skeleton_with_no_poisson_effect(lattice_run):
    """A lattice aligned with Mandel's axes slips nowhere (u_x depends on x, u_z on z only): nu = 0."""
    assert abs(lattice_run["calibration"]["poisson_ratio"]) < 0.01


def test_on_an_elastic_skeleton_the_coupling_is_mandels(lattice_run):
    """The issue's checks on the elastic lattice, against the closed form written out here: p0 =
    B (1 + nu_u) d_sigma / 3 with nu_u = (3 nu + B (1 - 2 nu)) / (3 - B (1 - 2 nu)) (incompressible
    grains), the centre pressure at every stage, the Mandel-Cryer peak, the plates' settlement."""
    s, stages, cal = lattice_run["summary"], lattice_run["stages"], lattice_run["calibration"]
    nu, b = cal["poisson_ratio"], cal["b_value"]
    nu_u = (3 * nu + b * (1 - 2 * nu)) / (3 - b * (1 - 2 * nu))
    d_sigma = 3.0e4  # decks/mini_mandel_lattice.toml
    p0 = b * (1 + nu_u) * d_sigma / 3
    assert abs(s["mandel_p0_dem_pa"] / p0 - 1) <= 0.03
    analytic = p0 * mandel.centre_pressure_ratio(stages["time_factor_mandel"].to_numpy(), nu, nu_u)
    assert (abs(stages["p_center_pa"] - analytic) / p0).max() <= 0.05  # 3.9 % measured (11 cells)
    peak, _ = mandel.mandel_cryer_peak(nu, nu_u)
    assert peak > 1.14  # nu = 0: the largest rise, 15.5 %
    assert s["mandel_peak_over_undrained"] == pytest.approx(peak, abs=0.03)
    assert s["mandel_settlement_max_error"] <= 0.06  # 4.4 % measured


def test_the_skeletons_own_compliances_explain_the_random_packings_p0(run):
    """mini_mandel's fabric is anisotropic (c / 2a = 1.08): Mandel's solution with its measured
    plane-strain compliances (postproc/mandel_orthotropic.py) gives its p0 within 3 % (1.3 %
    measured) where the isotropic closed form from E and nu misses by 6.9 %, and follows its centre
    pressure closer than the isotropic one (5.7 % against 12.2 % of p0)."""
    s = run["summary"]
    assert s["mandel_orthotropic_p0_error"] <= 0.03 < s["mandel_p0_error"]
    assert s["mandel_orthotropic_centre_max_error"] < 0.6 * s["mandel_centre_max_error"]


def test_the_lattices_compliances_are_reciprocal(lattice_run):
    """An elastic skeleton: a uniform pore pressure's vertical strain is a13 + a33 (0.5 % measured
    on mandel_lattice; 12 % on mandel's random packing)."""
    assert abs(lattice_run["calibration"]["compliance_reciprocity_error"]) < 0.02
    assert lattice_run["summary"]["mandel_orthotropic_p0_error"] <= 0.03
