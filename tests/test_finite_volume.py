"""Finite-volume reference of the Darcy step (postproc/finite_volume.py) against Terzaghi
(Eqs 41, 42, 44), a brute-force spring chain, a space-time system assembled differently and
the modal (exact in time) solution of the same semi-discretisation."""
import numpy as np
import pytest
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from postproc import finite_volume as fv
from postproc import terzaghi
from postproc.chain import Chain, row_layers

# Table 1 / Table 2 loose lattice (docs/method.md sections 1, 3, 8)
K_BALL, K_WALL = 1.4e5, 7.0e5
K_BB, K_BW = K_BALL / 2, K_BALL * K_WALL / (K_BALL + K_WALL)  # PFC contact stiffnesses
RADIUS, ROWS, COLUMNS = 1.5e-3, 5, 25 * 25
AREA, HEIGHT = 0.075**2, 0.015
PERMEABILITY, GAMMA_W, C_W = 1e-10, 9810.0, 4.6e-10
POROSITY = 1 - np.pi / 6  # simple cubic
LOOSE_TIMES = np.array([10, 30, 70, 120, 200, 300, 450, 650, 900, 1300, 1800, 2400, 3000.0])
M_V = Chain(ROWS, RADIUS, K_BB, K_BW, 0.0).drained_m_v()  # 0.04457 m2/MN


def uniform_column(n, drainage, permeability=PERMEABILITY):
    return fv.Column(np.full(n, HEIGHT / n), permeability, AREA, GAMMA_W, drainage)


# --- (i) convergence to Terzaghi ---------------------------------------------------------------

def _terzaghi_error(n_layers, d_tv, theta, drainage, tv_out):
    """FV settlement / s_f - U(T_v) at tv_out, uniform diagonal storage m_v V_L, no water
    compressibility (Terzaghi's c_v = k/(m_v gamma_w), Eq 41), steps of d_tv in T_v."""
    column = uniform_column(n_layers, drainage)
    storage = fv.diagonal_storage(M_V, column.volumes_m3)
    water = np.zeros((n_layers, n_layers))
    u0 = fv.undrained_pressure(storage, water, 1e5)  # = 1e5 everywhere (B = 1 without C_w)
    d = terzaghi.drainage_path(HEIGHT, drainage)
    c_v = terzaghi.consolidation_coefficient(PERMEABILITY, M_V, GAMMA_W)
    steps = int(round(max(tv_out) / d_tv))
    tv = d_tv * np.arange(1, steps + 1)
    res = fv.solve(storage, water, column, u0, tv * d**2 / c_v, theta)
    idx = [int(round(t / d_tv)) - 1 for t in tv_out]
    s_f = terzaghi.final_settlement(M_V, 1e5, HEIGHT)  # Eq 42
    return res.settlement_m[idx] / s_f - terzaghi.degree_of_consolidation(tv[idx])


@pytest.mark.parametrize("drainage", ["top", "bottom", "both"])
def test_crank_nicolson_converges_to_terzaghi_at_second_order(drainage):
    # Space and time refined together, dt = 0.1 h (in T_v and h/d): both second order, so the
    # error must fall 4x per halving. dt ~ h keeps lambda_max dt^2 fixed and small against T_v,
    # so the stiff modes Crank-Nicolson does not damp are gone by T_v = 0.2.
    tv_out = [0.2, 0.5]
    errors = []
    for n in (25, 50, 100, 200):
        h_over_d = (HEIGHT / n) / terzaghi.drainage_path(HEIGHT, drainage)
        errors.append(np.abs(_terzaghi_error(n, 0.1 * h_over_d, 0.5, drainage, tv_out)))
    order = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert order == pytest.approx(np.full_like(order, 2.0), abs=0.05)
    assert np.max(errors[-1]) < (2e-5 if drainage == "both" else 5e-6)


@pytest.mark.parametrize("drainage", ["top", "both"])
def test_backward_euler_converges_to_terzaghi_at_first_order_in_time(drainage):
    # 200 layers: the space error (about 3e-6 of s_f) is far below the time error (1e-3)
    errors = [np.abs(_terzaghi_error(200, 0.5 / k, 1.0, drainage, [0.1, 0.5])) for k in (20, 40, 80)]
    order = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert order == pytest.approx(np.full_like(order, 1.0), abs=0.03)


# --- (ii) mass balance ---------------------------------------------------------------------------

@pytest.mark.parametrize("drainage", ["top", "bottom", "both"])
@pytest.mark.parametrize("theta", [0.5, 0.7, 1.0])
def test_mass_balance(drainage, theta):
    column = fv.Column([2e-3, 3e-3, 1e-3, 4e-3, 2.5e-3], [1e-10, 5e-11, 3e-10, 1e-10, 2e-11], AREA, GAMMA_W,
                       drainage)
    storage = fv.chain_storage(row_layers(12, 5), K_BB, K_BW, AREA, COLUMNS)
    water = fv.water_storage(POROSITY, column.volumes_m3, C_W)
    u0 = fv.undrained_pressure(storage, water, 1e5)
    res = fv.solve(storage, water, column, u0, LOOSE_TIMES, theta)
    scale = res.settlement_m[-1] * AREA
    assert np.max(np.abs(res.mass_balance_error_m3)) < 1e-12 * scale
    assert res.water_expansion_m3[-1] > 0  # the water expands as u falls: it leaves too
    # a face that is not drained passes nothing
    if drainage == "top":
        assert np.all(res.drained_bottom_m3 == 0) and np.all(res.drained_top_m3 > 0)
    if drainage == "bottom":
        assert np.all(res.drained_top_m3 == 0) and np.all(res.drained_bottom_m3 > 0)


# --- (iii) mirror symmetry -----------------------------------------------------------------------

def test_top_and_bottom_drainage_are_mirrors():
    # A symmetric column (the chain storage of 10 rows in 3 layers, uniform k): the pressures
    # mirror, the settlement and the drained volume are the same.
    rl = row_layers(10, 3)
    storage = fv.chain_storage(rl, K_BB, K_BW, AREA, COLUMNS)
    assert np.allclose(storage, storage[::-1, ::-1], rtol=1e-14, atol=0)
    column_t, column_b = uniform_column(3, "top"), uniform_column(3, "bottom")
    water = fv.water_storage(POROSITY, column_t.volumes_m3, C_W)
    u0 = fv.undrained_pressure(storage, water, 1e5)
    top = fv.solve(storage, water, column_t, u0, LOOSE_TIMES, 0.5)
    bottom = fv.solve(storage, water, column_b, u0, LOOSE_TIMES, 0.5)
    assert bottom.u_pa == pytest.approx(top.u_pa[:, ::-1], rel=1e-12)
    assert bottom.settlement_m == pytest.approx(top.settlement_m, rel=1e-12)
    assert bottom.drained_bottom_m3 == pytest.approx(top.drained_top_m3, rel=1e-12)
    assert not np.allclose(top.u_pa, top.u_pa[:, ::-1], rtol=1e-3)  # and the profile is not symmetric


def test_bottom_drainage_of_a_flipped_column_is_top_drainage():
    # An asymmetric column, turned upside down, drained at the other face.
    h = np.array([2e-3, 3e-3, 1e-3, 4e-3])
    k = np.array([1e-10, 5e-11, 3e-10, 2e-11])
    storage = fv.chain_storage(row_layers(9, 4), K_BB, K_BW, AREA, COLUMNS) @ np.diag([1.0, 1.3, 0.8, 1.1])
    storage = 0.5 * (storage + storage.T)
    water = fv.water_storage(POROSITY, h * AREA, C_W)
    u0 = fv.undrained_pressure(storage, water, 1e5)
    top = fv.solve(storage, water, fv.Column(h, k, AREA, GAMMA_W, "top"), u0, LOOSE_TIMES, 0.6)
    flip = fv.solve(storage[::-1, ::-1], water[::-1, ::-1], fv.Column(h[::-1], k[::-1], AREA, GAMMA_W, "bottom"),
                    u0[::-1], LOOSE_TIMES, 0.6)
    assert flip.u_pa == pytest.approx(top.u_pa[:, ::-1], rel=1e-12)
    assert flip.settlement_m == pytest.approx(top.settlement_m, rel=1e-12)


def test_double_drainage_is_symmetric_and_faster():
    storage = fv.chain_storage(row_layers(10, 5), K_BB, K_BW, AREA, COLUMNS)
    water = fv.water_storage(POROSITY, uniform_column(5, "both").volumes_m3, C_W)
    u0 = fv.undrained_pressure(storage, water, 1e5)
    both = fv.solve(storage, water, uniform_column(5, "both"), u0, LOOSE_TIMES, 0.5)
    top = fv.solve(storage, water, uniform_column(5, "top"), u0, LOOSE_TIMES, 0.5)
    assert both.u_pa == pytest.approx(both.u_pa[:, ::-1], rel=1e-12)
    assert both.drained_top_m3 == pytest.approx(both.drained_bottom_m3, rel=1e-12)
    assert np.all(both.settlement_m[:6] > top.settlement_m[:6])


# --- (iv) layered permeability against independent solutions ------------------------------------

def _face_transmissibility(h, k, area, gamma_w, drained_top, drained_bottom):
    """Q = D^T G D u from the pressure drop across each face (D: faces x layers, faces top to
    bottom) and the face conductance A k_eff / (gamma_w distance), k_eff the thickness-weighted
    harmonic mean of the two layers, distance that between their centres (or to the face)."""
    n = len(h)
    rows, g = [], []
    if drained_top:
        rows.append(np.eye(n)[0])
        g.append(area * k[0] / (gamma_w * h[0] / 2))
    for l in range(n - 1):
        rows.append(np.eye(n)[l] - np.eye(n)[l + 1])
        dist = (h[l] + h[l + 1]) / 2
        k_eff = (h[l] + h[l + 1]) / (h[l] / k[l] + h[l + 1] / k[l + 1])
        g.append(area * k_eff / (gamma_w * dist))
    if drained_bottom:
        rows.append(np.eye(n)[-1])
        g.append(area * k[-1] / (gamma_w * h[-1] / 2))
    d = np.array(rows)
    return d.T @ np.diag(g) @ d


def _space_time_solve(capacity, trans, u0, times, theta):
    """All steps as one sparse block-bidiagonal system: row block k reads
    (C + theta dt_k T) u^k - (C - (1 - theta) dt_k T) u^(k-1) = 0, u^0 = u0 on the right."""
    n, steps = len(u0), len(times)
    dts = np.diff(np.r_[0.0, times])
    blocks = [[None] * steps for _ in range(steps)]
    for k, dt in enumerate(dts):
        blocks[k][k] = scipy.sparse.csr_matrix(capacity + theta * dt * trans)
        if k:
            blocks[k][k - 1] = scipy.sparse.csr_matrix(-(capacity - (1 - theta) * dt * trans))
    rhs = np.zeros(n * steps)
    rhs[:n] = (capacity - (1 - theta) * dts[0] * trans) @ u0
    u = scipy.sparse.linalg.spsolve(scipy.sparse.bmat(blocks, format="csc"), rhs)
    return u.reshape(steps, n)


LAYERED_H = np.array([1.5e-3, 3e-3, 3e-3, 1.5e-3, 4e-3, 2e-3])
LAYERED_K = np.array([2e-10, 2e-10, 1e-11, 5e-10, 5e-10, 3e-11])


@pytest.mark.parametrize("drainage", ["top", "bottom", "both"])
@pytest.mark.parametrize("theta", [0.5, 1.0])
def test_layered_permeability_against_space_time_system(drainage, theta):
    column = fv.Column(LAYERED_H, LAYERED_K, AREA, GAMMA_W, drainage)
    trans = _face_transmissibility(LAYERED_H, LAYERED_K, AREA, GAMMA_W, drainage in ("top", "both"),
                                   drainage in ("bottom", "both"))
    assert column.transmissibility() == pytest.approx(trans, rel=1e-12)
    storage = fv.chain_storage(row_layers(14, 6), K_BB, K_BW, AREA, COLUMNS)
    water = fv.water_storage(POROSITY, column.volumes_m3, C_W)
    u0 = fv.undrained_pressure(storage, water, 1e5)
    res = fv.solve(storage, water, column, u0, LOOSE_TIMES, theta)
    u = _space_time_solve(storage + water, trans, u0, LOOSE_TIMES, theta)
    assert res.u_pa == pytest.approx(u, rel=1e-9, abs=1e-9 * 1e5)
    settlement = (u0 - u) @ storage.sum(axis=0) / AREA  # 1^T S (u0 - u) / A
    assert res.settlement_m == pytest.approx(settlement, rel=1e-9)


@pytest.mark.parametrize("drainage", ["top", "both"])
def test_layered_permeability_against_modal_solution(drainage):
    # The semi-discrete system C du/dt = -T u solved exactly in time through the generalized
    # eigenproblem T v = lambda C v (u = V exp(-lambda t) V^T C u0): small Crank-Nicolson steps
    # must approach it at second order, backward Euler at first.
    column = fv.Column(LAYERED_H, LAYERED_K, AREA, GAMMA_W, drainage)
    storage = fv.chain_storage(row_layers(14, 6), K_BB, K_BW, AREA, COLUMNS)
    water = fv.water_storage(POROSITY, column.volumes_m3, C_W)
    capacity = storage + water
    u0 = fv.undrained_pressure(storage, water, 1e5)
    lam, vec = scipy.linalg.eigh(column.transmissibility(), capacity)  # V^T C V = I
    t_out = 600.0
    exact = vec @ (np.exp(-lam * t_out) * (vec.T @ capacity @ u0))
    for theta, order in ((0.5, 2.0), (1.0, 1.0)):
        err = []
        for steps in (400, 800, 1600):
            res = fv.solve(storage, water, column, u0, np.linspace(0, t_out, steps + 1)[1:], theta)
            err.append(np.max(np.abs(res.u_pa[-1] - exact)))
        assert np.log2(err[0] / err[1]) == pytest.approx(order, abs=0.05)
        # the error ratio stays at 2^order only if the limit is the modal solution itself
        assert np.log2(err[1] / err[2]) == pytest.approx(order, abs=0.05)


def test_transmissibility_two_layers_by_hand():
    # h = 1, 3 mm, k = 1e-9, 4e-9 m/s, A = 2 m2, gamma_w = 1e4: resistances (h/2)/k of
    # 5e5 s and 3.75e5 s; interface conductance 2 / (1e4 (8.75e5)) = 2.2857e-10,
    # top face 2 / (1e4 5e5) = 4e-10 m3/(s Pa), bottom undrained.
    t = fv.transmissibility([1e-3, 3e-3], [1e-9, 4e-9], 2.0, 1e4, "top")
    g = 2.0 / (1e4 * 8.75e5)
    assert t == pytest.approx(np.array([[4e-10 + g, -g], [-g, g]]), rel=1e-12)
    t_both = fv.transmissibility([1e-3, 3e-3], [1e-9, 4e-9], 2.0, 1e4, "both")
    assert t_both[1, 1] == pytest.approx(g + 2.0 / (1e4 * 3.75e5), rel=1e-12)


def test_theta_step_is_one_step_of_solve():
    column = fv.Column(LAYERED_H, LAYERED_K, AREA, GAMMA_W, "both")
    storage = fv.chain_storage(row_layers(14, 6), K_BB, K_BW, AREA, COLUMNS)
    water = fv.water_storage(POROSITY, column.volumes_m3, C_W)
    u0 = fv.undrained_pressure(storage, water, 1e5)
    res = fv.solve(storage, water, column, u0, [30.0, 100.0], 0.55)
    u1 = fv.theta_step(storage + water, column.transmissibility(), u0, 30.0, 0.55)
    u2 = fv.theta_step(storage + water, column.transmissibility(), u1, 70.0, 0.55)
    assert res.u_pa == pytest.approx(np.array([u1, u2]), rel=1e-12)


# --- (v) chain storage against a brute-force spring chain ---------------------------------------

def _spring_chain_volume_decrease(row_layer, k_bb, k_bw, area, columns, dp):
    """One column solved as a spring network under the pressure model's water forces, scaled
    to the sample. Unknowns: the top wall (servoed: its total load is fixed, so its
    perturbation carries only the water's push a dp_1 on it) and the ball centres, top
    first; the bottom wall is fixed. Water forces (docs/method.md section 8): a dp_1 upward on the
    top wall; the jump a (dp_L+1 - dp_L) across an interface pushes upward on the two rows
    next to it, half each; nothing inside a layer. Returns each layer's volume decrease, its
    bounds being the walls and the mid-points of the contacts between layers."""
    rl = np.asarray(row_layer)
    nz, a = len(rl), area / columns
    nodes = nz + 1  # 0: top wall, 1..nz: balls
    stiff = np.zeros((nodes, nodes))
    springs = [(0, 1, k_bw)] + [(i, i + 1, k_bb) for i in range(1, nz)]
    for i, j, k in springs:  # spring between nodes i (above) and j (below)
        stiff[np.ix_([i, j], [i, j])] += k * np.array([[1, -1], [-1, 1]])
    stiff[nz, nz] += k_bw  # the last ball on the fixed bottom wall
    force = np.zeros(nodes)  # upward positive
    force[0] += a * dp[rl[0] - 1]
    for i in range(nz - 1):
        if rl[i] != rl[i + 1]:
            jump = a * (dp[rl[i + 1] - 1] - dp[rl[i] - 1])
            force[i + 1] += jump / 2
            force[i + 2] += jump / 2
    dz = np.linalg.solve(stiff, force)  # vertical displacements, upward positive
    # the contact forces are (sigma - p_c) a as the storage assumes: check the model
    compression = np.r_[dz[:-1] - dz[1:], dz[-1]] * -1.0
    k_c = np.r_[k_bw, np.full(nz - 1, k_bb), k_bw]
    ends = np.r_[rl[0], rl, rl[-1]]
    p_contact = 0.5 * (dp[ends[:-1] - 1] + dp[ends[1:] - 1])
    assert k_c * compression == pytest.approx(-a * p_contact, rel=1e-9, abs=1e-12 * a * np.abs(dp).max())
    layers = rl.max()
    top_bound = np.empty(layers)
    bottom_bound = np.empty(layers)
    top_bound[0], bottom_bound[-1] = dz[0], 0.0
    for i in range(nz - 1):
        if rl[i] != rl[i + 1]:
            mid = 0.5 * (dz[i + 1] + dz[i + 2])  # equal balls: the contact is the centres' mid-point
            bottom_bound[rl[i] - 1] = top_bound[rl[i + 1] - 1] = mid
    return -area * (top_bound - bottom_bound)


@pytest.mark.parametrize("rows, layers", [(5, 5), (10, 3), (7, 2), (12, 4), (1, 1), (6, 1)])
def test_chain_storage_against_spring_chain(rows, layers):
    rl = row_layers(rows, layers)
    storage = fv.chain_storage(rl, K_BB, K_BW, AREA, COLUMNS)
    rng = np.random.default_rng(rows * 10 + layers)
    for _ in range(3):
        dp = rng.normal(0, 1e4, layers)
        decrease = _spring_chain_volume_decrease(rl, K_BB, K_BW, AREA, COLUMNS, dp)
        assert decrease == pytest.approx(-storage @ dp, rel=1e-10)  # S (u0 - u), u - u0 = dp
    # symmetric positive definite, tridiagonal, total m_v V (docs/method.md section 3)
    assert np.allclose(storage, storage.T, rtol=1e-14, atol=0)
    assert np.all(np.linalg.eigvalsh(storage) > 0)
    assert np.all(np.triu(storage, 2) == 0)
    m_v = Chain(rows, RADIUS, K_BB, K_BW, 0.0).drained_m_v()
    assert storage.sum() == pytest.approx(m_v * AREA * rows * 2 * RADIUS, rel=1e-12)


def test_chain_storage_one_row_per_layer_by_hand():
    # 3 rows, 3 layers: contacts (wall, 1|2, 2|3, wall), weights 1, 1/2-1/2, 1/2-1/2, 1
    s = fv.chain_storage([1, 2, 3], 2.0, 4.0, 6.0, 3) / (6.0 * 2.0)
    expected = np.array([[1 / 4 + 1 / 8, 1 / 8, 0], [1 / 8, 1 / 8 + 1 / 8, 1 / 8], [0, 1 / 8, 1 / 4 + 1 / 8]])
    assert s == pytest.approx(expected, rel=1e-14)


def test_bad_row_layers():
    for bad in ([1, 3, 3], [2, 2], [1, 2, 1]):
        with pytest.raises(ValueError):
            fv.chain_storage(bad, K_BB, K_BW, AREA, COLUMNS)


# --- undrained state -----------------------------------------------------------------------------

def test_undrained_pressure_diagonal_is_one_dimensional_b():
    volumes = uniform_column(4, "top").volumes_m3
    storage = fv.diagonal_storage([M_V, 2 * M_V, M_V, 0.5 * M_V], volumes)
    u0 = fv.undrained_pressure(storage, fv.water_storage(POROSITY, volumes, C_W), 1e5)
    m_v = M_V * np.array([1, 2, 1, 0.5])
    assert u0 == pytest.approx(1e5 / (1 + POROSITY * C_W / m_v), rel=1e-12)  # Eq 23 with m_v


def test_undrained_pressure_chain_balances_pore_volume_and_water():
    storage = fv.chain_storage(row_layers(5, 5), K_BB, K_BW, AREA, COLUMNS)
    water = fv.water_storage(POROSITY, uniform_column(5, "top").volumes_m3, C_W)
    u0 = fv.undrained_pressure(storage, water, 1e5)
    assert storage @ (1e5 - u0) == pytest.approx(np.diag(water) * u0, rel=1e-10)
    assert np.all((u0 > 0.99e5) & (u0 < 1e5))


# --- the loose lattice (docs/method.md section 8) -----------------------------------------------------

def _loose_errors(storage, theta):
    column = uniform_column(ROWS, "top")
    water = fv.water_storage(POROSITY, column.volumes_m3, C_W)
    u0 = fv.undrained_pressure(storage, water, 1e5)
    res = fv.solve(storage, water, column, u0, LOOSE_TIMES, theta)
    tv = terzaghi.time_factor(LOOSE_TIMES, terzaghi.consolidation_coefficient(PERMEABILITY, M_V, GAMMA_W), HEIGHT)
    b = 1 / (1 + POROSITY * C_W / M_V)  # the 1D B of Eq 23, u_i = B d_sigma
    s_f = terzaghi.final_settlement(M_V, b * 1e5, HEIGHT)
    err = np.abs(res.settlement_m - s_f * terzaghi.degree_of_consolidation(tv)) / s_f
    return err.max(), err[tv >= 0.2].max()


def test_loose_lattice_lumped_storage_reproduces_method_numbers():
    # docs/method.md section 8: "3.1 % of s_f from Terzaghi early and 0.27 % for T_v >= 0.2
    # (backward Euler: 4.2 % throughout)". These come with the spring chain's row
    # compressibilities (the end rows hold the ball-wall contact): a diagonal storage, each
    # row owning half of each ball-ball contact next to it and all of a wall contact.
    a = AREA / COLUMNS
    compliance = np.full(ROWS, 1 / K_BB)
    compliance[[0, -1]] = 1 / K_BW + 0.5 / K_BB
    layer_volume = AREA * 2 * RADIUS
    lumped = fv.diagonal_storage(a * compliance / (2 * RADIUS), np.full(ROWS, layer_volume))
    cn_max, cn_late = _loose_errors(lumped, 0.5)
    be_max, _ = _loose_errors(lumped, 1.0)
    assert cn_max == pytest.approx(0.031, abs=5e-4)
    assert cn_late == pytest.approx(0.0027, abs=5e-5)
    assert be_max == pytest.approx(0.0415, abs=5e-5)  # METHOD prints 4.2: 4.147 %, rounded up


def test_loose_lattice_consistent_storage():
    # The consistent (tridiagonal) storage the pressure model's DEM follows: 3.42 % early,
    # 0.64 % for T_v >= 0.2 with Crank-Nicolson, 4.50 % with backward Euler (this module's
    # figures; docs/method.md section 8 quotes the lumped storage's, tested above).
    storage = fv.chain_storage(row_layers(ROWS, ROWS), K_BB, K_BW, AREA, COLUMNS)
    cn_max, cn_late = _loose_errors(storage, 0.5)
    be_max, be_late = _loose_errors(storage, 1.0)
    assert (cn_max, cn_late, be_max, be_late) == pytest.approx((0.0342, 0.0064, 0.0450, 0.0396), abs=5e-5)


# --- input checks --------------------------------------------------------------------------------

def test_bad_inputs():
    column = uniform_column(3, "top")
    s = fv.diagonal_storage(M_V, column.volumes_m3)
    w = fv.water_storage(POROSITY, column.volumes_m3, C_W)
    u0 = np.full(3, 1e5)
    with pytest.raises(ValueError):
        fv.solve(s, w, column, u0, LOOSE_TIMES, 0.4)
    with pytest.raises(ValueError):
        fv.solve(s, w, column, u0, LOOSE_TIMES, 1.1)
    with pytest.raises(ValueError):
        fv.solve(s, w, column, u0, [10.0, 5.0], 0.5)
    with pytest.raises(ValueError):
        fv.solve(s + np.triu(np.full((3, 3), 1e-15), 1), w, column, u0, LOOSE_TIMES, 0.5)
    with pytest.raises(ValueError):
        fv.solve(s, w, uniform_column(4, "top"), u0, LOOSE_TIMES, 0.5)
    with pytest.raises(ValueError):
        fv.Column([1e-3, 1e-3], 1e-10, AREA, GAMMA_W, "sides")
    with pytest.raises(ValueError):
        fv.theta_step(s + w, column.transmissibility(), u0, 1.0, 0.3)
