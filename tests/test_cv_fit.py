"""Casagrande's and Taylor's c_v constructions (postproc/cv_fit.py) on exact Terzaghi curves
(Eq 44), with an immediate settlement, for double drainage, with secondary compression, and
on curves they cannot read."""
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from postproc import cv_fit, terzaghi

C_V = 2.2783e-7  # m2/s, Table 2
HEIGHT = 0.015
S_F = 6.65e-5  # m, about m_v u_i H for Table 2


def terzaghi_curve(points, drainage="top", u_start=0.05, u_end=0.999, offset_m=0.0):
    """s(t) = offset + s_f U(T_v) (Eq 44) at log-spaced times from U = u_start to u_end."""
    d = terzaghi.drainage_path(HEIGHT, drainage)
    tv = np.geomspace(terzaghi.time_for_degree(u_start), terzaghi.time_for_degree(u_end), points)
    return tv * d**2 / C_V, offset_m + S_F * terzaghi.degree_of_consolidation(tv), d


def test_textbook_constants_are_eq44():
    # 0.197 and 0.848 are T_v at U = 50 % and 90 % of Eq 44, rounded to three digits
    assert round(terzaghi.time_for_degree(0.5), 3) == cv_fit.T_V_50
    assert round(terzaghi.time_for_degree(0.9), 3) == cv_fit.T_V_90
    # Taylor's ratio: sqrt(T_v90) over the sqrt(T_v) at which 2 sqrt(T_v/pi) = 0.9
    ratio = np.sqrt(terzaghi.time_for_degree(0.9)) / (0.9 * np.sqrt(np.pi) / 2)
    assert cv_fit.TAYLOR_RATIO_EQ44 == pytest.approx(ratio, rel=1e-7)
    assert round(ratio, 2) == cv_fit.TAYLOR_RATIO_ASTM


def _astm_taylor_bias():
    """c_v from Taylor's 1.15 line over the true c_v on the exact curve: the line
    U = (2/sqrt(pi)) sqrt(T_v)/1.15 meets Eq 44 below U = 0.9, at T_v = x^2; c_v = 0.848 d^2/t."""
    from scipy.optimize import brentq
    x = brentq(lambda x: terzaghi.degree_of_consolidation(x * x) - 2 / np.sqrt(np.pi) * x / 1.15, 0.5, 1.2)
    return cv_fit.T_V_90 / x**2


@pytest.mark.parametrize("points", [10, 13, 20, 30])
@pytest.mark.parametrize("offset_m", [0.0, 0.3 * S_F])
@pytest.mark.parametrize("drainage", ["top", "both"])
def test_exact_curve_gives_input_cv(points, offset_m, drainage):
    t, s, d = terzaghi_curve(points, drainage, offset_m=offset_m)
    cas = cv_fit.casagrande(t, s, d)
    assert cas.c_v_m2_s == pytest.approx(C_V, rel=0.01)
    assert cas.d0_m == pytest.approx(offset_m, abs=1e-4 * S_F)  # the immediate settlement is not primary
    assert cas.d100_m == s[-1]  # flat tail: the asymptote through the last point
    tay = cv_fit.taylor(t, s, d, abscissa_ratio=cv_fit.TAYLOR_RATIO_EQ44)
    assert tay.c_v_m2_s == pytest.approx(C_V, rel=0.01)
    assert tay.d0_m == pytest.approx(offset_m, abs=1e-3 * S_F)
    # ASTM's 1.15: the whole difference is the rounding of the ratio, as Eq 44 predicts
    astm = cv_fit.taylor(t, s, d)
    assert astm.c_v_m2_s / tay.c_v_m2_s == pytest.approx(_astm_taylor_bias(), rel=1e-3)


def test_loose_scene_stage_times():
    # The loose scene's 13 stage times (T_v 0.0102 to 3.05, U 0.114 to 0.9995)
    times = np.array([10, 30, 70, 120, 200, 300, 450, 650, 900, 1300, 1800, 2400, 3000.0])
    tv = terzaghi.time_factor(times, C_V, HEIGHT)
    s = S_F * terzaghi.degree_of_consolidation(tv)
    assert cv_fit.casagrande(times, s, HEIGHT).c_v_m2_s == pytest.approx(C_V, rel=0.01)
    assert cv_fit.taylor(times, s, HEIGHT, cv_fit.TAYLOR_RATIO_EQ44).c_v_m2_s == pytest.approx(C_V, rel=0.01)


def test_construction_lines_are_consistent():
    t, s, d = terzaghi_curve(20, offset_m=0.1 * S_F)
    cas = cv_fit.casagrande(t, s, d)
    (x0, x1), (s0, s1) = cas.tangent_line
    assert (s0, s1) == (cas.d0_m, cas.d100_m)
    (tx0, tx1), (ts0, ts1) = cas.tail_line
    assert (tx0, ts0) == pytest.approx((x1, s1), rel=1e-12)  # the two lines meet at d100
    assert cas.d50_m == pytest.approx(0.5 * (cas.d0_m + cas.d100_m), rel=1e-14)
    # t50 on the exact curve is where U = 0.5 (to the spline's accuracy)
    u50 = terzaghi.degree_of_consolidation(terzaghi.time_factor(cas.t50_s, C_V, d))
    assert u50 == pytest.approx(0.5 * (cas.d100_m - cas.d0_m) / S_F, abs=2e-3)
    # the tangent is the exact curve's at its inflection on log t
    tv_inf = minimize_scalar(lambda lt: -np.exp(lt) * np.sum(2 * np.exp(-terzaghi._modes(200)**2 * np.exp(lt))),
                             bounds=(-3, 1), method="bounded", options={"xatol": 1e-10}).x
    slope_exact = np.log(10) * np.exp(tv_inf) * np.sum(2 * np.exp(-terzaghi._modes(200)**2 * np.exp(tv_inf))) * S_F
    assert (s1 - s0) / (x1 - x0) == pytest.approx(slope_exact, rel=2e-3)
    tay = cv_fit.taylor(t, s, d, cv_fit.TAYLOR_RATIO_EQ44)
    (_, rx), (r0, r1) = tay.ratio_line
    assert rx**2 == pytest.approx(tay.t90_s, rel=1e-12) and (r0, r1) == (tay.d0_m, tay.d90_m)
    u90 = (tay.d90_m - tay.d0_m) / S_F
    assert u90 == pytest.approx(terzaghi.degree_of_consolidation(terzaghi.time_factor(tay.t90_s, C_V, d)), abs=1e-3)
    assert u90 == pytest.approx(0.9, abs=3e-3)


def test_sloped_tail_of_secondary_compression():
    # Secondary compression after T_v = 3 at C_alpha = 5 % of s_f per decade, 20 times up to
    # T_v = 30. The sloped tail recovers the secondary line; d100 is where the inflection
    # tangent meets it, both known without the spline (the tangent of the exact curve).
    c_alpha = 0.05 * S_F
    tv = np.geomspace(terzaghi.time_for_degree(0.05), 30.0, 20)
    t = tv * HEIGHT**2 / C_V
    s = S_F * terzaghi.degree_of_consolidation(tv) + c_alpha * np.log10(np.maximum(tv, 3.0) / 3.0)
    cas = cv_fit.casagrande(t, s, HEIGHT, tail="sloped")
    (tx0, tx1), (ts0, ts1) = cas.tail_line
    assert (ts1 - ts0) / (tx1 - tx0) == pytest.approx(c_alpha, rel=1e-3)
    pure = cv_fit.casagrande(t[:16], S_F * terzaghi.degree_of_consolidation(tv[:16]), HEIGHT)  # no secondary
    (px0, px1), (ps0, ps1) = pure.tangent_line
    m = (ps1 - ps0) / (px1 - px0)
    x_p = np.log10(3.0 * HEIGHT**2 / C_V)
    # tangent s = S_F + m (x - px1) meets the secondary line s = S_F + c_alpha (x - x_p)
    x100 = (m * px1 - c_alpha * x_p) / (m - c_alpha)
    assert cas.d100_m == pytest.approx(S_F + c_alpha * (x100 - x_p), rel=1e-3)
    assert cas.d100_m < S_F  # the secondary line extended back passes below s_f
    # a flat asymptote through the last point would count the secondary compression as primary
    flat = cv_fit.casagrande(t, s, HEIGHT, tail="flat")
    assert flat.d100_m == s[-1]
    assert abs(cas.c_v_m2_s / C_V - 1) < abs(flat.c_v_m2_s / C_V - 1)


def test_sloped_tail_on_a_primary_curve_puts_d100_low():
    # Why "flat" is the default for DEM curves: the last points of a pure primary curve still
    # creep towards U = 1, and a line fitted through them, extended back to the tangent,
    # passes below s_f (d100 low, c_v high); the flat asymptote takes the last settlement.
    t, s, d = terzaghi_curve(30, u_end=0.9999)
    flat = cv_fit.casagrande(t, s, d, tail="flat")
    sloped = cv_fit.casagrande(t, s, d, tail="sloped")
    assert flat.d100_m == s[-1]
    assert flat.c_v_m2_s == pytest.approx(C_V, rel=0.01)
    assert sloped.d100_m < 0.995 * S_F and sloped.c_v_m2_s > 1.01 * C_V


@pytest.mark.parametrize("method", [cv_fit.casagrande, cv_fit.taylor])
def test_unreadable_curves(method):
    t, s, d = terzaghi_curve(12)
    with pytest.raises(cv_fit.CurveError, match="at least"):
        method(t[:5], s[:5], d)
    with pytest.raises(cv_fit.CurveError, match="increasing"):
        method(t[::-1], s, d)
    with pytest.raises(cv_fit.CurveError, match="decrease"):
        method(t, s[::-1], d)
    s_noisy = s.copy()
    s_noisy[6] = s_noisy[5] - 1e-9
    with pytest.raises(cv_fit.CurveError, match="decrease"):
        method(t, s_noisy, d)
    with pytest.raises(cv_fit.CurveError, match="positive"):
        method(t - t[0], s, d)
    t80, s80, _ = terzaghi_curve(12, u_end=0.8)  # never reaches 90 %
    with pytest.raises(cv_fit.CurveError, match="90 %|primary"):
        method(t80, s80, d)
    t_late, s_late, _ = terzaghi_curve(12, u_start=0.6)  # no early parabolic part
    with pytest.raises(cv_fit.CurveError, match="too late"):
        method(t_late, s_late, d)
    with pytest.raises(cv_fit.CurveError):
        method(t, s, 0.0)
