"""postproc.mandel_orthotropic, written in compliances, against postproc.mandel's isotropic
closed form (Abousleiman et al.'s, in G, nu, nu_u): the same p0, c, roots, centre pressure,
strain and peak when the compliances are an isotropic skeleton's; the mean pressure's series
starts at 1; an anisotropic skeleton changes p0 as the dry superposition says."""
import numpy as np
import pytest

from postproc import mandel
from postproc.mandel_orthotropic import OrthotropicMandel

E, NU, KAPPA, A, SIGMA = 25e6, 0.15, 1e-10 / 9810, 0.03, 3e4


def isotropic(water_storage_1_pa):
    a11 = (1 - NU**2) / E
    a13 = -NU * (1 + NU) / E
    return OrthotropicMandel(a11, a13, a11, water_storage_1_pa, KAPPA, A)


@pytest.mark.parametrize("water", [0.0, 0.42 * 4.6e-10])
def test_isotropic_compliances_give_mandels_closed_form(water):
    m = isotropic(water)
    k_dr = E / (3 * (1 - 2 * NU))
    b = 1 / (1 + water * k_dr)  # incompressible grains, B = 1 / (1 + n C_w K_dr)
    nu_u = mandel.undrained_poisson_ratio(NU, b)
    g = E / (2 * (1 + NU))
    assert m.ratio == pytest.approx((1 - NU) / (nu_u - NU), rel=1e-12)
    assert m.initial_pressure_pa(SIGMA) == pytest.approx(mandel.initial_pressure_pa(SIGMA, NU, b), rel=1e-12)
    c = mandel.consolidation_coefficient(KAPPA * 9810, 9810, g, NU, b)
    assert m.consolidation_coefficient_m2_s == pytest.approx(c, rel=1e-12)
    t = np.array([1e-3, 0.01, 0.08, 0.3, 1.0])
    np.testing.assert_allclose(m.centre_pressure_ratio(t), mandel.centre_pressure_ratio(t, NU, nu_u), rtol=1e-10)
    np.testing.assert_allclose(m.vertical_strain(t, SIGMA), mandel.vertical_strain(t, SIGMA, g, NU, nu_u),
                               rtol=1e-9)
    peak, t_peak = m.peak()
    ref_peak, ref_t = mandel.mandel_cryer_peak(NU, nu_u)
    assert peak == pytest.approx(ref_peak, abs=1e-9) and t_peak == pytest.approx(ref_t, rel=1e-3)


def test_the_mean_pressure_starts_at_p0_and_drains():
    m = isotropic(0.0)
    assert m.mean_pressure_ratio(1e-6) == pytest.approx(1.0, abs=2e-3)
    assert m.mean_pressure_ratio(6.0) < 1e-3


def test_anisotropy_moves_p0_as_the_dry_superposition_says():
    """p0 = a sigma_v / (c + n C_w): a = a33 + a13 the plates' volumetric compliance (lateral stress
    held), c = a11 + 2 a13 + a33 a uniform pore pressure's."""
    m = OrthotropicMandel(4e-8, -0.5e-8, 2.5e-8, 2e-10, KAPPA, A)
    a, c = 2.5e-8 - 0.5e-8, 4e-8 - 1e-8 + 2.5e-8
    assert m.initial_pressure_pa(SIGMA) == pytest.approx(a * SIGMA / (c + 2e-10), rel=1e-12)
    assert m.peak()[0] > 1.0


def test_the_undrained_strain_is_the_series_at_its_start():
    m = isotropic(0.42 * 4.6e-10)
    assert m.undrained_vertical_strain(SIGMA) == pytest.approx(m.vertical_strain(1e-7, SIGMA), rel=2e-3)
    b = 1 / (1 + 0.42 * 4.6e-10 * E / (3 * (1 - 2 * NU)))
    nu_u = mandel.undrained_poisson_ratio(NU, b)
    g = E / (2 * (1 + NU))
    assert m.undrained_vertical_strain(SIGMA) == pytest.approx(mandel.undrained_vertical_strain(SIGMA, g, nu_u), rel=1e-10)
