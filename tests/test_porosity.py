"""Exact porosity (Eqs 45-52) against hand calculation and Monte Carlo."""
import numpy as np
import pytest

from postproc import porosity


def test_lens_of_equal_spheres_by_hand():
    # two unit spheres at distance 1: two caps of height 1/2: 2 * pi h^2 (3r - h)/3
    h = 0.5
    assert porosity.lens_volume(1.0, 1.0, 1.0) == pytest.approx(2 * np.pi * h**2 * (3 - h) / 3, rel=1e-12)


def test_lens_of_unequal_spheres_by_hand():
    r1, r2, d = 2.0, 1.0, 2.5
    # cap heights from the radical plane
    x = (d**2 - r2**2 + r1**2) / (2 * d)
    h1, h2 = r1 - x, r2 - (d - x)
    cap = lambda r, h: np.pi * h**2 * (3 * r - h) / 3  # noqa: E731
    assert porosity.lens_volume(r1, r2, d) == pytest.approx(cap(r1, h1) + cap(r2, h2), rel=1e-12)


def test_sphere_cut_by_wall_by_hand():
    r, h = 1.0, 0.3
    assert porosity.cap_volume(r, h) == pytest.approx(np.pi * h**2 * (3 * r - h) / 3, rel=1e-12)
    assert porosity.cap_volume(r, -0.1) == 0.0


def test_porosity_against_monte_carlo():
    rng = np.random.default_rng(2)
    r = np.full(12, 0.3)
    x = rng.uniform(0.1, 1.9, size=(12, 3))  # overlapping each other and cut by the walls
    walls = (0.0, 2.0, 0.0, 2.0, 0.0, 2.0)
    exact = porosity.porosity(x, r, walls)
    pts = rng.uniform(0, 2, size=(400_000, 3))
    inside = np.zeros(len(pts), bool)
    for c, rad in zip(x, r):
        inside |= np.sum((pts - c) ** 2, axis=1) < rad**2
    mc = 1 - inside.mean()
    sigma = np.sqrt(mc * (1 - mc) / len(pts))
    assert abs(exact - mc) < 4 * sigma
    assert 0.5 < exact < 0.99


def test_simple_cubic_lattice_touching():
    d = 1.0
    g = (np.stack(np.meshgrid(*[np.arange(3)] * 3, indexing="ij"), -1).reshape(-1, 3) + 0.5) * d
    assert porosity.porosity(g, np.full(27, 0.5), (0, 3, 0, 3, 0, 3)) == pytest.approx(1 - np.pi / 6, rel=1e-12)
