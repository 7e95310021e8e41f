"""Mandel's problem (Mandel 1953; Cheng & Detournay 1988; Abousleiman et al. 1996, Geotechnique
46(2) 187-195): the LAMMPS-free reference of the Mandel-Cryer effect (docs/METHOD.md section 7).

A long sample -a < x < a, -b < z < b (plane strain, no strain along y) between two rigid,
frictionless, impermeable plates at z = +-b, drained (p = 0) at x = +-a. At t = 0 a total
compressive force 2F per unit length in y is applied to the plates and then held; the plates
stay flat, so the vertical strain eps(t) is uniform in x. Isotropic linear elastic skeleton
(shear modulus G, drained Poisson's ratio nu), incompressible grains (Biot's alpha = 1), pore
fluid compressibility through Skempton's B.

Load normalisation. This module takes the mean vertical total stress increment the plates
apply, sigma_v = 2F / (2a) = F / a (Pa, compression positive). Undrained at t = 0+, the
lateral total stress is zero (sigma_xx = 0 is exact at all times: d sigma_xx / dx = 0 and
sigma_xx = 0 at x = +-a), plane strain gives sigma_yy = nu_u sigma_v, and Skempton's
p = B (mean total stress):

    p0 = (1/3) B (1 + nu_u) sigma_v = B (1 + nu_u) F / (3 a)             (Abousleiman et al. Eq 12)

METHOD.md's "p0 = (2/3) B (1 + nu_u) delta_sigma" is this p0 only if delta_sigma is F/(2a),
half the mean plate stress (the total force 2F read as F); with delta_sigma the plate stress
it is twice too large. The tests check p0 against the undrained elastic response.

    nu_u = (3 nu + B (1 - 2 nu)) / (3 - B (1 - 2 nu))                     (alpha = 1)
    c    = 2 kappa G B^2 (1 - nu) (1 + nu_u)^2 / (9 (1 - nu_u)(nu_u - nu)),  kappa = k / gamma_w
    tan a_n = ((1 - nu) / (nu_u - nu)) a_n,   a_n in ((n - 1) pi, (n - 1/2) pi), n = 1, 2, ...
    p(x, t) / p0 = 2 sum_n sin a_n / (a_n - sin a_n cos a_n) (cos(a_n x / a) - cos a_n) exp(-a_n^2 T)
    eps(t) = (sigma_v / 2G) [(1 - nu) - 2 (1 - nu_u) sum_n sin a_n cos a_n / (a_n - sin a_n cos a_n) exp(-a_n^2 T)]

with T = c t / a^2 and eps the vertical (compressive) strain of the plates (Abousleiman et al.
Eqs 13-16 for u_z / z). Its limits are plane-strain elasticity with nu_u (undrained,
eps = sigma_v (1 - nu_u) / 2G) and with nu (drained, sigma_v (1 - nu) / 2G): the series at
T = 0 sums to (nu_u - nu) / (2 (1 - nu_u)). p(0, t) first rises above p0 (the Mandel-Cryer
effect): mandel_cryer_peak finds the maximum with scipy (brentq on dp/dT = 0).

Pure numpy/scipy: no LAMMPS."""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.optimize import brentq

EXP_CUTOFF = 46.0  # a term with a_n^2 T beyond this is below 1e-20 of the first: left out
MAX_TERMS = 200_000


def undrained_poisson_ratio(nu: float, skempton_b: float) -> float:
    """nu_u = (3 nu + B (1 - 2 nu)) / (3 - B (1 - 2 nu)) for incompressible grains (alpha = 1)."""
    if not (-1.0 < nu < 0.5 and 0.0 < skempton_b <= 1.0):
        raise ValueError(f"need -1 < nu < 0.5 and 0 < B <= 1, got nu={nu}, B={skempton_b}")
    return (3 * nu + skempton_b * (1 - 2 * nu)) / (3 - skempton_b * (1 - 2 * nu))


def consolidation_coefficient(permeability_m_s: float, unit_weight_n_m3: float, shear_modulus_pa: float,
                              nu: float, skempton_b: float) -> float:
    """c (m^2/s) = 2 kappa G B^2 (1 - nu)(1 + nu_u)^2 / (9 (1 - nu_u)(nu_u - nu)), kappa = k/gamma_w
    (Darcy's k in m/s over the water's unit weight: m^2/(Pa s))."""
    nu_u = undrained_poisson_ratio(nu, skempton_b)
    kappa = permeability_m_s / unit_weight_n_m3
    return (2 * kappa * shear_modulus_pa * skempton_b**2 * (1 - nu) * (1 + nu_u)**2
            / (9 * (1 - nu_u) * (nu_u - nu)))


def time_factor(time_s, consolidation_coefficient_m2_s: float, half_width_m: float):
    """T = c t / a^2."""
    return consolidation_coefficient_m2_s * np.asarray(time_s, dtype=float) / half_width_m**2


def initial_pressure_pa(vertical_stress_pa: float, nu: float, skempton_b: float) -> float:
    """p0 = (1/3) B (1 + nu_u) sigma_v, sigma_v = F/a the mean plate stress (see the module docstring)."""
    return skempton_b * (1 + undrained_poisson_ratio(nu, skempton_b)) * vertical_stress_pa / 3.0


def _check_ratios(nu: float, nu_u: float) -> None:
    if not (-1.0 < nu < nu_u <= 0.5 + 1e-12):  # nu_u = 0.5 (B = 1) may come out 0.5 + 1 ulp
        raise ValueError(f"need -1 < nu < nu_u <= 0.5, got nu={nu}, nu_u={nu_u}")


@lru_cache(maxsize=64)
def _roots_cached(k: float, n_terms: int) -> np.ndarray:
    # k > 1: tan a = k a has one root in each ((n-1) pi, (n-1/2) pi)
    # sin a - k a cos a has the roots of tan a = k a without the poles of tan; at the lower end
    # of the bracket it is -k a cos a (< 0 on every branch once divided by cos a), at (n - 1/2) pi
    # it is sin a = +-1: a sign change in each bracket. The first bracket starts off a = 0, the
    # trivial root (f ~ (1 - k) a there).
    def f(a):
        return np.sin(a) - k * a * np.cos(a)

    out = np.empty(n_terms)
    for n in range(1, n_terms + 1):
        lo = (n - 1) * np.pi if n > 1 else 1e-6
        out[n - 1] = brentq(f, lo, (n - 0.5) * np.pi, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    out.setflags(write=False)
    return out


def roots_of_ratio(k: float, n_terms: int) -> np.ndarray:
    """The first n_terms positive roots a_n of tan a = k a, k > 1 (brentq per branch)."""
    if not k > 1.0:
        raise ValueError(f"tan a = k a needs k > 1 for Mandel's roots, got {k}")
    if n_terms < 1:
        raise ValueError(f"need at least one term, got {n_terms}")
    return _roots_cached(float(k), int(n_terms))


def roots(nu: float, nu_u: float, n_terms: int) -> np.ndarray:
    """The first n_terms positive roots a_n of tan a = ((1 - nu)/(nu_u - nu)) a (brentq per branch)."""
    _check_ratios(nu, nu_u)
    return roots_of_ratio((1 - nu) / (nu_u - nu), n_terms)


def terms_needed(time_factor_t: float) -> int:
    """Terms for which a_N^2 T >= EXP_CUTOFF (a_N > (N - 1) pi): the rest is below exp(-46)."""
    if not time_factor_t > 0.0:
        raise ValueError(f"the series needs T > 0 (p = p0 at t = 0+ by definition), got {time_factor_t}")
    n = int(np.ceil(np.sqrt(EXP_CUTOFF / time_factor_t) / np.pi)) + 2
    if n > MAX_TERMS:
        raise ValueError(f"T = {time_factor_t} needs {n} terms, more than {MAX_TERMS}")
    return n


def _series(time_factor_t, nu, nu_u, n_terms):
    t = np.atleast_1d(np.asarray(time_factor_t, dtype=float))
    n = n_terms if n_terms is not None else terms_needed(float(t.min()))
    a = roots(nu, nu_u, n)
    decay = np.exp(-np.outer(t, a**2))  # (times, terms)
    return t, a, decay, np.sin(a), np.cos(a)


def pressure_ratio(x_over_a, time_factor_t, nu: float, nu_u: float, n_terms: int | None = None):
    """p(x, t) / p0: shape (positions, times), without the axis of a scalar x/a or T."""
    x = np.atleast_1d(np.asarray(x_over_a, dtype=float))
    t, a, decay, s, c = _series(time_factor_t, nu, nu_u, n_terms)
    shape = 2 * s / (a - s * c) * (np.cos(np.outer(x, a)) - c)  # (positions, terms)
    out = shape @ decay.T
    if not np.ndim(time_factor_t):
        out = out[:, 0]
    if not np.ndim(x_over_a):
        out = out[0]
    return out if np.ndim(out) else float(out)


def centre_pressure_ratio(time_factor_t, nu: float, nu_u: float, n_terms: int | None = None):
    """p(0, t) / p0 = 2 sum sin a_n (1 - cos a_n) / (a_n - sin a_n cos a_n) exp(-a_n^2 T)."""
    t, a, decay, s, c = _series(time_factor_t, nu, nu_u, n_terms)
    out = decay @ (2 * s * (1 - c) / (a - s * c))
    return out if np.ndim(time_factor_t) else float(out[0])


def _centre_rate(time_factor_t: float, nu: float, nu_u: float) -> float:
    """d(p(0,t)/p0)/dT, term by term."""
    t, a, decay, s, c = _series(time_factor_t, nu, nu_u, None)
    return float(decay[0] @ (-a**2 * 2 * s * (1 - c) / (a - s * c)))


def mandel_cryer_peak(nu: float, nu_u: float) -> tuple[float, float]:
    """(max p(0,t)/p0, T at the maximum): brentq on dp/dT = 0 between T = 1e-4 (still rising)
    and the first T of a log scan where it falls."""
    _check_ratios(nu, nu_u)
    lo = 1e-4
    if _centre_rate(lo, nu, nu_u) <= 0:
        raise ValueError("p(0, t) is not rising at T = 1e-4: no Mandel-Cryer peak found")
    for hi in np.geomspace(2e-4, 2.0, 60):
        if _centre_rate(hi, nu, nu_u) < 0:
            break
        lo = hi
    else:
        raise ValueError("dp(0,t)/dT never turned negative up to T = 2")
    t_peak = brentq(_centre_rate, lo, hi, args=(nu, nu_u), xtol=1e-14, rtol=1e-12)
    return centre_pressure_ratio(t_peak, nu, nu_u), t_peak


def undrained_vertical_strain(vertical_stress_pa: float, shear_modulus_pa: float, nu_u: float) -> float:
    """sigma_v (1 - nu_u) / (2 G): plane strain, sigma_xx = 0, elasticity with nu_u (t = 0+)."""
    return vertical_stress_pa * (1 - nu_u) / (2 * shear_modulus_pa)


def drained_vertical_strain(vertical_stress_pa: float, shear_modulus_pa: float, nu: float) -> float:
    """sigma_v (1 - nu) / (2 G): the same with the drained nu (t -> infinity)."""
    return vertical_stress_pa * (1 - nu) / (2 * shear_modulus_pa)


def vertical_strain(time_factor_t, vertical_stress_pa: float, shear_modulus_pa: float, nu: float, nu_u: float,
                    n_terms: int | None = None):
    """The plates' compressive strain eps(t) = -u_z(b, t) / b (Abousleiman et al. Eq 16)."""
    t, a, decay, s, c = _series(time_factor_t, nu, nu_u, n_terms)
    series = decay @ (s * c / (a - s * c))
    out = vertical_stress_pa / (2 * shear_modulus_pa) * ((1 - nu) - 2 * (1 - nu_u) * series)
    return out if np.ndim(time_factor_t) else float(out[0])


def settlement_m(time_factor_t, vertical_stress_pa: float, shear_modulus_pa: float, nu: float, nu_u: float,
                 height_m: float, n_terms: int | None = None):
    """Shortening of the sample height 2b = height_m between the plates: height_m eps(t)."""
    return height_m * vertical_strain(time_factor_t, vertical_stress_pa, shear_modulus_pa, nu, nu_u, n_terms)
