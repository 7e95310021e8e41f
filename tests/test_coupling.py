"""porewater.coupling, LAMMPS-free: the fixed-stress split with Broyden's updates against the
monolithic solution of linear skeletons (a local one softer than the stabilisation, and Mandel's
rigid plates, whose load shedding is non-local); equilibria per time step bounded whatever the
number of nodes (1D grids of 5, 10 and 20 cells, a 2D one); the tied nodes; the bounds; the
carried residual closing the run's balance."""
import numpy as np
import pytest
import scipy.sparse as sp

from porewater.coupling import CoupledStep, solve_step
from postproc.grid_flow import conductance
from porewater.field import FieldModel, initial_walls
from porewater.grid_stages import split_length_m
from porewater.scene import load_scene
from postproc.field_references import mandel_volumes

M_V = 4.7e-8
U0 = 1e5


def model_of(cells, *sets):
    scene = load_scene("predictive_tall", [f"fluid.grid_cells={list(cells)}", *sets])
    walls = initial_walls(scene)
    model = FieldModel.of(scene)
    return model, model.grid(walls), walls


def monolithic(step, skeleton_matrix):
    """(S + C + theta dt K) p = (S + C) p_old - (1 - theta) dt K p_old on the free nodes (dV = S (p - p_old))."""
    flow = step.flow
    k = flow.conductance_matrix
    a = (skeleton_matrix + step.water_storage + step.theta * step.dt_s * k).tocsr()
    rhs = (skeleton_matrix + step.water_storage) @ step.p_old_pa - (1 - step.theta) * step.dt_s * (
        k @ flow.held(step.p_old_pa))
    free = flow.free
    p = np.zeros_like(step.p_old_pa)
    p[free] = sp.linalg.spsolve(a[free][:, free].tocsc(), rhs[free])
    return p


def local_step(cells, softer=1.3, dt=30.0, **sets):
    model, grid, walls = model_of(cells, *[f"{k}={v}" for k, v in sets.items()])
    s = (softer * M_V * model.mass(grid, walls)).tocsr()
    step = CoupledStep(model.flow(grid, walls), model.water_storage(grid, walls, 0.42),
                       model.skeleton_storage(grid, walls, M_V), np.full(grid.n_nodes, U0), dt, 0.55,
                       np.zeros(grid.n_nodes), model.tie(grid))
    scale = M_V * model.node_volumes_m3(grid, walls) * U0
    return model, grid, step, s, scale


@pytest.mark.parametrize("cells", [(1, 1, 5), (1, 1, 10), (1, 1, 20), (10, 1, 10)])
def test_a_soft_local_skeleton_converges_in_a_bounded_number_of_equilibria(cells):
    extra = {"fluid.drained_faces": '["zhi","xhi"]'} if cells[0] > 1 else {}
    model, grid, step, s, scale = local_step(cells, **extra)
    trials = []

    def trial(p):
        trials.append(p)
        return s @ (p - step.p_old_pa)

    sol = solve_step(step, trial, scale, 1e-3, 20, start_dv_m3=np.zeros(grid.n_nodes))
    assert sol.stop == "balance" and sol.trials <= 4  # the same bound on 5 and 420 nodes
    exact = monolithic(step, s)
    assert np.abs(sol.p_pa - exact).max() <= 2e-3 * U0


def test_mandels_plates_load_the_core_as_the_sides_drain():
    """The rigid plates' rank-one coupling (postproc.field_references.mandel_volumes): the split's
    local stabilisation misses it, Broyden's updates learn it within the step."""
    scene = load_scene("mandel")
    model = FieldModel.of(scene)
    walls = initial_walls(scene)
    grid = model.grid(walls)
    g, nu = 7e6, 0.2
    a, v0, e, e0 = mandel_volumes(model, grid, walls, g, nu, 3e4)
    water = model.water_storage(grid, walls, 0.42)
    p0 = np.linalg.solve(a + water.toarray(), -v0)  # the undrained state
    m_v = (1 + nu) * (1 - 2 * nu) / (2 * g * (1 + nu) * (1 - nu))  # 1 / (lambda + 2 G)
    step = CoupledStep(model.flow(grid, walls), water, model.skeleton_storage(grid, walls, m_v), p0, 40.0, 0.55,
                       np.zeros(grid.n_nodes), model.tie(grid))
    scale = m_v * model.node_volumes_m3(grid, walls) * np.abs(p0).max()
    sol = solve_step(step, lambda p: a @ (p - p0), scale, 1e-3, 20, start_dv_m3=np.zeros(grid.n_nodes))
    exact = monolithic(step, sp.csr_matrix(a))
    assert sol.stop == "balance" and sol.trials <= 8
    assert np.abs(sol.p_pa - exact).max() <= 2e-3 * np.abs(p0).max()
    centre = model.centre_value(grid, sol.p_pa)
    assert centre > model.centre_value(grid, p0)  # the Mandel-Cryer rise at the first step


def test_tied_nodes_share_one_pressure_and_bounds_hold():
    model, grid, step, s, scale = local_step((1, 1, 5), dt=3000.0)
    sol = solve_step(step, lambda p: s @ (p - step.p_old_pa), scale, 1e-3, 20, start_dv_m3=np.zeros(grid.n_nodes),
                     bounds=(0.0, 0.5 * U0))
    layers = sol.p_pa.reshape(grid.functions)
    assert np.ptp(layers, axis=(0, 1)).max() == 0.0
    assert sol.p_pa.min() >= 0.0 and sol.p_pa.max() <= 0.5 * U0


def test_what_a_step_leaves_is_carried_and_the_run_balance_closes():
    """A skeleton whose every equilibrium scatters by more than the tolerance: each step stops at its
    best trial and carries its residual; over the run, the water drained plus its own expansion less
    the pore volume lost is the last step's residual, not the sum of all of them."""
    model, grid, walls = model_of((1, 1, 5))
    s = (1.3 * M_V * model.mass(grid, walls)).tocsr()
    scale = M_V * model.node_volumes_m3(grid, walls) * U0
    rng = np.random.default_rng(1)
    p_old = p_start = np.full(grid.n_nodes, U0)
    carried, t_old, drained, lost = np.zeros(grid.n_nodes), 0.0, 0.0, 0.0
    for t in (10.0, 40.0, 100.0, 300.0):
        step = CoupledStep(model.flow(grid, walls), model.water_storage(grid, walls, 0.42),
                           model.skeleton_storage(grid, walls, M_V), p_old, t - t_old, 0.55, carried, model.tie(grid))

        def trial(p, step=step):
            return s @ (p - step.p_old_pa) + rng.normal(0, 3e-3, grid.n_nodes) * scale

        sol = solve_step(step, trial, scale, 1e-6, 6, start_dv_m3=np.zeros(grid.n_nodes))
        assert sol.stop == "stalled"
        drained += step.outflow_m3(sol.p_pa).sum()
        lost += -sol.dv_m3.sum()
        p_old, carried, t_old = sol.p_pa, sol.residual_m3, t
    compressed = (step.water_storage @ (p_old - p_start)).sum()  # the water's own volume change (C dp)
    assert drained + compressed - lost == pytest.approx(carried.sum(), abs=1e-9 * lost)
    assert abs(carried.sum()) > 1e-4 * lost  # the scatter is real: something is carried


@pytest.mark.parametrize("softness_diameters", [1.0, 1.5])
def test_grain_scale_soft_modes_need_the_stiffened_split(softness_diameters):
    """A skeleton softer than m_v M in its grain-scale modes (storage m_v (M + lambda^2 L), as the
    DEM's nodal response on cells of a diameter of a random packing): with S_fs = m_v M the split
    stalls where lambda >= 1.5 d; with a random packing's default l (1 d) it converges within 8
    equilibria to the monolithic solution."""
    scene = load_scene("predictive_tall")
    model, grid, walls = model_of((1, 1, 20))
    d = 2 * scene.packing.mean_radius_m
    laplacian = conductance(grid, 1.0, 1.0)
    s_true = (M_V * (model.mass(grid, walls) + (softness_diameters * d) ** 2 * laplacian)).tocsr()
    scale = M_V * model.node_volumes_m3(grid, walls) * U0

    def solve(length_m):
        step = CoupledStep(model.flow(grid, walls), model.water_storage(grid, walls, 0.42),
                           model.skeleton_storage(grid, walls, M_V, length_m), np.full(grid.n_nodes, U0), 30.0,
                           0.55, np.zeros(grid.n_nodes), model.tie(grid))
        sol = solve_step(step, lambda p: s_true @ (p - step.p_old_pa), scale, 1e-3, 30,
                         start_dv_m3=np.zeros(grid.n_nodes))
        return step, sol

    assert split_length_m(scene) == pytest.approx(d)
    step, sol = solve(split_length_m(scene))
    assert sol.stop == "balance" and sol.trials <= 8
    assert np.abs(sol.p_pa - monolithic(step, s_true)).max() <= 2e-3 * U0
    if softness_diameters >= 1.5:
        assert solve(0.0)[1].stop == "stalled"


def test_a_lattice_keeps_the_split_at_its_chains_storage():
    """A lattice's rows respond as their chains' m_v M: no stiffening by default; a key sets it."""
    assert split_length_m(load_scene("mini_predictive")) == 0.0
    assert split_length_m(load_scene("mini_predictive", ["dissipation.split_length_diameters=2"])) == pytest.approx(
        4 * load_scene("mini_predictive").packing.radius_m)


def test_the_nodal_response_bench_recovers_a_linear_skeletons_response():
    """bench/nodal_response.py's arithmetic on a skeleton of storage 1.3 m_v M (the split's S_fs =
    m_v M): both one-sided slopes 1.3 S_fs's, the eigenvalues 1.3, the split's radius
    max |1 - (1.3 s + r) / (s + r)| over the modes, below 0.3 (0.3 with no flow)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "bench" / "nodal_response.py"
    spec = importlib.util.spec_from_file_location("nodal_response", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    model, grid, step, s, scale = local_step((1, 1, 10))
    trials = []

    def trial(p):
        trials.append(p)
        return s @ (p - step.p_old_pa)

    sol = solve_step(step, trial, scale, 1e-3, 20, start_dv_m3=np.zeros(grid.n_nodes))
    out = bench.measure(step, trial, sol, 0.02)
    assert out["repeat_max_difference_m3"] == pytest.approx(0.0, abs=1e-30)
    assert np.allclose(out["diag_plus_over_s_fs"], 1.3, rtol=1e-6)
    assert np.allclose(out["diag_minus_over_s_fs"], 1.3, rtol=1e-6)
    assert out["eig_range"] == pytest.approx((1.3, 1.3), rel=1e-6)
    assert 0.0 < out["split_radius"][1] < 0.3 and out["split_radius"][2] > out["split_radius"][1]
    assert len(trials) == sol.trials + 1 + 2 * out["unknowns"]
