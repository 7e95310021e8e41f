"""fix water/pressure, the layered pore-pressure field (docs/method.md s.7): band forces and wall
loads against numpy on an irregular packing (newton on/off, 1 and 2 ranks); the field is
internal; on a frictionless simple-cubic column the DEM equals the spring chain; the
pressures and bands survive a restart; and its errors."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from porewater.engine import CRITERION, VECTOR, Engine, EngineError
from reference import jittered_packing, pressure_field
from small import K_BALL, K_WALL, RADIUS, criterion, styles, system

pytestmark = pytest.mark.lammps  # builds LAMMPS systems: needs the plugin

HERE = Path(__file__).resolve().parent
MPIRUN = Path(sys.executable).parent / "mpirun"
K_BW = K_BALL * K_WALL / (K_BALL + K_WALL)


def block(vector, name):
    """The six per-wall entries of fix oedometer's vector (0-based list of all entries)."""
    return np.array(vector[VECTOR[name] - 1: VECTOR[name] + 5])


def field_vector(e, layers):
    return np.array([e.lmp.numpy.extract_fix("pressure", 0, 1, i) for i in range(3 * layers)])


# --- 1, 2: an irregular packing against numpy -------------------------------------------
@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """pressure_script.py on (ranks, newton) = (1, on), (2, on), (1, off), (2, off)."""
    tmp = tmp_path_factory.mktemp("pressure")
    out = {}
    for newton in ("on", "off"):
        for ranks in (1, 2):
            path = tmp / f"np{ranks}_{newton}.json"
            r = subprocess.run([str(MPIRUN), "-np", str(ranks), sys.executable, str(HERE / "pressure_script.py"),
                                str(path), newton], capture_output=True, text=True, timeout=300)
            assert r.returncode == 0, r.stderr + r.stdout
            out[ranks, newton] = json.loads(path.read_text())
    return out


def reference_of(run):
    w = run["with"]
    walls = block(w["walls"], "POSITION")
    return walls, pressure_field(np.array(w["x"]), np.array(run["x0"]), np.array(run["radius"]), walls,
                                 run["walls0"], run["pressures"])


def body_force(run):
    """The field's force on each atom: the forces with the pressures less those without."""
    return np.array(run["with"]["f"]) - np.array(run["without"]["f"])


@pytest.mark.parametrize("key", [(1, "on"), (2, "on"), (1, "off"), (2, "off")])
def test_band_forces_and_wall_loads_match_numpy(runs, key):
    run = runs[key]
    assert run["ranks"] == key[0]
    if key[0] == 2:
        assert 0 < run["nlocal_rank0"] < 125  # the ranks really split the packing
    walls, (force, loads, boundaries, member) = reference_of(run)
    assert np.abs(walls - run["walls0"]).max() > 1e-4  # the walls moved since activation
    assert (member.sum(axis=1) == 2).sum() > 5  # some grains sit in two bands
    assert member.sum(axis=0).min() > 10
    p = np.array(run["pressures"])
    area = (walls[1] - walls[0]) * (walls[3] - walls[2])
    scale = np.abs(force).max()
    body = body_force(run)
    np.testing.assert_allclose(body, force, rtol=0, atol=1e-12 * scale)
    # each band carries A (p_L+1 - p_L): LAMMPS's forces as V_i sum_k member_ik c_k, c_k
    # each band's force per grain volume (least squares), times the band's volume
    volume = 4.0 / 3.0 * np.pi * np.array(run["radius"]) ** 3
    density, *_ = np.linalg.lstsq(member * volume[:, None], body[:, 2], rcond=None)
    np.testing.assert_allclose(density * (member * volume[:, None]).sum(axis=0), area * np.diff(p), rtol=1e-12)
    water = block(run["with"]["walls"], "WATER_FORCE")
    np.testing.assert_allclose(water, loads, rtol=1e-12)
    assert np.all(block(run["without"]["walls"], "WATER_FORCE") == 0.0)
    # the walls' forces and stresses include the water load
    total = block(run["with"]["walls"], "FORCE") - block(run["without"]["walls"], "FORCE")
    np.testing.assert_allclose(total, loads, rtol=1e-12, atol=1e-12 * loads.max())
    stress = block(run["with"]["walls"], "STRESS") - block(run["without"]["walls"], "STRESS")
    areas = [(walls[3] - walls[2]) * (walls[5] - walls[4])] * 2 + \
            [(walls[1] - walls[0]) * (walls[5] - walls[4])] * 2 + [area] * 2
    np.testing.assert_allclose(stress, loads / areas, rtol=1e-11)
    # the unbalanced force counts the body forces (in f before the equilibrium check reads
    # it); its denominator stays the mean wall CONTACT force
    w = run["with"]["walls"]
    contact = (block(w, "FORCE") - block(w, "WATER_FORCE")).sum() / w[VECTOR["CONTACTS"] - 1]
    mean_net = np.linalg.norm(np.array(run["with"]["f"]), axis=1).mean()
    assert run["with"]["criterion"][CRITERION["UNBALANCED"] - 1] == pytest.approx(mean_net / contact, rel=1e-12)
    # the field's vector: boundaries, band counts, pressures
    n = len(p)
    vector = np.array(run["with"]["field"])
    np.testing.assert_allclose(vector[: n + 1], boundaries, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(vector[n + 1: 2 * n], member.sum(axis=0))
    np.testing.assert_array_equal(vector[2 * n:], p)


@pytest.mark.parametrize("key", [(1, "on"), (2, "on")])
def test_a_zero_field_measures_its_interfaces_at_the_end_of_a_run(runs, key):
    """With every pressure zero the per-step pass over the grains is skipped and the interfaces
    are measured at the run's end: they are where the grains ended, as numpy finds them."""
    run = runs[key]
    dry = run["dry"]
    walls = block(dry["walls"], "POSITION")
    *_, boundaries, _ = pressure_field(np.array(dry["x"]), np.array(run["x0"]), np.array(run["radius"]), walls,
                                       run["walls0"], [0.0] * len(run["pressures"]))
    n = len(run["pressures"])
    moved = np.abs(np.array(dry["field"])[1:n] - np.array(run["without"]["field"])[1:n]).max()
    assert moved > 1e-9  # the run moved the interfaces
    np.testing.assert_allclose(np.array(dry["field"])[1:n], boundaries[1:n], rtol=0, atol=1e-15)


def test_the_field_is_internal(runs):
    """Top wall + bottom wall + band forces balance: the field pushes on nothing outside."""
    for run in runs.values():
        body = body_force(run)
        water = block(run["with"]["walls"], "WATER_FORCE")
        p_area = water[5]
        assert abs(water[5] - water[4] + body[:, 2].sum()) <= 1e-13 * p_area
        assert np.abs(body[:, :2]).max() == 0.0  # no horizontal force on any grain
        assert water[0] == water[1] and water[2] == water[3]  # opposite lateral walls balance


@pytest.mark.parametrize("newton", ["on", "off"])
def test_two_ranks_equal_serial(runs, newton):
    one, two = body_force(runs[1, newton]), body_force(runs[2, newton])
    np.testing.assert_allclose(two, one, rtol=0, atol=1e-13 * np.abs(one).max())
    np.testing.assert_allclose(runs[2, newton]["with"]["field"], runs[1, newton]["with"]["field"], rtol=1e-14)
    np.testing.assert_allclose(block(runs[2, newton]["with"]["walls"], "WATER_FORCE"),
                               block(runs[1, newton]["with"]["walls"], "WATER_FORCE"), rtol=1e-14)


# --- 3: the simple-cubic column is the spring chain ---------------------------------------
SEAT, LOAD = 1.0e4, 1.1e5  # Pa: seating on all walls, then the total stress on the top wall


def lattice_column(shape, layers, pressures):
    """Frictionless simple-cubic lattice between the walls: seat at 10 kPa, activate, fix the
    lateral walls, servo the top to LOAD with the layer pressures, to a tight equilibrium."""
    nx, ny, nz = shape
    d = 2 * RADIUS
    grid = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1).reshape(-1, 3)
    e = system((grid + 0.5) * d, walls=(0.0, nx * d, 0.0, ny * d, 0.0, nz * d), friction=0.0, box=0.03,
               pressure_layers=layers)
    e.fragment("integrate", damping=0.7)
    criterion(e, 1e-11, 1e-11)
    e.command(f"fix_modify walls servo all {SEAT}", "fix_modify walls fixed zlo", "fix_modify walls vmax 0.01",
              "timestep 5e-6")
    e.run_to_equilibrium("seat", 100000)
    seated = {"x": e.gather("x", 3), "walls": e.walls()}
    e.command("activate_water", "fix_modify walls fixed all", f"fix_modify walls servo zhi {LOAD}",
              "fix_modify pressure pressure " + " ".join(repr(p) for p in pressures))
    e.run_to_equilibrium("load", 100000)
    return e, grid, seated


def contacts(x, walls):
    """Every contact force from the positions (frictionless Hooke): ball-ball (i, j, F) and
    ball-wall (i, wall, F)."""
    balls, wall_contacts = [], []
    for i in range(len(x)):
        for j in range(i + 1, len(x)):
            overlap = 2 * RADIUS - np.linalg.norm(x[i] - x[j])
            if overlap > 0:
                balls.append((i, j, 0.5 * K_BALL * overlap))
        for w in range(6):
            overlap = RADIUS - (1 if w % 2 == 0 else -1) * (x[i, w // 2] - walls[w])
            if overlap > 0:
                wall_contacts.append((i, w, K_BW * overlap))
    return balls, wall_contacts


@pytest.mark.parametrize("shape, layers, pressures", [((2, 2, 4), 4, [2.0e4, 5.0e4, 7.0e4, 9.0e4]),
                                                      ((3, 3, 6), 3, [3.0e4, 8.5e4, 6.0e4])],
                         ids=["one-row-layers", "two-row-layers"])
def test_lattice_column_is_the_spring_chain(shape, layers, pressures):
    nx, ny, nz = shape
    e, grid, seated = lattice_column(shape, layers, pressures)
    p = np.array(pressures)
    x, w = e.gather("x", 3), e.walls()
    walls = w["position_m"]
    row = nz - 1 - grid[:, 2]  # 0 on top
    layer_of_row = np.arange(nz) * layers // nz
    columns = nx * ny
    a = (walls[1] - walls[0]) * (walls[3] - walls[2]) / columns  # each column's share of the area
    # statics of the chain: the contact below row k carries sigma minus the mean of its rows' p
    p_row = p[layer_of_row]
    below = a * (LOAD - 0.5 * (p_row[:-1] + p_row[1:]))  # between rows k and k+1
    top, bottom = a * (LOAD - p[0]), a * (LOAD - p[-1])

    balls, wall_contacts = contacts(x, walls)
    seated_balls, seated_walls = contacts(seated["x"], seated["walls"]["position_m"])
    worst = 0.0
    for (i, j, force), (_, _, force_seated) in zip(balls, seated_balls):
        if grid[i, 2] != grid[j, 2]:  # vertical: rows k and k+1 of a column
            expected = below[min(row[i], row[j])]
        else:  # lateral: untouched by the vertical load
            expected = force_seated
        worst = max(worst, abs(force / expected - 1))
    for (i, wall, force), (_, _, force_seated) in zip(wall_contacts, seated_walls):
        expected = {5: top, 4: bottom}.get(wall, force_seated)
        worst = max(worst, abs(force / expected - 1))
    assert len(balls) == columns * (nz - 1) + nz * ((nx - 1) * ny + nx * (ny - 1))
    assert worst < 1e-10, worst  # measured 2e-11 at this criterion

    # the chain's positions from those forces, from the fixed base up
    z_row = np.empty(nz)
    z_row[-1] = walls[4] + RADIUS - bottom / K_BW
    for k in range(nz - 2, -1, -1):
        z_row[k] = z_row[k + 1] + 2 * RADIUS - below[k] / (0.5 * K_BALL)
    zhi = z_row[0] + RADIUS - top / K_BW
    assert walls[4] == 0.0 and abs(walls[5] - zhi) < 1e-12 * RADIUS
    np.testing.assert_allclose(x[:, 2], z_row[row], rtol=0, atol=1e-12 * RADIUS)
    assert abs(w["stress_pa"][5] / LOAD - 1) < 1e-11

    # the interfaces: activation plane plus the mean displacement of the two rows beside it
    vector = field_vector(e, layers)
    boundaries = vector[: layers + 1]
    x0 = seated["x"]
    z0_row = np.array([x0[row == k, 2].mean() for k in range(nz)])
    walls0 = seated["walls"]["position_m"]
    per_layer = nz // layers
    planes = walls0[5] - (walls0[5] - walls0[4]) * np.arange(1, layers) / layers
    above, under = per_layer * np.arange(1, layers) - 1, per_layer * np.arange(1, layers)
    shift = 0.5 * ((z_row - z0_row)[above] + (z_row - z0_row)[under])
    np.testing.assert_allclose(boundaries[1:-1], planes + shift, rtol=0, atol=1e-12 * RADIUS)
    # ... which is the mid-point of those rows, up to the seating's offset of the planes
    offset = planes - 0.5 * (z0_row[above] + z0_row[under])
    assert np.abs(offset).max() < 1e-4 * RADIUS
    np.testing.assert_allclose(boundaries[1:-1] - 0.5 * (z_row[above] + z_row[under]), offset, rtol=0,
                               atol=1e-12 * RADIUS)
    np.testing.assert_array_equal(vector[layers + 1: 2 * layers], 2 * columns)  # the two rows beside each
    assert boundaries[0] == walls[5] and boundaries[-1] == walls[4]
    assert -np.diff(boundaries).sum() == pytest.approx(walls[5] - walls[4], rel=1e-14)
    assert np.all(np.diff(boundaries) < 0)


# --- 4: restart ---------------------------------------------------------------------------
def irregular(layers=3, pressures=(2.0e4, 5.0e4, 4.0e4)):
    """A frictional irregular packing, activated, loaded a little, with layer pressures."""
    n_side = 4
    span = n_side * 2 * RADIUS * 0.995
    x = jittered_packing(n_side, RADIUS, jitter=0.05, seed=4)
    walls = (0.2 * RADIUS, span - 0.2 * RADIUS) * 3
    e = system(x, walls=walls, box=0.03, pressure_layers=layers)
    e.command("run 0", "activate_water", "fix_modify walls servo zhi 5e5", "fix_modify walls vmax 5", "run 200",
              "fix_modify pressure pressure " + " ".join(repr(p) for p in pressures))
    return e, walls


def test_restart_keeps_pressures_and_bands(tmp_path):
    layers = 3
    e, walls = irregular(layers)
    e.command("run 50")  # shear the contacts with the field on
    e.command("run 0")
    before = {"f": e.gather("f", 3), "field": field_vector(e, layers), "walls": e.walls()}
    assert np.all(before["field"][layers + 1: 2 * layers] > 0)
    e.command(f"write_restart {tmp_path / 'field.restart'}", "clear", "units si", "atom_style sphere",
              "newton on", f"read_restart {tmp_path / 'field.restart'}", "comm_modify vel yes")
    styles(e, walls, pressure_layers=layers)
    e.command("adopt_contact_history", "run 0")
    after = {"f": e.gather("f", 3), "field": field_vector(e, layers), "walls": e.walls()}
    np.testing.assert_array_equal(after["field"][2 * layers:], [2.0e4, 5.0e4, 4.0e4])  # the pressures
    np.testing.assert_array_equal(after["field"][layers + 1: 2 * layers], before["field"][layers + 1: 2 * layers])
    np.testing.assert_allclose(after["field"], before["field"], rtol=1e-14)
    np.testing.assert_allclose(after["f"], before["f"], rtol=0, atol=1e-12 * np.abs(before["f"]).max())
    for key in ("force_n", "stress_pa"):
        np.testing.assert_allclose(after["walls"][key], before["walls"][key], rtol=1e-12)


# --- 5: errors ----------------------------------------------------------------------------
def two_balls(**kwargs):
    return system([(0.0, 0.0, -2 * RADIUS), (0.0, 0.0, 2 * RADIUS)], **kwargs)


def test_pressure_count_must_equal_the_layers():
    e = two_balls(pressure_layers=3)
    e.command("activate_water")
    with pytest.raises(EngineError, match="pressure needs 3 values .* got 2"):
        e.command("fix_modify pressure pressure 1e4 2e4")


def test_no_pressure_before_activation():
    e = two_balls(pressure_layers=2)
    with pytest.raises(EngineError, match="never activated .*activate_water"):
        e.command("fix_modify pressure pressure 0.0 1e4")
    e.command("fix_modify pressure pressure 0.0 0.0", "run 0")  # zero is no pressure


def test_no_pressure_before_activation_when_set_before_the_walls():
    """fix_modify before the walls exist cannot check: the run's init does."""
    e = Engine()
    e.fragment("system", newton="on", box_lo_x=-0.02, box_hi_x=0.02, box_lo_y=-0.02, box_hi_y=0.02,
               box_lo_z=-0.02, box_hi_z=0.02)
    e.command("create_atoms 1 single 0 0 0", f"set atom 1 diameter {2 * RADIUS} density 2650")
    e.fragment("water_properties")
    e.fragment("contacts", water_state="", kn_contact=0.5 * K_BALL, kt_contact=0.5 * K_BALL, friction=0.5,
               skin_m=0.2 * RADIUS)
    e.fragment("pressure", layers=1)
    e.command("fix_modify pressure pressure 1e4")
    e.fragment("walls", xlo=-0.01, xhi=0.01, ylo=-0.01, yhi=0.01, zlo=-0.01, zhi=0.01, kn_contact=K_BW,
               wall_water="rigid", gain=0.5, vmax=0.1, servo_tolerance=1e-4, check_every=25)
    with pytest.raises(EngineError, match="never activated"):
        e.command("run 0")


def test_missing_or_misplaced_walls():
    e = two_balls()
    e.command("fix field all water/pressure walls nosuch layers 2")
    with pytest.raises(EngineError, match="walls nosuch is not a fix oedometer"):
        e.command("run 0")
    e.command("unfix field", "fix field all water/pressure walls integrate layers 2")
    with pytest.raises(EngineError, match="walls integrate is not a fix oedometer"):
        e.command("run 0")
    e.command("unfix field", "fix field all water/pressure walls walls layers 2")  # after the walls
    with pytest.raises(EngineError, match="define it before fix oedometer walls"):
        e.command("run 0")
    with pytest.raises(EngineError, match="walls WALLS_ID .* must be given"):
        e.command("fix other all water/pressure layers 2")


def test_one_field_per_walls_fix():
    e = two_balls(pressure_layers=2)
    e.command("unfix walls", "unfix criterion", "fix second all water/pressure walls walls layers 3")
    e.fragment("walls", xlo=-0.01, xhi=0.01, ylo=-0.01, yhi=0.01, zlo=-0.01, zhi=0.01, kn_contact=K_BW,
               wall_water="rigid", gain=0.5, vmax=0.1, servo_tolerance=1e-4, check_every=25)
    with pytest.raises(EngineError, match="loads walls walls already"):
        e.command("run 0")


@pytest.mark.parametrize("layers", ["0", "-1"])
def test_at_least_one_layer(layers):
    e = two_balls()
    with pytest.raises(EngineError, match="layers N must be given and >= 1"):
        e.command(f"fix field all water/pressure walls walls layers {layers}")


def test_an_interface_without_grains_is_an_error():
    """Two balls 4 radii apart around the one interface: nothing can carry its jump."""
    e = two_balls(pressure_layers=2, walls=(-0.01, 0.01, -0.01, 0.01, -3 * RADIUS, 3 * RADIUS))
    e.command("activate_water")
    with pytest.raises(EngineError, match="no grain lies within one radius of interface 1"):
        e.command("run 0")


def test_a_field_comes_back_only_into_its_own_layer_count(tmp_path):
    """A restart that holds a field (pressures set) needs the same layers; a dry one (a packing,
    the seated state) may be layered anew, as every run of a cached packing is."""
    e = two_balls(pressure_layers=1)
    e.command("run 0", f"write_restart {tmp_path / 'dry.restart'}", "activate_water", "fix_modify pressure pressure 5e3",
              "run 0", f"write_restart {tmp_path / 'wet.restart'}")
    for name, ok in (("dry", True), ("wet", False)):
        e.command("clear", "units si", "atom_style sphere", f"read_restart {tmp_path / (name + '.restart')}")
        if ok:
            styles(e, pressure_layers=2)
            assert [e.lmp.numpy.extract_fix("pressure", 0, 1, 2 * 2 + i) for i in range(2)] == [0.0, 0.0]
        else:
            with pytest.raises(EngineError, match="the restart file holds a field of 1 layers, this fix has 2"):
                styles(e, pressure_layers=2)


def test_activation_needs_pair_water_or_the_field():
    e = two_balls()
    e.command(f"pair_style gran/hooke/history {0.5 * K_BALL} {0.5 * K_BALL} 0.0 0.0 0.5 0", "pair_coeff * *")
    with pytest.raises(EngineError, match="needs pair_style gran/hooke/history/water, water .* or a fix water/pressure"):
        e.command("activate_water")
    e = two_balls(pressure_layers=1)
    e.command(f"pair_style gran/hooke/history {0.5 * K_BALL} {0.5 * K_BALL} 0.0 0.0 0.5 0", "pair_coeff * *",
              "uncompute water_stress")  # the springs' measure needs pair water
    e.command("activate_water", "fix_modify pressure pressure 1e4", "run 0")
    assert e.walls()["force_n"][5] == pytest.approx(1e4 * 0.02**2, rel=1e-12)
