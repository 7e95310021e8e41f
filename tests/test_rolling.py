"""Rolling resistance (contact.rolling_friction, docs/method.md s.11): LAMMPS's pair granular
with rolling sds in the scenes' runs. Its two-sphere laws and the wheel's history defect are
tests/test_rolling_history.py's; here: the default k_roll and the time step against closed forms
written here, the keys' bad input, and in a run the pair's coefficients, the rolling resistance
raising the drained strength, and a kill and resume that ends where the uninterrupted run did
(the rolling history adopted from the checkpoint)."""
import math
import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from porewater import contacts
from interrupt import kill_after
from porewater.scene import DECKS, SceneError, load_scene
from postproc.geometry import grain_mass

ROOT = DECKS.parent
ROLLING = "contact.rolling_friction=0.3"


def test_the_default_rolling_stiffness_is_mindlins_at_the_typical_force():
    """k_roll = 8 G* sqrt(R* delta) with F = p'_0 d^2 = (4/3) E* sqrt(R*) delta^(3/2) (Mindlin, Hertz)."""
    scene = load_scene("mini_triaxial_drained", [ROLLING])
    c, r = scene.contact, float(max(scene.packing.radii()))
    e_star = c.youngs_modulus_pa / (2 * (1 - c.poisson_ratio**2))
    g_star = c.youngs_modulus_pa / (2 * (1 + c.poisson_ratio)) / (2 * (2 - c.poisson_ratio))
    force = scene.shear.confining_pa * (2 * r) ** 2
    delta = (force / (4 / 3 * e_star * math.sqrt(r / 2))) ** (2 / 3)
    assert contacts.of_scene(scene).rolling_stiffness_n_m == pytest.approx(8 * g_star * math.sqrt(r / 2 * delta),
                                                                          rel=1e-12)
    given = load_scene("mini_triaxial_drained", [ROLLING, "contact.rolling_stiffness=2.5e5"])
    assert contacts.of_scene(given).rolling_stiffness_n_m == 2.5e5
    assert contacts.of_scene(load_scene("mini_triaxial_drained")).rolling_stiffness_n_m == 0.0


@pytest.mark.parametrize("k_roll_over_k_t", [0.5, 20.0, 200.0])
def test_the_time_step_holds_the_two_spheres_counter_rotation(k_roll_over_k_t):
    """The stable step's 1/omega over the two spheres' modes: the stiffness matrix of their
    rotations under the rolling spring (torque k_roll R*^2 (theta_1 - theta_2)), their inertia
    2/5 m R^2, its largest generalised eigenvalue beside the normal and sliding modes."""
    scene = load_scene("mini_triaxial_drained", [ROLLING])
    k = contacts.of_scene(scene)
    r = float(max(scene.packing.radii()))
    m = grain_mass(float(min(scene.packing.radii())), scene.packing.density_kg_m3)
    k_roll = k_roll_over_k_t * k.tangential_n_m
    rotational = k_roll * (r / 2) ** 2 * np.array([[1.0, -1.0], [-1.0, 1.0]])
    inertia = 0.4 * m * r**2  # solid spheres; R cancels from omega^2
    omega2_rolling = np.linalg.eigvalsh(rotational / inertia).max()
    expected = min(1 / math.sqrt(2 * k.ball_ball_n_m / m), 1 / math.sqrt(k.ball_wall_n_m / m),
                   1 / math.sqrt(7 * k.tangential_n_m / m), 1 / math.sqrt(omega2_rolling))
    got = contacts.critical_timestep(m, k.ball_ball_n_m, k.ball_wall_n_m, k.tangential_n_m, k_roll)
    assert got == pytest.approx(expected, rel=1e-12)
    if k_roll_over_k_t > 10:  # the rolling mode is the stiffest here
        assert got < contacts.critical_timestep(m, k.ball_ball_n_m, k.ball_wall_n_m, k.tangential_n_m)


@pytest.mark.parametrize("sets, words", [
    (["contact.rolling_stiffness=1e5"], "contact.rolling_friction > 0"),
    (["contact.rolling_friction=-0.1"], "rolling_friction"),
])
def test_bad_rolling_input_names_the_key(sets, words):
    with pytest.raises(SceneError, match=re.escape(words)):
        load_scene("mini_triaxial_drained", sets)


def test_a_linear_contact_has_no_rolling_resistance():
    with pytest.raises(SceneError, match="does not use contact.rolling_friction"):
        load_scene("mini_oedometer_lattice", [ROLLING])


def _command(out, *sets):
    cmd = [sys.executable, str(ROOT / "run.py"), "mini_triaxial_drained", "--out", str(out)]
    for s in sets:
        cmd += ["--set", s]
    return cmd


@pytest.fixture(scope="module")
def rolling(tmp_path_factory):
    out = tmp_path_factory.mktemp("rolling")
    r = subprocess.run(_command(out, ROLLING), capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    return {"out": out, "shear": pd.read_csv(out / "shear.csv"), "scene": load_scene("mini_triaxial_drained", [ROLLING])}


@pytest.mark.lammps
@pytest.mark.slow
def test_the_run_uses_pair_granular_with_the_scenes_rolling_spring(rolling):
    log = (rolling["out"] / "lammps.log").read_text()
    k_roll = contacts.of_scene(rolling["scene"]).rolling_stiffness_n_m
    lines = re.findall(r"^pair_coeff\s+\* \* hertz/material (.*)$", log, flags=re.M)
    assert lines, "no pair granular in the log"
    words = lines[-1].split()
    assert words[words.index("sds") + 1:words.index("sds") + 4] == [f"{k_roll!r}", "0.0", "0.3"]
    assert re.search(r"^newton\s+off", log, flags=re.M) and re.search(r"^atom_modify sort 0 0.0", log, flags=re.M)


@pytest.mark.lammps
@pytest.mark.slow
def test_rolling_resistance_raises_the_drained_strength(rolling, tmp_path):
    """The same sample sheared drained with and without rolling resistance: the stress ratio at
    2 % axial strain rises (the spheres roll less; docs/method.md s.11 tabulates M against mu_roll)."""
    r = subprocess.run(_command(tmp_path / "sliding"), capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    sliding = pd.read_csv(tmp_path / "sliding" / "shear.csv")

    def ratio_at(frame, strain):
        return float(np.interp(strain, frame["axial_strain"], frame["q_pa"] / frame["p_eff_pa"]))

    assert ratio_at(rolling["shear"], 0.02) > 1.2 * ratio_at(sliding, 0.02)


@pytest.mark.lammps
@pytest.mark.slow
def test_a_rolling_run_killed_while_shearing_resumes_to_the_uninterrupted_one(rolling, tmp_path):
    """SIGKILL once the first shear segment is recorded, then --resume: the rolling springs come
    back from the checkpoint (adopt_contact_history on pair granular's history), so the records
    are the uninterrupted run's."""
    out = tmp_path / "killed"
    cmd = _command(out, ROLLING)
    kill_after(cmd, out / "state" / "step_01.shear_001.json")
    assert not (out / "state" / "step_01.shear_002.json").exists(), "killed too late: segment 2 had ended"
    r = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    resumed = pd.read_csv(out / "shear.csv")
    expected = rolling["shear"]
    assert resumed["dem_steps"].tolist() == expected["dem_steps"].tolist()
    q_scale = float(expected["q_pa"].abs().max())
    np.testing.assert_allclose(resumed["q_pa"], expected["q_pa"], rtol=0, atol=1e-6 * q_scale)
    np.testing.assert_allclose(resumed["volumetric_strain"], expected["volumetric_strain"], rtol=0, atol=1e-9)
