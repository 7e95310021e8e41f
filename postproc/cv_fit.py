"""c_v read off the settlement-time curve of one load step, as a laboratory does (ASTM D2435,
ISO 17892-5): Casagrande's log-time and Taylor's root-time constructions.

Both take the times t (s, increasing, > 0) and settlements s (m) of one step and the
drainage path d (Eq 41: H for one drained face, H/2 for two) and return c_v = T_v d^2 / t at
a chosen degree of consolidation, with T_v from Terzaghi's U(T_v) (Eq 44):
- Casagrande: c_v = 0.197 d^2 / t50 (T_v at U = 50 %);
- Taylor: c_v = 0.848 d^2 / t90 (T_v at U = 90 %).
Both constructions rest on the early part of Eq 44 being a parabola, U = 2 sqrt(T_v / pi)
(to 0.1 % up to U = 0.5), which is what fixes the corrected zero whatever settlement occurred
at once (an immediate, undrained settlement). The curve between the samples is a cubic
spline (in log t for Casagrande, in sqrt t for Taylor); crossings are found with brentq.

Each returns a small dataclass with c_v, the time read off and the construction lines as
points, so plots can draw them."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

T_V_50 = 0.197  # T_v at U = 50 % (Eq 44; 0.1967 to four digits)
T_V_90 = 0.848  # T_v at U = 90 % (Eq 44; 0.8481)
TAYLOR_RATIO_ASTM = 1.15  # abscissa ratio of Taylor's second line (ASTM D2435)
# The same ratio from Eq 44 itself: sqrt(T_v90) over the sqrt(T_v) at which the initial
# parabola U = 2 sqrt(T_v/pi) reaches 0.9. 1.15 is this rounded; on an exact Terzaghi curve it
# puts the crossing at U = 0.897 and c_v 1.5 % high (tests/test_cv_fit.py shows both).
TAYLOR_RATIO_EQ44 = 1.1546021
MIN_POINTS = 6


class CurveError(ValueError):
    """The settlement-time curve cannot carry the construction."""


def _check_curve(time_s, settlement_m) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(time_s, dtype=float)
    s = np.asarray(settlement_m, dtype=float)
    if t.ndim != 1 or t.shape != s.shape:
        raise CurveError("times and settlements must be 1D arrays of the same length")
    if t.size < MIN_POINTS:
        raise CurveError(f"need at least {MIN_POINTS} points on the curve, got {t.size}")
    if not np.all(np.isfinite(t)) or not np.all(np.isfinite(s)):
        raise CurveError("times and settlements must be finite")
    if t[0] <= 0 or np.any(np.diff(t) <= 0):
        raise CurveError("times must be positive and strictly increasing")
    if np.any(np.diff(s) < 0) or s[-1] <= s[0]:
        raise CurveError("settlement must not decrease and must grow over the step")
    return t, s


def _first_crossing(f, x) -> float:
    """First root of f between sample abscissae x, where f goes from >= 0 to < 0."""
    v = np.array([f(xi) for xi in x])
    idx = np.nonzero((v[:-1] >= 0) & (v[1:] < 0))[0]
    if idx.size == 0:
        raise CurveError("the construction line never meets the curve")
    i = idx[0]
    if v[i] == 0:
        return float(x[i])
    return brentq(f, x[i], x[i + 1], xtol=1e-12 * abs(x[i + 1]), rtol=1e-14)


@dataclass(frozen=True)
class Casagrande:
    """Casagrande's log-time construction. Lines as (log10 t, s) point pairs."""
    c_v_m2_s: float
    t50_s: float
    d0_m: float  # corrected zero (start of primary consolidation)
    d50_m: float
    d100_m: float  # end of primary consolidation
    t1_s: float  # the pair t1, 4 t1 that fixed d0
    inflection_log10_t: float
    tangent_line: tuple  # ((x0, x1), (s0, s1)): tangent at the inflection up to d100
    tail_line: tuple  # ((x0, x1), (s0, s1)): asymptote of the end of the curve, from d100


def casagrande(time_s, settlement_m, drainage_path_m: float, tail: str = "flat", tail_points: int = 3,
               t1_s: float | None = None, max_early_degree: float = 0.5) -> Casagrande:
    """c_v = 0.197 d^2 / t50 by Casagrande's log-time construction.

    - d0: on the early parabola s = d0 + a sqrt(t), s(4 t1) - s(t1) = s(t1) - d0, so
      d0 = s(t1) - (s(4 t1) - s(t1)); t1 is the first time unless given, and 4 t1 must still
      lie below max_early_degree (about U = 0.5) for the parabola to hold.
    - d100: where the tangent at the inflection (the steepest point of s against log t) meets
      the asymptote of the end of the curve. tail = "flat" (a DEM curve: no secondary
      compression) takes the asymptote horizontal through the last point, so d100 is the last
      settlement and the step must run to the end of primary consolidation (on exact curves of
      10-30 points, U = 0.995 at the last time leaves c_v 1.1-1.2 % high, 0.999 0.2-0.4 %).
      tail = "sloped" (secondary compression) fits a straight line on log t through the last
      `tail_points` points, which must all lie on it: a primary curve still creeping towards
      U = 1 is not a line, and fitting one there puts d100 too low.
      Either way, a last segment (flat) or tail line (sloped) rising at half the inflection's
      slope or more is refused: the step has not reached the end of primary consolidation.
    - d50 = (d0 + d100) / 2, t50 where the curve (spline in log t) crosses d50."""
    t, s = _check_curve(time_s, settlement_m)
    if not drainage_path_m > 0:
        raise CurveError("drainage path must be positive")
    if tail not in ("flat", "sloped"):
        raise CurveError(f"tail must be 'flat' or 'sloped', got {tail!r}")
    if not 2 <= tail_points <= t.size - 3:
        raise CurveError(f"tail_points must lie in [2, {t.size - 3}]")
    x = np.log10(t)
    curve = CubicSpline(x, s)
    slope = curve.derivative()

    # Inflection: the largest slope on log t, at an interior root of s'' or a sample.
    candidates = np.r_[x, [r for r in curve.derivative(2).roots(extrapolate=False) if x[0] < r < x[-1]]]
    x_inf = float(candidates[np.argmax(slope(candidates))])
    s_inf, m_inf = float(curve(x_inf)), float(slope(x_inf))
    if m_inf <= 0:
        raise CurveError("the curve has no rising part on log t")

    if tail == "flat":
        b, a = 0.0, float(s[-1])  # s = a + b log10 t
        tail_start = x[-1]
        end_slope = (s[-1] - s[-2]) / (x[-1] - x[-2])
    else:
        tail_start = x[-tail_points]
        b, a = np.polyfit(x[-tail_points:], s[-tail_points:], 1)
        end_slope = b
    if tail_start <= x_inf or end_slope >= 0.5 * m_inf:
        raise CurveError("the end of the curve is still on its steep part: the step does not reach the end "
                         "of primary consolidation")
    x100 = (a - s_inf + m_inf * x_inf) / (m_inf - b)
    d100 = float(a + b * x100)

    t1 = float(t[0] if t1_s is None else t1_s)
    if not (t[0] <= t1 and 4 * t1 <= t[-1]):
        raise CurveError("t1 and 4 t1 must both lie within the curve's times")
    s1, s4 = float(curve(np.log10(t1))), float(curve(np.log10(4 * t1)))
    d0 = s1 - (s4 - s1)
    if not d0 < d100:
        raise CurveError("d0 is not below d100: the curve cannot be constructed")
    if (s4 - d0) / (d100 - d0) > max_early_degree:
        raise CurveError(f"4 t1 is at U = {(s4 - d0) / (d100 - d0):.2f}, past the early parabolic part "
                         f"(U <= {max_early_degree}): the curve starts too late")
    d50 = 0.5 * (d0 + d100)
    x50 = _first_crossing(lambda xx: d50 - float(curve(xx)), x)
    t50 = 10.0**x50
    return Casagrande(T_V_50 * drainage_path_m**2 / t50, t50, d0, d50, d100, t1, x_inf,
                      ((x_inf - (s_inf - d0) / m_inf, x100), (d0, d100)),
                      ((x100, x[-1]), (d100, a + b * x[-1])))


@dataclass(frozen=True)
class Taylor:
    """Taylor's root-time construction. Lines as (sqrt t, s) point pairs."""
    c_v_m2_s: float
    t90_s: float
    d0_m: float  # corrected zero: the initial line at t = 0
    d90_m: float
    early_points: int  # how many of the first points the initial line was fitted to
    abscissa_ratio: float
    initial_line: tuple  # ((0, x1), (d0, s1)): sqrt t (s^0.5) and s (m)
    ratio_line: tuple  # ((0, sqrt t90), (d0, d90))


def taylor(time_s, settlement_m, drainage_path_m: float, abscissa_ratio: float = TAYLOR_RATIO_ASTM,
           max_early_degree: float = 0.5) -> Taylor:
    """c_v = 0.848 d^2 / t90 by Taylor's root-time construction.

    - The initial straight line s = d0 + a sqrt(t) is fitted (least squares) to the first
      points up to about U = max_early_degree, U reckoned from its own zero d0 to the last
      settlement (the curve must end past 90 %); d0 is its corrected zero.
    - The second line from d0 has abscissae abscissa_ratio times the first's,
      s = d0 + (a / ratio) sqrt(t); where it meets the curve (spline in sqrt t) is sqrt(t90).
    abscissa_ratio: ASTM's 1.15 by default; TAYLOR_RATIO_EQ44 is the exact value for Eq 44."""
    t, s = _check_curve(time_s, settlement_m)
    if not drainage_path_m > 0:
        raise CurveError("drainage path must be positive")
    if not abscissa_ratio > 1:
        raise CurveError("the abscissa ratio must exceed 1")
    x = np.sqrt(t)
    k = 3
    for _ in range(20):  # the early set and its zero d0 fix each other: iterate to a fixed set
        a, d0 = np.polyfit(x[:k], s[:k], 1)
        if not a > 0:
            raise CurveError("the early part of the curve does not rise on sqrt t")
        early = int(np.sum((s - d0) <= max_early_degree * (s[-1] - d0)))
        if early < 3:
            raise CurveError("fewer than 3 points on the early straight part of the curve: "
                             "the curve starts too late")
        if early == k:
            break
        k = early
    else:
        raise CurveError("the early straight part of the curve does not settle")
    curve = CubicSpline(x, s)
    line_slope = a / abscissa_ratio
    try:
        x90 = _first_crossing(lambda xx: float(curve(xx)) - (d0 + line_slope * xx), x)
    except CurveError:
        raise CurveError("the curve never reaches the 90 % line: the step must run past U = 90 %") from None
    d90 = d0 + line_slope * x90
    return Taylor(T_V_90 * drainage_path_m**2 / x90**2, x90**2, float(d0), float(d90), k, abscissa_ratio,
                  ((0.0, x[k - 1]), (float(d0), float(d0 + a * x[k - 1]))), ((0.0, x90), (float(d0), float(d90))))
