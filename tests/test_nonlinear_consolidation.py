"""postproc.nonlinear_consolidation against closed forms: Terzaghi's series for a linear curve (one
and two drained faces), the similarity solution's sqrt(t) law at early times and the curve's own
final settlement for a non-linear one."""
import numpy as np
import pytest

from postproc import terzaghi
from postproc.nonlinear_consolidation import consolidate, curve

M_V, H, K, U0, S0 = 5e-8, 0.06, 1e-10 / 9810.0, 1e5, 1e4
TIMES = np.array([50, 120, 250, 450, 750, 1200, 3000, 9500, 45000.0])


@pytest.mark.parametrize("both", [False, True])
def test_linear_curve_is_terzaghi(both):
    sigma = np.array([S0, S0 + 2 * U0])
    r = consolidate(sigma, M_V * (sigma - S0), S0, U0, H, K, TIMES, both_faces=both)
    u_dem = r["settlement_m"] / (M_V * U0 * H)
    u_terz = terzaghi.degree_of_consolidation(terzaghi.time_factor(TIMES, K / M_V, H / (2 if both else 1)))
    assert np.max(np.abs(u_dem - u_terz)) < 2e-4
    assert r["final_settlement_m"] == pytest.approx(M_V * U0 * H, rel=1e-12)


def _soft_start():
    """A curve soft at low stress: m_v three times higher below 30 kPa than above."""
    sigma = np.array([S0, 3e4, 6e4, 1.1e5, 2.2e5])
    slopes = np.array([3, 1, 1, 1]) * M_V
    return sigma, np.r_[0.0, np.cumsum(slopes * np.diff(sigma))]


def test_early_settlement_grows_as_root_time():
    """Semi-infinite at early times: s(t) = A sqrt(t) for any curve (Boltzmann's similarity)."""
    sigma, strain = _soft_start()
    t = np.array([1.0, 4.0, 16.0])
    s = consolidate(sigma, strain, S0, U0, H, K, t, cells=800)["settlement_m"]
    assert s[1] / s[0] == pytest.approx(2.0, rel=5e-3)
    assert s[2] / s[1] == pytest.approx(2.0, rel=5e-3)


def test_non_linear_curve_ends_at_its_own_settlement_and_leads_terzaghi():
    sigma, strain = _soft_start()
    r = consolidate(sigma, strain, S0, U0, H, K, TIMES)
    f, _ = curve(sigma, strain)
    s_f = H * (f(S0 + U0) - f(S0))
    assert r["final_settlement_m"] == pytest.approx(s_f, rel=1e-12)
    assert r["settlement_m"][-1] / s_f == pytest.approx(1.0, abs=2e-3)
    # soft where the stress is low (the drained face at first): ahead of Terzaghi with the secant m_v
    m_secant = s_f / (H * U0)
    u_terz = terzaghi.degree_of_consolidation(terzaghi.time_factor(TIMES, K / m_secant, H))
    assert r["settlement_m"][0] / s_f > u_terz[0] * 1.05
