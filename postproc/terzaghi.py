"""Terzaghi's 1D consolidation, single drainage (Eqs 40-44; the paper's Eq 43 prints
1 - U for the settlement ratio, a typo: s(t) = s_f U(T_v))."""
from __future__ import annotations

import numpy as np

N_TERMS = 4000  # enough for T_v >= 1e-6 at 1e-9 accuracy


def _modes(n_terms: int = N_TERMS) -> np.ndarray:
    return 0.5 * np.pi * (2 * np.arange(n_terms) + 1)  # M = pi/2 (2m + 1)


def time_factor(time_s, c_v_m2_s: float, drainage_path_m: float):
    """T_v = c_v t / d^2 (Eq 41)."""
    return c_v_m2_s * np.asarray(time_s, dtype=float) / drainage_path_m**2


def consolidation_coefficient(permeability_m_s: float, m_v_m2_n: float, unit_weight_n_m3: float) -> float:
    """c_v = k / (m_v gamma_w) (Eq 41)."""
    return permeability_m_s / (m_v_m2_n * unit_weight_n_m3)


def final_settlement(m_v_m2_n: float, u_initial_pa: float, height_m: float) -> float:
    """s_f = m_v u_i H (Eq 42)."""
    return m_v_m2_n * u_initial_pa * height_m


def degree_of_consolidation(time_factor_tv):
    """U(T_v) = 1 - sum 2/M^2 exp(-M^2 T_v) (Eq 44)."""
    t = np.atleast_1d(np.asarray(time_factor_tv, dtype=float))
    m = _modes()
    u = 1.0 - np.sum(2.0 / m**2 * np.exp(-np.outer(t, m**2)), axis=1)
    return u if np.ndim(time_factor_tv) else float(u[0])


def pore_pressure_ratio(depth_ratio, time_factor_tv: float):
    """u_e / u_i at depth z/d from the drained face (Eq 40)."""
    z = np.atleast_1d(np.asarray(depth_ratio, dtype=float))
    m = _modes()
    terms = 2.0 / m * np.exp(-m**2 * time_factor_tv)
    u = np.sin(np.outer(z, m)) @ terms
    return u if np.ndim(depth_ratio) else float(u[0])


def layer_average_ratio(depth_top: float, depth_bottom: float, time_factor_tv: float) -> float:
    """Eq 40 averaged exactly over a layer between depths z1 < z2 (as fractions of d):
    (1/(z2 - z1)) int sin(M z) dz = (cos M z1 - cos M z2) / (M (z2 - z1))."""
    if not 0.0 <= depth_top < depth_bottom <= 1.0 + 1e-12:
        raise ValueError(f"layer depths must satisfy 0 <= z1 < z2 <= 1, got {depth_top}, {depth_bottom}")
    m = _modes()
    weights = (np.cos(m * depth_top) - np.cos(m * depth_bottom)) / (m * (depth_bottom - depth_top))
    return float(np.sum(2.0 / m * np.exp(-m**2 * time_factor_tv) * weights))


def time_for_degree(target_u: float) -> float:
    """T_v at which U reaches target_u (brentq on Eq 44)."""
    from scipy.optimize import brentq

    return brentq(lambda t: degree_of_consolidation(t) - target_u, 1e-8, 10.0, xtol=1e-12)
