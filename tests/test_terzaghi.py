"""Terzaghi (Eqs 40-44) against published values and quadrature."""
import numpy as np
import pytest
from scipy.integrate import quad

from postproc import terzaghi


@pytest.mark.parametrize("tv, u", [(0.197, 0.5), (0.848, 0.9), (0.0077, 0.1), (0.287, 0.6)])
def test_published_degree_of_consolidation(tv, u):
    # Craig's table: U = 0.1, 0.5, 0.6, 0.9 at T_v = 0.0077, 0.197, 0.287, 0.848
    assert terzaghi.degree_of_consolidation(tv) == pytest.approx(u, abs=1e-3)


def test_time_for_degree_inverts():
    assert terzaghi.time_for_degree(0.5) == pytest.approx(0.1967, abs=2e-4)
    assert terzaghi.degree_of_consolidation(terzaghi.time_for_degree(0.99)) == pytest.approx(0.99, abs=1e-9)


@pytest.mark.parametrize("tv", [0.003, 0.05, 0.3, 1.5])
@pytest.mark.parametrize("z1, z2", [(0.0, 0.2), (0.2, 0.4), (0.8, 1.0), (0.0, 1.0 / 3.0)])
def test_layer_average_against_quadrature(tv, z1, z2):
    numeric = quad(lambda z: terzaghi.pore_pressure_ratio(z, tv), z1, z2, limit=200, epsabs=1e-12)[0] / (z2 - z1)
    assert terzaghi.layer_average_ratio(z1, z2, tv) == pytest.approx(numeric, abs=1e-7)


@pytest.mark.parametrize("tv", [0.01, 0.2, 1.0])
def test_whole_layer_average_is_one_minus_degree(tv):
    assert terzaghi.layer_average_ratio(0.0, 1.0, tv) == pytest.approx(1 - terzaghi.degree_of_consolidation(tv),
                                                                      abs=1e-9)


def test_coefficients_table_2():
    c_v = terzaghi.consolidation_coefficient(1e-10, 0.044742398e-6, 9810.0)
    assert c_v == pytest.approx(2.2783e-7, rel=1e-4)  # Table 2
    assert terzaghi.time_factor(1000.0, c_v, 0.015) == pytest.approx(c_v * 1000 / 0.015**2)


def test_bad_layer_bounds():
    with pytest.raises(ValueError):
        terzaghi.layer_average_ratio(0.5, 0.4, 0.1)
