"""The lattice's closed form (postproc.chain) against an independent stiffness-matrix solve."""
import numpy as np
import pytest

from postproc.chain import Chain, row_layers

KB, KWALL = 1.4e5, 7e5
K_BB, K_BW = KB / 2, KB * KWALL / (KB + KWALL)  # PFC: two springs in series at a contact


def matrix_chain(k_contacts, force):
    """Column of n balls between a servo (force-loaded) top wall and a fixed base: solve
    K u = f for the wall and ball displacements; return contact compressions."""
    n = len(k_contacts) - 1  # balls
    dof = n + 1  # top wall + balls
    K = np.zeros((dof, dof))
    for k, kk in enumerate(k_contacts):  # contact k joins dof k-1.. : wall=0, ball i = i
        a, b = k, k + 1  # contact k between dof k and dof k+1 (dof n+1 = fixed base)
        K[a, a] += kk
        if b < dof:
            K[b, b] += kk
            K[a, b] -= kk
            K[b, a] -= kk
    f = np.zeros(dof)
    f[0] = force
    u = np.linalg.solve(K, f)
    u = np.append(u, 0.0)
    return u[:-1] - u[1:]


@pytest.mark.parametrize("mode", ["rigid", "series"])
def test_compressions_match_stiffness_matrix(mode):
    rng = np.random.default_rng(0)
    rows = 6
    chain = Chain(rows, 1.5e-3, K_BB, K_BW, 0.09, 0.0, KWALL if mode == "series" else None)
    kw = rng.uniform(0, 5e7, rows)
    kw[2] = 0.0
    solid = np.array([KB * KWALL / (KB + KWALL)] + [KB / 2] * (rows - 1) + [KB * KWALL / (KB + KWALL)])
    water = np.empty(rows + 1)
    ser = lambda a, b: a * b / (a + b) if a > 0 and b > 0 else 0.0  # noqa: E731
    water[1:-1] = [ser(kw[i], kw[i + 1]) for i in range(rows - 1)]
    water[[0, -1]] = kw[[0, -1]] if mode == "rigid" else [ser(kw[0], KWALL), ser(kw[-1], KWALL)]
    c = matrix_chain(solid + water, 0.9)
    assert np.allclose(chain.state(kw, 0.9)["compression_m"], c, rtol=1e-10)


def test_drained_m_v_table_1():
    assert Chain(5, 1.5e-3, K_BB, K_BW, 0.09).drained_m_v() == pytest.approx(0.04457e-6, rel=2e-4)


def test_uniform_water_row_pressures():
    """With uniform K_w and no wall effect the interior rows' water share is K_w/(K_w+K_b)."""
    chain = Chain(5, 1.5e-3, K_BB, K_BW, 0.09)
    kw = 264 * KB
    st = chain.state(np.full(5, kw), 0.9)
    share = st["water_force_n"][2] / 0.9
    assert share == pytest.approx(kw / (kw + KB), rel=1e-12)


def test_row_layers():
    assert row_layers(5, 5).tolist() == [1, 2, 3, 4, 5]
    assert row_layers(10, 5).tolist() == [1, 1, 2, 2, 3, 3, 4, 4, 5, 5]
    assert row_layers(16, 3).tolist() == [1] * 5 + [2] * 6 + [3] * 5  # by centre depth
