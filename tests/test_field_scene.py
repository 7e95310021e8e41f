"""The grid field's scene keys and model, LAMMPS-free (docs/method.md s.12): each bad input an error
naming its key before any DEM step; the model's grid (the cells' centres, the drained face's
inset), its mass over the walls' box, the drained face through its half cell, the ties, the
drains on node columns and the per-cell permeability (a file too)."""
import numpy as np
import pytest

from porewater.field import FieldModel, initial_walls
from porewater.field import analytic
from porewater.scene import SceneError, load_scene
from postproc.grid_flow import Flow, conductance

GRID = ["fluid.grid_cells=[1,1,5]"]


@pytest.mark.parametrize("sets, key", [
    (["fluid.grid_cells=[1,1,11]"], "fluid.grid_cells"),  # cells under half a diameter (smoothed)
    (["fluid.grid_cells=[1,1,6]", "fluid.grain_average=false"], "fluid.grid_cells"),  # under a diameter (Q1)
    (["fluid.grid_cells=[4,4,2]", "fluid.drained_faces=[]"], "fluid.drained_faces"),  # the water cannot leave
    (["fluid.grid_cells=[5,5,1]", "fluid.drained_faces=[]", "fluid.drain_xy_m=[[0.1,0.009]]"], "fluid.drain_xy_m"),
    (["fluid.grid_cells=[5,5,1]", "fluid.drained_faces=[]", "fluid.drain_xy_m=[[0.008,0.009]]"], "fluid.drain_xy_m"),
    (["fluid.grid_cells=[5,5,1]", "fluid.drained_faces=[]", "fluid.drain_xy_m=[[0.009,0.009]]",
      "fluid.grid_shape=quadratic"], "fluid.drain_xy_m"),
    (GRID + ["water.model=springs"], "fluid.grid_cells"),
    (GRID + ["fluid.permeability_m_s=[1e-10,2e-10]"], "fluid.permeability_m_s"),
    (GRID + ["load.held_faces=[\"zhi\"]"], "load.held_faces"),
    (GRID + ["fluid.density_kg_m3=3000.0"], "fluid.density_kg_m3"),
    (["fluid.grid_cells=[1,1,1]"], "fluid.grid_cells"),  # a drained axis of one cell at the cells' centres
    (["fluid.grid_cells=[2,1,5]", "fluid.drained_faces=[\"zhi\",\"xlo\"]", "dissipation.mode=terzaghi"],
     "fluid.drained_faces"),  # Terzaghi's 1D field prescribed, drained across the load axis
])
def test_bad_grid_input_names_its_key(sets, key):
    with pytest.raises(SceneError) as err:
        load_scene("mini_predictive", sets)
    assert key in str(err.value)


def test_a_permeability_file_of_the_wrong_shape_names_its_key(tmp_path):
    bad = tmp_path / "k.npy"
    np.save(bad, np.full((1, 1, 4), 1e-10))
    with pytest.raises(SceneError) as err:
        load_scene("mini_predictive", GRID + [f"fluid.permeability_m_s=\"{bad}\""])
    assert "fluid.permeability_m_s" in str(err.value) and "(1, 1, 5)" in str(err.value)


def test_a_permeability_file_sets_each_cell(tmp_path):
    k = np.linspace(1e-10, 5e-10, 5).reshape(1, 1, 5)
    path = tmp_path / "k.txt"
    np.savetxt(path, k.ravel())
    model = FieldModel.of(load_scene("mini_predictive", GRID + [f"fluid.permeability_m_s=\"{path}\""]))
    np.testing.assert_allclose(model.permeability_m_s, k)


def test_the_cells_centres_carry_the_nodes_and_the_field_extends_to_the_walls():
    scene = load_scene("mini_predictive", GRID)
    model = FieldModel.of(scene)
    walls = initial_walls(scene)
    grid = model.grid(walls)
    h = (walls[5] - walls[4]) / 5
    assert model.grid_cells == (1, 1, 4) and model.centred == (False, False, True)
    np.testing.assert_allclose(np.unique(grid.node_positions_m()[:, 2]), walls[4] + (np.arange(5) + 0.5) * h)
    # the mass over the walls' box: its total is the box's volume
    volume = np.prod(np.diff(np.reshape(walls, (3, 2))).ravel())
    assert model.mass(grid, walls).sum() == pytest.approx(volume, rel=1e-12)
    assert model.node_volumes_m3(grid, walls).sum() == pytest.approx(volume, rel=1e-12)


def test_the_drained_face_is_reached_through_its_half_cell():
    """A uniform p drains through the top at k A p / (gamma_w h/2): the finite-volume boundary."""
    scene = load_scene("mini_predictive", GRID)
    model = FieldModel.of(scene)
    walls = initial_walls(scene)
    grid = model.grid(walls)
    flow = model.flow(grid, walls)
    assert not flow.fixed.any()  # no node held at 0: the face's nodes are free
    p = np.full(grid.n_nodes, 1e4)
    area = (walls[1] - walls[0]) * (walls[3] - walls[2])
    h = (walls[5] - walls[4]) / 5
    k, gamma = scene.fluid.permeability_m_s, scene.fluid.water_unit_weight_n_m3
    assert (flow.conductance_matrix @ p).sum() == pytest.approx(k * area * 1e4 / (gamma * h / 2), rel=1e-12)
    # sealed (the undrained loading): no outflow
    assert np.abs(model.flow(grid, walls, drained=False).conductance_matrix @ p).max() < 1e-25


def test_the_wall_treatment_holds_the_drained_face_at_zero():
    scene = load_scene("mini_predictive", GRID + ["fluid.drained_boundary=wall"])
    model = FieldModel.of(scene)
    grid = model.grid(initial_walls(scene))
    assert model.grid_cells == (1, 1, 5) and grid.box_m[5] == initial_walls(scene)[5]
    flow = model.flow(grid, initial_walls(scene))
    z = grid.node_positions_m()[:, 2]
    assert np.array_equal(flow.fixed, z == z.max())
    inset = FieldModel.of(load_scene("mini_predictive", GRID + ["fluid.drained_boundary=grain_centres"]))
    assert inset.grid(initial_walls(scene)).box_m[5] == pytest.approx(initial_walls(scene)[5] - 1.5e-3)


def test_one_cell_between_sealed_faces_shares_one_pressure():
    model = FieldModel.of(load_scene("mini_predictive", GRID))
    grid = model.grid(initial_walls(load_scene("mini_predictive", GRID)))
    tie = model.tie(grid)
    assert model.tied_axes() == (0, 1) and tie.shape == (grid.n_nodes, 5)
    assert np.array_equal(np.asarray(tie.sum(axis=0)).ravel(), np.full(5, 4))


def test_a_layered_permeability_is_in_series_between_the_cells_centres():
    k = [1e-10, 1e-10, 3e-10, 3e-10, 3e-10]  # top first
    scene = load_scene("mini_predictive", GRID + [f"fluid.permeability_m_s={k}"])
    model = FieldModel.of(scene)
    walls = initial_walls(scene)
    grid = model.grid(walls)
    # between the centres of cells 2 and 3 from the top: half of each, in series
    expected = conductance(grid, np.broadcast_to([3e-10, 3e-10, 2 / (1 / 1e-10 + 1 / 3e-10), 1e-10], (1, 1, 4)),
                           scene.fluid.water_unit_weight_n_m3)
    sealed = model.flow(grid, walls, drained=False).conductance_matrix
    np.testing.assert_allclose(sealed.toarray(), expected.toarray(), rtol=1e-12)


def test_a_drain_stands_on_a_node_column_and_makes_the_scene_barrons():
    scene = load_scene("vertical_drain")
    model = FieldModel.of(scene)
    walls = initial_walls(scene)
    grid = model.grid(walls)
    flow = model.flow(grid, walls)
    held = grid.node_positions_m()[flow.fixed]
    np.testing.assert_allclose(held[:, :2], np.full((len(held), 2), 0.0225), atol=1e-12)
    assert len(held) == grid.functions[2] and analytic(scene) == "barron"
    assert isinstance(flow, Flow) and model.tied_axes() == (2,)


def test_the_scenes_know_their_closed_forms():
    assert analytic(load_scene("mandel")) == "mandel"
    assert analytic(load_scene("sideways")) == "terzaghi"
    assert analytic(load_scene("predictive_tall")) == "terzaghi"


@pytest.mark.parametrize("deck, axis", [("predictive_tall", 2), ("sideways", 0)])
def test_terzaghis_prescribed_field_follows_the_load_axis_and_keeps_the_mean(deck, axis):
    """terzaghi mode's nodal values (the lumped projection of Eq 40) vary along the load axis only,
    and with the nodes at the cells' centres (none held) their functions' integral is Terzaghi's
    mean pore pressure: the drainage path times 1 - U (Eq 44), here from a fine trapezoid rule."""
    from types import SimpleNamespace

    from porewater.grid_stages import terzaghi_nodal_ratio
    from postproc import terzaghi

    scene = load_scene(deck, ["dissipation.mode=terzaghi"])
    model = FieldModel.of(scene)
    walls = initial_walls(scene)
    grid = model.grid(walls)
    path = (walls[2 * axis + 1] - model.insets_m[2 * axis + 1]) - (walls[2 * axis] + model.insets_m[2 * axis])
    c_v, t = 1e-6, 0.05 * path**2 / 1e-6  # T_v = 0.05: a steep profile near the drained face
    und = SimpleNamespace(c_v_m2_s=c_v)
    ratio = terzaghi_nodal_ratio(SimpleNamespace(field_model=model, scene=scene), grid, walls, t, und)
    profile = ratio.reshape(grid.functions)
    assert np.ptp(profile, axis=tuple(b for b in range(3) if b != axis)).max() == 0.0
    along = np.moveaxis(profile, axis, 0).reshape(grid.functions[axis], -1)[:, 0]
    drained_end, sealed_end = (0, -1) if scene.fluid.drained() == [["xlo", "ylo", "zlo"][axis]] else (-1, 0)
    assert along[drained_end] < 0.5 and along[sealed_end] > 0.95
    s = np.linspace(walls[2 * axis], walls[2 * axis + 1], 20001)
    points = np.tile(grid.lo_m + 0.5 * grid.lengths_m, (len(s), 1))
    points[:, axis] = s
    shape = grid.shape(points).toarray().reshape(len(s), *grid.functions)
    shape = np.moveaxis(shape, axis + 1, 1).reshape(len(s), grid.functions[axis], -1).sum(axis=2)
    integral = np.trapezoid(shape @ along, s)
    u = terzaghi.degree_of_consolidation(terzaghi.time_factor(t, c_v, path))
    assert integral == pytest.approx(path * (1 - u), rel=2e-4)
