"""fix water/field (docs/method.md s.12, docs/plugin.md) against numpy on a small polydisperse
packing whose walls a servo moves, on 1 and 2 ranks: the grains' forces -w_g grad p (postproc.grid's
scipy B-splines: Q1 and quadratic, at the centres and averaged over the grain's cube, uniform and
local weights, a centred axis and an inset), one step's nodes' volume changes (the transpose plus
the faces' exact share), the two identities over a longer run (the nodes' volume changes add up to
the box's; the field's work on grains and walls is p . dV), a uniform p's wall loads, and the
consistent loads' zero net force; with a skin, the frozen operators (the transpose at the place of
the grain's freeze, the identities with renewals under way)."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from postproc.grid import CUBE_HALF, Grid
from small import RADIUS

pytestmark = pytest.mark.lammps  # builds LAMMPS systems: needs the plugin

HERE = Path(__file__).resolve().parent
MPIRUN = Path(sys.executable).parent / "mpirun"
CASES = {  # the first and the first frozen one run on two ranks too (each case the same random draws)
    "q1 cube inset consistent": ["degree", "1", "average", "yes", "weights", "uniform", "inset", "zhi", "0.0012",
                                 "loads", "consistent"],
    "q1 centre uniform": ["degree", "1", "average", "no", "weights", "uniform"],
    "q1 cube uniform": ["degree", "1", "average", "yes", "weights", "uniform"],
    "q1 cube local centred z": ["degree", "1", "average", "yes", "weights", "local", "centre", "z"],
    "quadratic cube local": ["degree", "2", "average", "yes", "weights", "local"],
    "q1 cube centred x inset": ["degree", "1", "average", "yes", "weights", "uniform", "centre", "x", "inset", "zlo",
                                "0.001"],
    # frozen operators: renewed as the walls move (2e-7 m a step at vmax) and the grains (2e-8 m)
    "q1 cube uniform frozen": ["degree", "1", "average", "yes", "weights", "uniform", "skin", "2e-5"],
    "quadratic cube local frozen": ["degree", "2", "average", "yes", "weights", "local", "skin", "1e-3"],
}
FROZEN = [name for name in CASES if "frozen" in name]


def run(tmp, option_sets, ranks=1):
    """field_script.py on each set of the fix's options, in one process."""
    out = tmp / f"np{ranks}.json"
    args = " -- ".join(" ".join(o) for o in option_sets).split()
    cmd = [sys.executable, str(HERE / "field_script.py"), str(out), *args]
    if ranks > 1:
        cmd = [str(MPIRUN), "-np", str(ranks)] + cmd
    subprocess.run(cmd, check=True, timeout=300, capture_output=True)
    return json.loads(out.read_text())


@pytest.fixture(scope="module")
def every_case(tmp_path_factory):
    return dict(zip(CASES, run(tmp_path_factory.mktemp("field"), list(CASES.values()))))


@pytest.fixture(params=list(CASES))
def case(request, every_case):
    return request.param, every_case[request.param]


def option(r, name, default):
    o = r["options"]
    return o[o.index(name) + 1] if name in o else default


def grid_of(r, walls):
    """The fix's grid on these walls: the insets, and a centred axis's half layer."""
    w = np.array(walls, float)
    cells = list(r["cells"])
    o = r["options"]
    for k in range(len(o)):
        if o[k] == "inset":
            f = ("xlo", "xhi", "ylo", "yhi", "zlo", "zhi").index(o[k + 1])
            w[f] += float(o[k + 2]) * (1 if f % 2 == 0 else -1)
        if o[k] == "centre":
            a = "xyz".index(o[k + 1])
            half = 0.5 * (walls[2 * a + 1] - walls[2 * a]) / (cells[a] + 1)
            w[2 * a] += half
            w[2 * a + 1] -= half
    return Grid(tuple(w), tuple(cells), int(option(r, "degree", "1")))


def extended(grid, walls, axis):
    """int N_j over the axis from wall to wall (m): the field constant beyond the grid."""
    ints = grid.function_integrals_frac[axis] * grid.lengths_m[axis]
    ints[0] += grid.lo_m[axis] - walls[2 * axis]
    ints[-1] += walls[2 * axis + 1] - (grid.lo_m[axis] + grid.lengths_m[axis])
    return ints


def weights(r, grid, x, radii, walls):
    """w_g: uniform V_g V_walls / sum V_g, or local (each node's int N_i dV over the walls' box shared
    by its grains in proportion to V_g <N_i>)."""
    v = 4 / 3 * np.pi * radii**3
    box = float(np.prod(np.diff(np.reshape(walls, (3, 2)), axis=1)))
    if option(r, "weights", "local") == "uniform":
        return v * box / v.sum()
    values = cube_values(grid, x, radii) if option(r, "average", "yes") == "yes" else grid.shape(x).toarray()
    node_volume = np.einsum("a,b,c->abc", *(extended(grid, walls, a) for a in range(3))).ravel()
    return v * (values @ (node_volume / (v @ values)))


def cube_values(grid, x, radii, n=9):
    """<N_i> over each grain's cube: the midpoint rule on n^3 points (N constant outside the box)."""
    s = (np.arange(n) + 0.5) / n * 2 - 1
    offsets = np.stack(np.meshgrid(s, s, s, indexing="ij"), -1).reshape(-1, 3)
    pts = (x[:, None, :] + CUBE_HALF * radii[:, None, None] * offsets[None]).reshape(-1, 3)
    values = grid.shape(np.clip(pts, grid.lo_m, grid.lo_m + grid.lengths_m))
    pick = np.repeat(np.arange(len(x)), len(offsets))
    import scipy.sparse as sp

    mean = sp.csr_matrix((np.full(len(pts), 1.0 / len(offsets)), (pick, np.arange(len(pts)))), shape=(len(x), len(pts)))
    return (mean @ values).toarray()


def gradients(r, grid, x, radii):
    return grid.cube_averaged_gradient(x, radii) if option(r, "average", "yes") == "yes" else grid.gradient(x)


def test_the_grains_feel_minus_w_grad_p(case):
    name, r = case
    x, radii, walls = np.array(r["x_forces"]), np.array(r["radii"]), r["walls_forces"]
    grid = grid_of(r, walls)
    w = weights(r, grid, x, radii, walls)
    p = np.array(r["p"])
    ref = -w[:, None] * np.stack([g @ p for g in gradients(r, grid, x, radii)], axis=1)
    tol = 2e-3 if "local" in name else 1e-10  # local: <N> by a 9^3 product rule in the reference
    np.testing.assert_allclose(np.array(r["field_force"]), ref, rtol=0, atol=tol * np.abs(ref).max())


def test_one_step_of_volume_change_is_the_transpose_plus_the_faces(case):
    """The operator at the step's end; a frozen one at the place and on the box of its freeze (the
    run's start)."""
    name, r = case
    x0, x1, w0, w1 = (np.array(r[k]) for k in ("x0", "x1", "w0", "w1"))
    x_at, w_at = (x0, w0) if "frozen" in name else (x1, w1)
    grid_at = grid_of(r, w_at)
    radii = np.array(r["radii"])
    w = weights(r, grid_at, x_at, radii, w_at)
    grads = gradients(r, grid_at, x_at, radii)
    grid = grid_of(r, w1)
    grain = -sum(g.T @ (w * (x1 - x0)[:, d]) for d, g in enumerate(grads))
    l0, l1 = np.diff(w0.reshape(3, 2)).ravel(), np.diff(w1.reshape(3, 2)).ravel()
    area = [l0[1] * l0[2], l1[0] * l0[2], l1[0] * l1[1]]
    faces = np.zeros(grid.n_nodes)
    nf = grid.functions
    for f in range(6):
        d = f // 2
        move = (w1[f] - w0[f]) if f % 2 else (w0[f] - w1[f])
        parts = [extended(grid, w1, e) / l1[e] for e in range(3)]
        parts[d] = np.eye(nf[d])[-1 if f % 2 else 0]
        faces += move * area[d] * np.einsum("a,b,c->abc", *parts).ravel()
    ref = grain + faces
    if "consistent" in name:  # its corrections move the faces' share between nodes; the sum stays
        assert np.sum(r["dv_step"]) == pytest.approx(ref.sum(), rel=1e-9)
        return
    tol = 2e-3 if "local" in name else 1e-9
    np.testing.assert_allclose(r["dv_step"], ref, rtol=0, atol=tol * np.abs(ref).max())


def test_the_nodes_volume_changes_add_up_to_the_box(case):
    """Over 60 steps with the servo moving three walls: the walls' box change, to round-off."""
    _, r = case
    change = (np.prod(np.diff(np.reshape(r["walls_run"], (3, 2))).ravel())
              - np.prod(np.diff(np.reshape(r["walls_reset"], (3, 2))).ravel()))
    assert abs(change) > 1e-12
    assert np.sum(r["dv_run"]) == pytest.approx(change, rel=1e-9)


def test_the_fields_work_on_grains_and_walls_is_p_dot_dv(case):
    name, r = case
    if "frozen" in name:  # the renewals under way: more than each grain's at the run's setup
        assert r["renewals"] > 1.5 * len(r["radii"])
    work = float(np.dot(r["p"], r["dv_run"]))
    assert abs(work) > 0
    assert r["work_run"] == pytest.approx(work, rel=1e-9)


def test_the_walls_feel_the_field_extended_to_them(case):
    """Each wall's load is int_wall p dA with p constant beyond the grid (an inset, a centred axis's
    half layer); a uniform p loads every wall with p A_wall and pushes no grain."""
    name, r = case
    w = np.array(r["walls_forces"])
    lengths = np.diff(w.reshape(3, 2)).ravel()
    grid = grid_of(r, w)
    nf = grid.functions
    for f in range(6):
        d = f // 2
        parts = [extended(grid, w, e) for e in range(3)]
        parts[d] = np.eye(nf[d])[-1 if f % 2 else 0]
        integral = np.einsum("a,b,c->abc", *parts).ravel()
        area = np.prod(np.delete(lengths, d))
        assert integral.sum() == pytest.approx(area, rel=1e-12)
        assert r["uniform_loads"][f] == pytest.approx(5e4 * area, rel=1e-9)
        if "consistent" not in name:
            assert r["loads"][f] == pytest.approx(integral @ np.array(r["p"]), rel=1e-10)
    assert np.abs(r["uniform_force"]).max() <= 1e-10 * np.abs(r["field_force"]).max()


@pytest.fixture(scope="module")
def ranks_both(tmp_path_factory, every_case):
    """The first case and the first frozen one on 2 ranks, beside their 1-rank runs."""
    names = [next(iter(CASES)), FROZEN[0]]
    two = run(tmp_path_factory.mktemp("ranks"), [CASES[n] for n in names], 2)
    return {n: (every_case[n], t) for n, t in zip(names, two)}


@pytest.fixture
def ranks(ranks_both):
    return ranks_both[next(iter(CASES))]


def test_two_ranks_keep_the_frozen_identities(ranks_both):
    one, two = ranks_both[FROZEN[0]]
    assert two["ranks"] == 2 and two["renewals"] > 1.5 * len(one["radii"])
    assert two["work_run"] == pytest.approx(float(np.dot(two["p"], two["dv_run"])), rel=1e-9)
    np.testing.assert_allclose(two["dv_step"], one["dv_step"], rtol=0, atol=1e-11 * np.abs(one["dv_step"]).max())


def test_two_ranks_split_the_packing_and_agree(ranks):
    one, two = ranks
    assert two["ranks"] == 2 and 0 < two["nlocal_rank0"] < len(one["radii"])
    scale = np.abs(one["field_force"]).max()
    np.testing.assert_allclose(two["field_force"], one["field_force"], rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(two["dv_step"], one["dv_step"], rtol=0, atol=1e-11 * np.abs(one["dv_step"]).max())
    np.testing.assert_allclose(two["loads"], one["loads"], rtol=1e-11)


def test_consistent_loads_balance_the_grains_net_force_on_both_ranks(ranks):
    for r in ranks:
        f = np.array(r["field_force"]).sum(axis=0)
        loads = np.array(r["loads"])
        net = f + np.array([loads[1] - loads[0], loads[3] - loads[2], loads[5] - loads[4]])
        assert np.abs(net).max() <= 1e-10 * np.abs(r["field_force"]).sum()


def test_a_ramp_under_frozen_operators_follows_the_operator_at_every_step(tmp_path):
    """A ramp that pushes the grains 0.8 radii in 150 steps: its forces under a kept operator are
    the interpolation of the ramp's two ends (linear in p), so a skin below the grains' motion per
    step renews at every step and equals the every-step operator to round-off; the scenes' 0.01
    stays within 1e-3 radii of it."""
    out = tmp_path / "ramp.json"
    subprocess.run([sys.executable, str(HERE / "field_ramp_script.py"), str(out), "0", "1e-9", "0.01"], check=True,
                   timeout=300, capture_output=True)
    runs = json.loads(out.read_text())
    every, tiny, scenes = (np.array(r["after"]) for r in runs)
    assert np.abs(every - np.array(runs[0]["before"])).max() > 0.5 * RADIUS
    assert np.abs(tiny - every).max() < 1e-12 * RADIUS
    assert 0 < np.abs(scenes - every).max() < 1e-3 * RADIUS


def test_frozen_operators_migrate_with_their_grains(tmp_path):
    """The ramp at the scenes' skin on 2 ranks: grains change rank with their kept operators, and
    the run (the places, the nodes' volume changes: a kept operator lost in the move would still
    move its grain right after a renewal, but not its volumes) is the 1-rank run's to round-off."""
    one, two = tmp_path / "one.json", tmp_path / "two.json"
    script = [sys.executable, str(HERE / "field_ramp_script.py")]
    subprocess.run(script + [str(one), "0.01"], check=True, timeout=300, capture_output=True)
    subprocess.run([str(MPIRUN), "-np", "2"] + script + [str(two), "0.01"], check=True, timeout=300,
                   capture_output=True)
    a, b = json.loads(one.read_text())[0], json.loads(two.read_text())[0]
    assert b["changed_rank"] > 0
    assert np.abs(np.array(a["after"]) - np.array(b["after"])).max() < 1e-12 * RADIUS
    np.testing.assert_allclose(b["dv"], a["dv"], rtol=0, atol=1e-9 * np.abs(a["dv"]).max())
