"""Scene files: unknown keys, wrong values and --set overrides give messages naming the key."""
import subprocess
import sys

import pytest

from porewater.scene import DECKS, SceneError, load_scene, parse_override

ROOT = DECKS.parent


def test_loose_has_table_values():
    s = load_scene("loose")
    assert s.packing.lattice == (25, 25, 5) and s.n_particles == 3125
    assert s.contact.ball_normal_stiffness_n_m == 1.4e5 and s.contact.wall_normal_stiffness_n_m == 7e5
    assert s.fluid.permeability_m_s == 1e-10 and s.dissipation.layers == 5
    assert len(s.dissipation.times_s) >= 12


def test_set_overrides():
    s = load_scene("loose", ["packing.lattice=[10,10,8]", "fluid.permeability_m_s=3e-10"])
    assert s.packing.lattice == (10, 10, 8)
    assert s.fluid.permeability_m_s == 3e-10
    assert parse_override("contact.wall_water=series") == ("contact.wall_water", "series")


@pytest.mark.parametrize("override, words", [
    ("packing.colour=1", ["packing.colour", "unknown key"]),
    ("fluid.permeability_m_s=-1", ["fluid.permeability_m_s", "greater than 0"]),
    ("contact.ball_normal_stiffness_n_m=0", ["contact.ball_normal_stiffness_n_m"]),
    ("packing.radius_m=0", ["packing.radius_m"]),
    ("dissipation.layers=0", ["dissipation.layers"]),
    ("dissipation.layers=6", ["layers", "exceeds"]),
    ("load.b_value=1.0", ["load.b_value"]),
    ("contact.wall_water=porous", ["contact.wall_water"]),
    ("dissipation.times_s=[10,5]", ["times_s", "increasing"]),
    ("packing.lattice=[5,5]", ["packing.lattice"]),
    ("dem.timestep_safety=2", ["dem.timestep_safety"]),
    ("dissipation.pore_pressure_measure=max", ["pore_pressure_measure"]),
])
def test_bad_values_name_the_key(override, words):
    with pytest.raises(SceneError) as err:
        load_scene("loose", [override])
    for w in words:
        assert w in str(err.value)
    assert "loose.toml" in str(err.value)


@pytest.mark.parametrize("scene, override, words", [
    ("mini_dense", "packing.kind=hexagonal", ["packing", "kind"]),
    ("mini_dense", "packing.n_particles=0", ["packing.n_particles"]),
    ("mini_dense", "packing.porosity_target=0.2", ["packing.porosity_target"]),  # below any sphere packing's
    ("mini_dense", "packing.porosity_tolerance=0", ["packing.porosity_tolerance"]),
    ("mini_dense", "packing.base_m=[0.004,0.02]", ["base_m", "narrower than two particle diameters"]),
    ("mini_dense", "packing.n_particles=8", ["under two diameters"]),
    ("mini_dense", "packing.compaction_friction=0.05", ["exactly one of porosity_target and compaction_friction"]),
    ("mini_dense", "packing.compaction_friction=0.001", ["packing.compaction_friction"]),
    ("mini_dense", "packing.lattice=[5,5,5]", ["packing.lattice", "unknown key"]),
    ("mini_dense", "dissipation.layers=7", ["layers", "exceeds"]),  # 6 rows fit in its height
    ("loose", "load.seating_stress_pa=-1", ["load.seating_stress_pa"]),
    ("loose", "fluid.water_compressibility_m2_n=0", ["fluid.water_compressibility_m2_n"]),
    ("loose", "dissipation.tolerance=1.5", ["dissipation.tolerance"]),
    ("loose", "dissipation.times_s=[]", ["dissipation.times_s"]),
    ("loose", "dem.local_damping=1", ["dem.local_damping"]),
    ("loose", "dem.max_steps=0", ["dem.max_steps"]),
    ("loose", "undrained.tolerance=0.1", ["undrained.tolerance"]),
    ("loose", "packing.radius_m=big", ["packing.radius_m", "number"]),
])
def test_more_bad_values_name_the_key(scene, override, words):
    with pytest.raises(SceneError) as err:
        load_scene(scene, [override])
    for w in words:
        assert w in str(err.value)
    assert f"{scene}.toml" in str(err.value)


def test_missing_section_is_named(tmp_path):
    text = (DECKS / "mini_loose.toml").read_text()
    start = text.index("[fluid]")
    end = text.index("[", start + 1)
    path = tmp_path / "nofluid.toml"
    path.write_text(text[:start] + text[end:])
    with pytest.raises(SceneError) as err:
        load_scene(str(path))
    assert "fluid: missing" in str(err.value) and "nofluid.toml" in str(err.value)


def test_unknown_scene_name():
    with pytest.raises(SceneError, match="no scene named"):
        load_scene("nonexistent")


def test_cli_rejects_bad_key_before_any_dem(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "run.py"), "mini_loose", "--out", str(tmp_path / "x"),
                        "--set", "fluid.colour=1"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "fluid.colour: unknown key" in r.stderr
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
def test_series_wall_water_above_its_cap_stops_with_the_cap(tmp_path):
    """docs/method.md s.1: Eq 18's series form caps the water's share at the walls; for Table 1
    on 5 rows the most B can be is 0.971, below Eq 23's B, so the run must stop and say so."""
    r = subprocess.run([sys.executable, str(ROOT / "run.py"), "mini_loose", "--out", str(tmp_path / "s"),
                        "--set", "contact.wall_water=series"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2
    assert "the most the water can carry" in r.stderr
    cap = float(r.stderr.split("is above ")[1].split(",")[0])
    assert cap == pytest.approx(0.971, abs=1e-3)
    assert not (tmp_path / "s" / "summary.json").exists()


@pytest.mark.slow
def test_fixed_timestep_above_the_stable_limit_is_an_error(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "run.py"), "mini_loose", "--out", str(tmp_path / "t"),
                        "--set", "dem.timestep_s=1e-4"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2
    assert "dem.timestep_s = 0.0001 s is above the stable limit" in r.stderr


def test_compaction_friction_instead_of_a_porosity_target(tmp_path):
    """A random packing gives its compaction friction or its porosity target, never neither,
    and the compaction friction can only reduce the scene's."""
    text = (DECKS / "mini_dense.toml").read_text()
    assert "porosity_target = 0.45" in text
    scene_file = tmp_path / "fixed_mu.toml"
    scene_file.write_text(text.replace("porosity_target = 0.45", "compaction_friction = 0.03"))
    scene = load_scene(str(scene_file))
    assert scene.packing.porosity_target is None and scene.packing.compaction_friction == 0.03
    scene_file.write_text(text.replace("porosity_target = 0.45", ""))
    with pytest.raises(SceneError, match="exactly one of porosity_target and compaction_friction"):
        load_scene(str(scene_file))
    scene_file.write_text(text.replace("porosity_target = 0.45", "compaction_friction = 0.8"))
    with pytest.raises(SceneError, match=r"packing.compaction_friction = 0.8 is above contact.friction = 0.5"):
        load_scene(str(scene_file))


@pytest.mark.parametrize("override, words", [
    ("fluid.drainage=none", ["fluid.drainage", "'top', 'bottom' or 'both'"]),
    ("fluid.permeability_m_s=[1e-10,1e-10]", ["fluid.permeability_m_s", "2 values", "dissipation.layers = 5"]),
    ("dissipation.pore_pressure_measure=mean", ["pore_pressure_measure", "vertical"]),
    ("fluid.permeability_m_s=inf", ["fluid.permeability_m_s", "finite"]),
])
def test_bad_darcy_input_names_the_key(override, words):
    with pytest.raises(SceneError) as err:
        load_scene("mini_predictive", [override])
    for w in words:
        assert w in str(err.value)


def test_a_layered_soil_has_no_terzaghi_mode():
    with pytest.raises(SceneError, match="cannot represent"):
        load_scene("mini_predictive", ["dissipation.mode=terzaghi", "fluid.permeability_m_s=[1e-10,1e-10,1e-10,2e-10,2e-10]"])


@pytest.mark.parametrize("override", ["load.stress_increment_pa=1e12", "packing.radius_m=1e3",
                                      "contact.ball_normal_stiffness_n_m=10"])
def test_loads_that_would_crush_the_contacts_are_refused_before_any_dem(override):
    """The overlap under the full load, sigma d^2 / k, checked against a few per cent of the
    radius: 1.1e5 Pa on r = 1.5 mm, k = 7e4 N/m overlaps 0.94 % (the loose scene, accepted)."""
    with pytest.raises(SceneError) as err:
        load_scene("loose", [override])
    for key in ("load.stress_increment_pa", "packing.radius_m", "contact.ball_normal_stiffness_n_m", "radii"):
        assert key in str(err.value)
    assert load_scene("loose", ["load.stress_increment_pa=3e5"])  # 2.6 % of the radius: a stiff but sane load


def test_a_variant_extends_a_scene_with_what_it_changes(tmp_path):
    """`extends`: the base's tables under the variant's keys, table by table; the variant's own
    name (its file's stem) and description; a chain of variants; a loop refused."""
    (tmp_path / "wet.toml").write_text('extends = "mini_triaxial_drained"\n[shear]\ndrainage = "undrained"\n')
    (tmp_path / "wet_loose.toml").write_text('extends = "wet"\ndescription = "loose"\n[packing]\nporosity_target = 0.47\n')
    base = load_scene("mini_triaxial_drained")
    wet = load_scene(tmp_path / "wet.toml")
    assert wet.name == "wet" and wet.description != base.description
    assert wet.shear.drainage == "undrained" and wet.shear.confining_pa == base.shear.confining_pa
    assert wet.packing == base.packing and wet.contact == base.contact
    loose = load_scene(tmp_path / "wet_loose.toml")
    assert loose.description == "loose" and loose.shear.drainage == "undrained"
    assert loose.packing.porosity_target == 0.47 and loose.packing.n_particles == base.packing.n_particles
    (tmp_path / "a.toml").write_text('extends = "b"\n')
    (tmp_path / "b.toml").write_text('extends = "a"\n')
    with pytest.raises(SceneError, match="loops back"):
        load_scene(tmp_path / "a.toml")


def test_the_triaxial_scenes_are_one_material():
    """The full triaxial scenes differ in preparation and protocol only (issue 21: one material)."""
    names = ["triaxial_drained", "triaxial_drained_loose", "triaxial_undrained", "triaxial_undrained_loose",
             "triaxial_constant_volume", "triaxial_cyclic", "triaxial_cyclic_dense"]
    scenes = [load_scene(n) for n in names]
    assert all(s.contact == scenes[0].contact for s in scenes)
    assert all(s.packing.n_particles >= 3000 and s.shear.confining_pa == 1e5 for s in scenes)
    assert {s.packing.porosity_target for s in scenes} == {0.41, 0.46, 0.50}
