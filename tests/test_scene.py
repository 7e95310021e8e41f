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


def test_unknown_scene_name():
    with pytest.raises(SceneError, match="no scene named"):
        load_scene("nonexistent")


def test_cli_rejects_bad_key_before_any_dem(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "run.py"), "mini_loose", "--out", str(tmp_path / "x"),
                        "--set", "fluid.colour=1"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "fluid.colour: unknown key" in r.stderr
    assert not (tmp_path / "x").exists()


def test_series_wall_water_above_its_cap_stops_with_the_cap(tmp_path):
    """METHOD.md s.1: Eq 18's series form caps the water's share at the walls; for Table 1
    on 5 rows the most B can be is 0.971, below Eq 23's B, so the run must stop and say so."""
    r = subprocess.run([sys.executable, str(ROOT / "run.py"), "mini_loose", "--out", str(tmp_path / "s"),
                        "--set", "contact.wall_water=series"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2
    assert "the most the water can carry" in r.stderr
    cap = float(r.stderr.split("is above ")[1].split(",")[0])
    assert cap == pytest.approx(0.971, abs=1e-3)
    assert not (tmp_path / "s" / "summary.json").exists()


def test_fixed_timestep_above_the_stable_limit_is_an_error(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "run.py"), "mini_loose", "--out", str(tmp_path / "t"),
                        "--set", "dem.timestep_s=1e-4"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2
    assert "dem.timestep_s = 0.0001 s is above the stable limit" in r.stderr
