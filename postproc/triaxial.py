"""Triaxial tests with pore water on the oedometer's six walls: strains, stress invariants, the
undrained cell, the critical state, Skempton's A and B, cyclic liquefaction and the inertial
number (issue 21). Arrays only: no LAMMPS.

Conventions. Compression and contraction are positive (soil mechanics). The six walls are
ordered xlo, xhi, ylo, yhi, zlo, zhi (WALLS); z is the axial direction, x and y the radial
ones. A wall's stress is the total normal stress it carries (force over its area, the pore
pressure's load included); u is the excess pore pressure over the value at the start of the
test (r_u and Skempton's coefficients are written in increments).

Strains (from the walls' positions, box lengths L_i = hi_i - lo_i, V = L_x L_y L_z):
- axial strain: ENGINEERING by default, eps_a = (H_0 - H)/H_0 with H = L_z, the plates'
  distance, as a laboratory reports it (ASTM D7181, ISO 17892-9) and as "10 % axial strain" in
  the issue means it; kind="natural" gives ln(H_0/H);
- volumetric strain eps_v = (V_0 - V)/V_0. With incompressible grains the box's volume change
  is the pore volume's: V_pore = V - V_s, dV_pore = dV.
Stresses (sigma_i the mean of the two walls normal to axis i):
- q = sigma_z - (sigma_x + sigma_y)/2 (total = effective: u is isotropic),
- p = (sigma_x + sigma_y + sigma_z)/3, p' = p - u (Terzaghi), r_u = Delta u / p'_0.
Void ratio with incompressible grains: 1 + e = (1 + e_0)(1 - eps_v).

The undrained cell (docs/METHOD s.7). Sealed faces, incompressible grains, a fluid of
compressibility C_f: the water's volume is the pore volume, C_f = -(1/V_w) dV_w/dp, so
    dp = -dV_box / (V_pore C_f),
uniform, pushing on no grain and loading the walls. Over a finite change the linear form
Delta p = -Delta V / (V_pore,0 C_f) is what the issue states; integrating dp with the current
pore volume gives Delta p = -ln(V_pore/V_pore,0)/C_f (the same to O(C_f Delta p), 5e-5 for
100 kPa of water). A wall of area A sees the fluid as a spring A^2/(V_pore C_f); a servo that
moves it must count that stiffness (implicit_wall_displacement_m).
B (Skempton 1954): an undrained isotropic increment Delta sigma gives Delta u = B Delta sigma;
with a skeleton of drained bulk compressibility C_s and incompressible grains,
    B = 1 / (1 + n C_f / C_s)   (Bishop 1973; the paper's Eq 23),
from n C_f Delta u = C_s (Delta sigma - Delta u): the fluid's and the skeleton's volume changes
are the same.

Skempton's A (Skempton 1954): Delta u = B [Delta sigma_3 + A (Delta sigma_1 - Delta sigma_3)],
so A = (Delta u / B - Delta sigma_3) / (Delta sigma_1 - Delta sigma_3); sigma_1 the axial,
sigma_3 the radial (mean of x and y) total stress. The elastic value from drained moduli: a
skeleton with the compliance (Graham & Houlsby 1983; Wood 1990, s.3.3)
    [d eps_v, d eps_q] = [[1/K, 1/J], [1/J, 1/(3G)]] [d p', d q],  eps_q = (2/3)(eps_a - eps_r),
in a sealed cell: n C_f du = d eps_v = (dp - du)/K + dq/J, so
    du = B (dp + (K/J) dq),  B = 1/(1 + n C_f K),
and with dp = d sigma_3 + (d sigma_1 - d sigma_3)/3, dq = d sigma_1 - d sigma_3:
    A = 1/3 + K/J.
An isotropic skeleton has no coupling (1/J = 0): A = 1/3, whatever K, G and C_f. K and J are
read off two drained probes: K = dp'/d eps_v at constant q, J = dq/d eps_v at constant p'.

The critical state (Roscoe, Schofield & Wroth 1958; Schofield & Wroth 1968; Wood 1990):
shearing at constant q, p' and volume. critical_state detects it as a plateau: over the last
`window` of axial strain, the straight-line trend of q and p' changes each by at most a
fraction of its mean and eps_v by at most an absolute tolerance; M = q/p' there (the window's
means). Triaxial compression: sin phi = 3 M / (6 + M) (extension: 3 M / (6 - M)). The critical
state line e = Gamma - lambda ln p' across tests (a straight-line fit with its residual).
A test that ends still dilating or contracting gives an estimate of M by stress-dilatancy,
q/p' = M - d eps_v/d eps_q (Taylor 1948; original Cam clay), eps_q = eps_a - eps_v/3.

Cyclic loading (undrained, stress-controlled, period T): the cycles elapsed N = (t - t_0)/T;
CSR = q_amplitude / (2 p'_0) (Seed & Lee 1966; sigma_d / (2 sigma'_3c) for isotropic
consolidation); liquefaction at the first N at which r_u >= r_u,liq (0.95 here) or the
double-amplitude axial strain over the last period reaches DA_liq (5 %, Ishihara 1993;
ASTM D5311 uses 5 % DA too); across tests N_liq = a CSR^(-1/b), i.e. CSR = (N/a)^(-b), b about
0.34 for clean sands (Idriss & Boulanger 2008, EERI MNO-12, from laboratory curves).

Quasi-static shearing (GDR MiDi 2004; da Cruz et al. 2005): the inertial number
    I = gamma_dot d sqrt(rho_s / p'),
gamma_dot the shear strain rate, here the largest engineering shear strain rate of the
triaxial strain rate, eps_dot_1 - eps_dot_3 = (3 eps_dot_a - eps_dot_v)/2 (1.5 eps_dot_a at
constant volume, more as the sample dilates); I < 1e-3 is the quasi-static regime."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .geometry import WALLS
QUASI_STATIC_INERTIAL_NUMBER = 1e-3  # GDR MiDi (2004): below it, rate-independent
R_U_LIQUEFACTION = 0.95
DA_STRAIN_LIQUEFACTION = 0.05  # double amplitude axial strain (Ishihara 1993; ASTM D5311)
IDRISS_BOULANGER_B = 0.34  # CRR ~ N^(-b), clean sand (Idriss & Boulanger 2008)
# Largest shear strain rate over the axial one, (3 - eps_dot_v/eps_dot_a)/2: 1.5 at constant
# volume; 2.0 covers a dilatancy rate -eps_dot_v/eps_dot_a up to 1, past a dense sand's peak.
SHEAR_PER_AXIAL_BOUND = 2.0


# ---------------------------------------------------------------- strains and stresses

def _walls(array, name: str) -> np.ndarray:
    a = np.asarray(array, dtype=float)
    if a.ndim == 1:
        a = a[np.newaxis, :]
    if a.ndim != 2 or a.shape[1] != 6:
        raise ValueError(f"{name} must have 6 columns {WALLS}, got shape {np.shape(array)}")
    return a


def box_lengths_m(wall_positions_m) -> np.ndarray:
    """L_x, L_y, L_z (columns) from the walls' positions (columns xlo xhi ylo yhi zlo zhi)."""
    w = _walls(wall_positions_m, "wall positions")
    lengths = w[:, 1::2] - w[:, 0::2]
    if np.any(lengths <= 0):
        raise ValueError("every hi wall must lie above its lo wall")
    return lengths


def box_volume_m3(wall_positions_m) -> np.ndarray:
    """V = L_x L_y L_z."""
    return np.prod(box_lengths_m(wall_positions_m), axis=1)


def axial_strain(wall_positions_m, kind: str = "engineering") -> np.ndarray:
    """eps_a from the plates' distance H = z_hi - z_lo, relative to the first record:
    engineering (H_0 - H)/H_0 (default, as a laboratory reports it) or natural ln(H_0/H)."""
    h = box_lengths_m(wall_positions_m)[:, 2]
    if kind == "engineering":
        return (h[0] - h) / h[0]
    if kind == "natural":
        return np.log(h[0] / h)
    raise ValueError(f"kind must be 'engineering' or 'natural', got {kind!r}")


def radial_strain(wall_positions_m, kind: str = "engineering") -> np.ndarray:
    """eps_r: the mean of the x and y strains, each from its walls' distance as axial_strain."""
    lengths = box_lengths_m(wall_positions_m)[:, :2]
    if kind == "engineering":
        return np.mean((lengths[0] - lengths) / lengths[0], axis=1)
    if kind == "natural":
        return np.mean(np.log(lengths[0] / lengths), axis=1)
    raise ValueError(f"kind must be 'engineering' or 'natural', got {kind!r}")


def volumetric_strain(wall_positions_m, kind: str = "engineering") -> np.ndarray:
    """eps_v = (V_0 - V)/V_0 (engineering, default; incompressible grains: the pore volume's
    change over the initial box volume) or ln(V_0/V) (natural)."""
    v = box_volume_m3(wall_positions_m)
    if kind == "engineering":
        return (v[0] - v) / v[0]
    if kind == "natural":
        return np.log(v[0] / v)
    raise ValueError(f"kind must be 'engineering' or 'natural', got {kind!r}")


def void_ratio(initial_void_ratio: float, volumetric_strain_) -> np.ndarray:
    """e = e_0 - (1 + e_0) eps_v: incompressible grains, V_s constant, 1 + e = V / V_s."""
    return initial_void_ratio - (1.0 + initial_void_ratio) * np.asarray(volumetric_strain_, dtype=float)


def principal_stresses_pa(wall_stresses_pa) -> np.ndarray:
    """sigma_x, sigma_y, sigma_z (columns): the mean of the two walls normal to each axis."""
    s = _walls(wall_stresses_pa, "wall stresses")
    return 0.5 * (s[:, 0::2] + s[:, 1::2])


def deviator_stress_pa(wall_stresses_pa) -> np.ndarray:
    """q = sigma_z - (sigma_x + sigma_y)/2; total and effective q are the same (u is isotropic)."""
    s = principal_stresses_pa(wall_stresses_pa)
    return s[:, 2] - 0.5 * (s[:, 0] + s[:, 1])


def mean_stress_pa(wall_stresses_pa) -> np.ndarray:
    """p = (sigma_x + sigma_y + sigma_z)/3 (total)."""
    return np.mean(principal_stresses_pa(wall_stresses_pa), axis=1)


def mean_effective_stress_pa(wall_stresses_pa, pore_pressure_pa) -> np.ndarray:
    """p' = p - u (Terzaghi); u the pore pressure the walls' total stresses include."""
    return mean_stress_pa(wall_stresses_pa) - np.asarray(pore_pressure_pa, dtype=float)


def pore_pressure_ratio(excess_pore_pressure_pa, initial_mean_effective_stress_pa: float) -> np.ndarray:
    """r_u = Delta u / p'_0: 1 when the effective stress is gone (liquefaction)."""
    if not initial_mean_effective_stress_pa > 0:
        raise ValueError("p'_0 must be positive")
    return np.asarray(excess_pore_pressure_pa, dtype=float) / initial_mean_effective_stress_pa


# ---------------------------------------------------------------- the undrained cell

def undrained_pore_pressure_pa(box_volume_m3_, initial_pore_volume_m3: float, fluid_compressibility_1_pa: float,
                               exact: bool = False) -> np.ndarray:
    """Excess pore pressure of the sealed cell from the box volume (first record = reference):
    Delta p = -(V - V_0) / (V_pore,0 C_f) (linear, the issue's form), or with exact=True
    Delta p = -ln(V_pore / V_pore,0) / C_f, dp = -dV/(V_pore C_f) integrated with the current pore
    volume (incompressible grains: dV_pore = dV). Uniform in the cell."""
    v = np.asarray(box_volume_m3_, dtype=float)
    if not (initial_pore_volume_m3 > 0 and fluid_compressibility_1_pa > 0):
        raise ValueError("pore volume and fluid compressibility must be positive")
    dv = v - v[0]
    if exact:
        pore = initial_pore_volume_m3 + dv
        if np.any(pore <= 0):
            raise ValueError("the pore volume would vanish")
        return -np.log(pore / initial_pore_volume_m3) / fluid_compressibility_1_pa
    return -dv / (initial_pore_volume_m3 * fluid_compressibility_1_pa)


def pore_pressure_step_pa(pore_pressure_pa: float, box_volume_old_m3: float, box_volume_new_m3: float,
                          pore_volume_new_m3: float, fluid_compressibility_1_pa: float) -> float:
    """One implicit (backward Euler) step of dp = -dV/(V_pore C_f): the pressure at the new
    state, with the new state's pore volume, p_new = p - (V_new - V_old)/(V_pore,new C_f).
    Summed over small steps it converges to the exact (logarithmic) form."""
    if not (pore_volume_new_m3 > 0 and fluid_compressibility_1_pa > 0):
        raise ValueError("pore volume and fluid compressibility must be positive")
    return pore_pressure_pa - (box_volume_new_m3 - box_volume_old_m3) / (pore_volume_new_m3
                                                                         * fluid_compressibility_1_pa)


def cell_face_stiffness_n_m(face_area_m2: float, pore_volume_m3: float, fluid_compressibility_1_pa: float) -> float:
    """The sealed fluid as a spring on one face of area A moving along its normal:
    dF = A dp = A (A dx) / (V_pore C_f), k_f = A^2 / (V_pore C_f) (METHOD s.7)."""
    return face_area_m2**2 / (pore_volume_m3 * fluid_compressibility_1_pa)


def implicit_wall_displacement_m(target_total_stress_pa: float, effective_stress_pa: float, pore_pressure_pa: float,
                                 face_area_m2: float, skeleton_stiffness_n_m: float, pore_volume_m3: float,
                                 fluid_compressibility_1_pa: float, relaxation: float = 1.0) -> float:
    """Inward displacement of a servoed wall that brings its total stress sigma' + p to the
    target, both the skeleton (its wall contacts' stiffness k_s) and the fluid (k_f =
    A^2/(V_pore C_f)) counted: linearised, sigma_total(dx) = sigma' + p + (k_s + k_f) dx / A, so
        dx = relaxation * A (sigma_target - sigma' - p) / (k_s + k_f).
    Exact in one step for a linear skeleton (relaxation 1); an explicit servo that leaves k_f
    out overshoots by (k_s + k_f)/k_s, which diverges once that passes 2."""
    if not 0 < relaxation <= 1:
        raise ValueError("relaxation must lie in (0, 1]")
    k_fluid = cell_face_stiffness_n_m(face_area_m2, pore_volume_m3, fluid_compressibility_1_pa)
    error = target_total_stress_pa - effective_stress_pa - pore_pressure_pa
    return relaxation * face_area_m2 * error / (skeleton_stiffness_n_m + k_fluid)


def b_value(delta_pore_pressure_pa: float, delta_cell_stress_pa: float) -> float:
    """Skempton's B = Delta u / Delta sigma of an undrained isotropic increment."""
    if delta_cell_stress_pa == 0:
        raise ValueError("the isotropic increment must not be zero")
    return delta_pore_pressure_pa / delta_cell_stress_pa


def b_value_theory(porosity: float, fluid_compressibility_1_pa: float, skeleton_compressibility_1_pa: float) -> float:
    """B = 1 / (1 + n C_f / C_s), incompressible grains, C_s the drained bulk compressibility."""
    if not (0 < porosity < 1 and fluid_compressibility_1_pa >= 0 and skeleton_compressibility_1_pa > 0):
        raise ValueError("need 0 < n < 1, C_f >= 0 and C_s > 0")
    return 1.0 / (1.0 + porosity * fluid_compressibility_1_pa / skeleton_compressibility_1_pa)


def drained_bulk_compressibility_1_pa(volumetric_strain_increment: float, delta_mean_effective_stress_pa: float) -> float:
    """C_s = (dV/V_0) / dp' of a drained isotropic increment (the paper's Eq 22)."""
    if delta_mean_effective_stress_pa == 0:
        raise ValueError("the stress increment must not be zero")
    return volumetric_strain_increment / delta_mean_effective_stress_pa


# ---------------------------------------------------------------- Skempton's A

def skempton_a(delta_pore_pressure_pa, delta_sigma_1_pa, delta_sigma_3_pa, b: float = 1.0):
    """A from Delta u = B [Delta sigma_3 + A (Delta sigma_1 - Delta sigma_3)] (Skempton 1954)."""
    du, d1, d3 = (np.asarray(x, dtype=float) for x in (delta_pore_pressure_pa, delta_sigma_1_pa, delta_sigma_3_pa))
    if not b > 0:
        raise ValueError("B must be positive")
    with np.errstate(divide="ignore", invalid="ignore"):
        a = (du / b - d3) / (d1 - d3)
    return a if a.ndim else float(a)


def axial_radial_stresses_pa(wall_stresses_pa) -> tuple[np.ndarray, np.ndarray]:
    """sigma_1 = sigma_z (axial), sigma_3 = (sigma_x + sigma_y)/2 (radial), total."""
    s = principal_stresses_pa(wall_stresses_pa)
    return s[:, 2], 0.5 * (s[:, 0] + s[:, 1])


def skempton_a_at_failure(wall_stresses_pa, excess_pore_pressure_pa, b: float = 1.0) -> float:
    """A_f at failure, taken at the peak deviator stress, increments from the first record."""
    s1, s3 = axial_radial_stresses_pa(wall_stresses_pa)
    u = np.asarray(excess_pore_pressure_pa, dtype=float)
    i = int(np.argmax(s1 - s3))
    if i == 0:
        raise ValueError("the deviator stress never rises above its first value")
    return float(skempton_a(u[i] - u[0], s1[i] - s1[0], s3[i] - s3[0], b))


def skempton_a_initial(axial_strain_, wall_stresses_pa, excess_pore_pressure_pa, b: float = 1.0,
                       strain_limit: float = 1e-4, min_points: int = 3) -> float:
    """A over the first strain_limit (0.01 %) of axial strain: the least-squares slope, through
    the origin, of Delta u / B - Delta sigma_3 against Delta sigma_1 - Delta sigma_3 over the
    records with eps_a <= strain_limit (the elastic response, to compare with
    skempton_a_elastic)."""
    eps = np.asarray(axial_strain_, dtype=float)
    s1, s3 = axial_radial_stresses_pa(wall_stresses_pa)
    u = np.asarray(excess_pore_pressure_pa, dtype=float)
    keep = (eps - eps[0]) <= strain_limit
    keep[0] = False  # the reference itself carries no increment
    if np.count_nonzero(keep) < min_points:
        raise ValueError(f"fewer than {min_points} records within the first {strain_limit} of axial strain")
    x = (s1 - s3 - (s1[0] - s3[0]))[keep]
    y = ((u - u[0]) / b - (s3 - s3[0]))[keep]
    slope, *_ = np.linalg.lstsq(x[:, np.newaxis], y, rcond=None)
    return float(slope[0])


def skempton_a_elastic(bulk_modulus_pa: float | None = None, coupling_modulus_pa: float = math.inf) -> float:
    """A = 1/3 + K/J of a linear elastic skeleton in a sealed cell (module docstring): K the
    drained bulk modulus (dp'/d eps_v at constant q), J the coupling modulus (dq/d eps_v at
    constant p'); an isotropic skeleton (J infinite) gives 1/3, whatever K."""
    if math.isinf(coupling_modulus_pa):
        return 1.0 / 3.0
    if bulk_modulus_pa is None or not bulk_modulus_pa > 0:
        raise ValueError("a finite coupling modulus needs the drained bulk modulus")
    return 1.0 / 3.0 + bulk_modulus_pa / coupling_modulus_pa


# ---------------------------------------------------------------- the critical state

def friction_angle_deg(stress_ratio_m, mode: str = "compression"):
    """phi from M = q/p' in triaxial compression, sin phi = 3M/(6 + M), or extension,
    sin phi = 3M/(6 - M) (M as a positive number), Mohr-Coulomb (Wood 1990, s.7.3)."""
    m = np.asarray(stress_ratio_m, dtype=float)
    if mode == "compression":
        s = 3 * m / (6 + m)
    elif mode == "extension":
        s = 3 * m / (6 - m)
    else:
        raise ValueError(f"mode must be 'compression' or 'extension', got {mode!r}")
    if np.any((s < 0) | (s > 1)):
        raise ValueError("the stress ratio is outside the Mohr-Coulomb range")
    phi = np.degrees(np.arcsin(s))
    return phi if phi.ndim else float(phi)


def stress_ratio_from_friction_angle(phi_deg, mode: str = "compression"):
    """The inverse: M = 6 sin phi / (3 - sin phi) (compression), 6 sin phi / (3 + sin phi) (extension)."""
    s = np.sin(np.radians(np.asarray(phi_deg, dtype=float)))
    if mode == "compression":
        m = 6 * s / (3 - s)
    elif mode == "extension":
        m = 6 * s / (3 + s)
    else:
        raise ValueError(f"mode must be 'compression' or 'extension', got {mode!r}")
    return m if m.ndim else float(m)


@dataclass(frozen=True)
class PeakState:
    """The largest mobilised stress ratio of a test (and the largest q, which a drained test
    reaches later, as p' grows)."""
    stress_ratio: float  # (q/p')_max
    phi_deg: float  # from it, compression
    index: int  # record of (q/p')_max
    q_peak_pa: float  # max q
    q_peak_index: int


def peak_state(deviator_stress_pa_, mean_effective_stress_pa_) -> PeakState:
    """phi_peak from the largest q/p' (the mobilised friction: max sigma'_1/sigma'_3 in
    compression) and q_peak, the largest q. Records with p' <= 0 are left out."""
    q = np.asarray(deviator_stress_pa_, dtype=float)
    p = np.asarray(mean_effective_stress_pa_, dtype=float)
    eta = np.where(p > 0, q / np.where(p > 0, p, 1.0), -np.inf)
    i = int(np.argmax(eta))
    if not np.isfinite(eta[i]) or eta[i] <= 0:
        raise ValueError("no record with positive q/p'")
    j = int(np.argmax(q))
    return PeakState(float(eta[i]), friction_angle_deg(eta[i]), i, float(q[j]), j)


@dataclass(frozen=True)
class CriticalState:
    """The plateau critical_state found: window means and the trends that passed."""
    stress_ratio_m: float  # mean q / mean p' over the window
    q_pa: float
    p_eff_pa: float
    volumetric_strain: float
    phi_deg: float  # compression
    window_start: float  # axial strain
    window_end: float
    q_change: float  # trend over the window / mean q
    p_eff_change: float  # trend over the window / mean p'
    volumetric_change: float  # trend of eps_v over the window (absolute)
    points: int


def critical_state(axial_strain_, deviator_stress_pa_, mean_effective_stress_pa_, volumetric_strain_,
                   window: float = 0.05, q_tolerance: float = 0.05, p_tolerance: float = 0.05,
                   volume_tolerance: float = 0.002, min_points: int = 5) -> CriticalState | None:
    """The critical state as a plateau at the end of a test, or None if it is not reached.

    Over the last `window` of axial strain (eps_a >= eps_end - window) a straight line is fitted
    (least squares) to q, p' and eps_v against eps_a; its change across the window must be
    within q_tolerance * mean q, p_tolerance * mean p' and volume_tolerance (absolute). The
    straight-line trend, not the scatter, decides: DEM records fluctuate about a plateau, and a
    curve still rising or dilating shows a trend. M = mean q / mean p' over the window.
    None also when the test is shorter than the window or has fewer than min_points in it."""
    eps = np.asarray(axial_strain_, dtype=float)
    q = np.asarray(deviator_stress_pa_, dtype=float)
    p = np.asarray(mean_effective_stress_pa_, dtype=float)
    ev = np.asarray(volumetric_strain_, dtype=float)
    if not (eps.shape == q.shape == p.shape == ev.shape) or eps.ndim != 1:
        raise ValueError("strain, q, p' and eps_v must be 1D arrays of the same length")
    end = eps[-1]
    if end - np.min(eps) < window:
        return None
    sel = eps >= end - window
    if np.count_nonzero(sel) < min_points:
        return None
    x = eps[sel]
    span = float(x.max() - x.min())
    q_mean, p_mean = float(np.mean(q[sel])), float(np.mean(p[sel]))
    if not (q_mean > 0 and p_mean > 0):
        return None
    q_change = np.polyfit(x, q[sel], 1)[0] * span / q_mean
    p_change = np.polyfit(x, p[sel], 1)[0] * span / p_mean
    v_change = np.polyfit(x, ev[sel], 1)[0] * span
    if abs(q_change) > q_tolerance or abs(p_change) > p_tolerance or abs(v_change) > volume_tolerance:
        return None
    m = q_mean / p_mean
    return CriticalState(m, q_mean, p_mean, float(np.mean(ev[sel])), friction_angle_deg(m), float(x.min()),
                         float(end), float(q_change), float(p_change), float(v_change), int(np.count_nonzero(sel)))


def shear_strain(axial_strain_, volumetric_strain_) -> np.ndarray:
    """Triaxial shear strain eps_q = (2/3)(eps_a - eps_r) = eps_a - eps_v/3 (eps_r from
    eps_v = eps_a + 2 eps_r)."""
    return np.asarray(axial_strain_, dtype=float) - np.asarray(volumetric_strain_, dtype=float) / 3.0


def stress_dilatancy_ratio(axial_strain_, deviator_stress_pa_, mean_effective_stress_pa_, volumetric_strain_,
                           window: float = 0.10, min_points: int = 5) -> float | None:
    """M estimated from the end of a test that has not reached the critical state, by the
    stress-dilatancy rule of Taylor (1948) and the original Cam clay (Schofield & Wroth 1968):
    q/p' = M - d eps_v / d eps_q. Over the last `window` of axial strain, M = mean q/p' plus the
    slope of eps_v against eps_q (a straight-line fit; contraction positive, so a dilating sample
    has a negative slope and its q/p' lies above M). Total strains stand for the plastic ones: the
    elastic parts are small once the sample flows. An estimate, with the rule's own error (other
    flow rules, e.g. Rowe's, weigh the dilatancy differently); None when the window is not there."""
    eps = np.asarray(axial_strain_, dtype=float)
    q = np.asarray(deviator_stress_pa_, dtype=float)
    p = np.asarray(mean_effective_stress_pa_, dtype=float)
    ev = np.asarray(volumetric_strain_, dtype=float)
    if eps[-1] - np.min(eps) < window:
        return None
    sel = eps >= eps[-1] - window
    if np.count_nonzero(sel) < min_points or np.any(p[sel] <= 0):
        return None
    dilatancy = np.polyfit(shear_strain(eps[sel], ev[sel]), ev[sel], 1)[0]
    return float(np.mean(q[sel] / p[sel]) + dilatancy)


@dataclass(frozen=True)
class CriticalStateLine:
    """e = Gamma - lambda ln p' (p' in kPa, so Gamma is e at p' = 1 kPa)."""
    lambda_: float
    gamma: float  # e at 1 kPa
    residual_rms: float  # of e about the line
    points: int

    def void_ratio(self, p_eff_pa):
        return self.gamma - self.lambda_ * np.log(np.asarray(p_eff_pa, dtype=float) / 1e3)


def critical_state_line(p_eff_pa, void_ratio_) -> CriticalStateLine:
    """Straight-line fit of the critical void ratios against ln p' across tests (numpy.polyfit);
    the residual is the RMS of e about it (0 for two points: say so when reporting)."""
    p = np.asarray(p_eff_pa, dtype=float)
    e = np.asarray(void_ratio_, dtype=float)
    if p.shape != e.shape or p.size < 2 or np.any(p <= 0):
        raise ValueError("need two or more critical states with p' > 0")
    slope, intercept = np.polyfit(np.log(p / 1e3), e, 1)
    residual = e - (intercept + slope * np.log(p / 1e3))
    return CriticalStateLine(float(-slope), float(intercept), float(np.sqrt(np.mean(residual**2))), int(p.size))


# ---------------------------------------------------------------- cyclic loading

def cycles_elapsed(time_s, period_s: float, start_s: float = 0.0) -> np.ndarray:
    """N = (t - t_0)/T, fractional: the cycle in progress is floor(N) + 1 (cycle_index)."""
    if not period_s > 0:
        raise ValueError("the period must be positive")
    return (np.asarray(time_s, dtype=float) - start_s) / period_s


def cycle_index(time_s, period_s: float, start_s: float = 0.0) -> np.ndarray:
    """The 1-based cycle each record belongs to (a record at exactly N = k closes cycle k)."""
    n = cycles_elapsed(time_s, period_s, start_s)
    return np.maximum(np.ceil(n - 1e-12), 1).astype(int)


def double_amplitude_strain(axial_strain_, cycles_elapsed_) -> np.ndarray:
    """Max minus min axial strain within each complete cycle k = 1, 2, ... (records with
    k - 1 <= N <= k, the cycle's end points included)."""
    eps = np.asarray(axial_strain_, dtype=float)
    n = np.asarray(cycles_elapsed_, dtype=float)
    complete = int(np.floor(n[-1] + 1e-12))
    out = np.full(complete, np.nan)
    for k in range(1, complete + 1):
        sel = (n >= k - 1 - 1e-12) & (n <= k + 1e-12)
        if np.any(sel):
            out[k - 1] = eps[sel].max() - eps[sel].min()
    return out


def trailing_double_amplitude(axial_strain_, cycles_elapsed_) -> np.ndarray:
    """At each record, max minus min axial strain over the last period (N - 1, N]: a DA strain
    that can be read at any time, not only at a cycle's end."""
    eps = np.asarray(axial_strain_, dtype=float)
    n = np.asarray(cycles_elapsed_, dtype=float)
    start = np.searchsorted(n, n - 1.0, side="left")
    return np.array([eps[s:i + 1].max() - eps[s:i + 1].min() for i, s in enumerate(start)])


@dataclass(frozen=True)
class Liquefaction:
    n_liq: float  # cycles elapsed, fractional
    criterion: str  # "r_u" or "double_amplitude"
    index: int  # first record at or past it


def liquefaction_cycle(cycles_elapsed_, pore_pressure_ratio_, axial_strain_, r_u_liq: float = R_U_LIQUEFACTION,
                       da_liq: float = DA_STRAIN_LIQUEFACTION) -> Liquefaction | None:
    """The first N at which r_u >= r_u_liq (N interpolated linearly between the two records
    that bracket the crossing) or the trailing double-amplitude strain >= da_liq (N of the first
    record past it), whichever comes first; None if neither is reached."""
    n = np.asarray(cycles_elapsed_, dtype=float)
    ru = np.asarray(pore_pressure_ratio_, dtype=float)
    candidates = []
    hit = np.nonzero(ru >= r_u_liq)[0]
    if hit.size:
        i = int(hit[0])
        n_cross = n[i] if i == 0 else float(np.interp(r_u_liq, [ru[i - 1], ru[i]], [n[i - 1], n[i]]))
        candidates.append(Liquefaction(float(n_cross), "r_u", i))
    da = trailing_double_amplitude(axial_strain_, n)
    hit = np.nonzero(da >= da_liq)[0]
    if hit.size:
        i = int(hit[0])
        candidates.append(Liquefaction(float(n[i]), "double_amplitude", i))
    return min(candidates, key=lambda c: c.n_liq) if candidates else None


def cyclic_stress_ratio(q_amplitude_pa, initial_mean_effective_stress_pa: float):
    """CSR = q_amplitude / (2 p'_0) (sigma_d / (2 sigma'_3c), isotropic consolidation)."""
    if not initial_mean_effective_stress_pa > 0:
        raise ValueError("p'_0 must be positive")
    return np.asarray(q_amplitude_pa, dtype=float) / (2.0 * initial_mean_effective_stress_pa)


@dataclass(frozen=True)
class LiquefactionCurve:
    """N_liq = a CSR^(-1/b), equivalently CSR = (N_liq/a)^(-b)."""
    a: float
    b: float
    residual_rms_ln_n: float  # of ln N_liq about the fit
    points: int

    def cycles(self, csr):
        return self.a * np.asarray(csr, dtype=float) ** (-1.0 / self.b)

    def csr(self, n_liq):
        return (np.asarray(n_liq, dtype=float) / self.a) ** (-self.b)


def fit_liquefaction_curve(csr, n_liq) -> LiquefactionCurve:
    """ln N = ln a - (1/b) ln CSR by least squares (numpy.polyfit) over the tests that
    liquefied; b about 0.34 for clean sand (Idriss & Boulanger 2008) is the anchor to report
    beside it."""
    x = np.asarray(csr, dtype=float)
    n = np.asarray(n_liq, dtype=float)
    if x.shape != n.shape or x.size < 2 or np.any(x <= 0) or np.any(n <= 0):
        raise ValueError("need two or more tests with CSR > 0 and N_liq > 0")
    if np.unique(x).size < 2:
        raise ValueError("need two or more distinct CSR values")
    slope, intercept = np.polyfit(np.log(x), np.log(n), 1)
    if not slope < 0:
        raise ValueError("N_liq does not fall as CSR grows: no power law to fit")
    residual = np.log(n) - (intercept + slope * np.log(x))
    return LiquefactionCurve(float(np.exp(intercept)), float(-1.0 / slope), float(np.sqrt(np.mean(residual**2))),
                             int(x.size))


# ---------------------------------------------------------------- quasi-static shearing

def inertial_number(shear_strain_rate_1_s, mean_diameter_m: float, grain_density_kg_m3: float, mean_effective_stress_pa):
    """I = gamma_dot d sqrt(rho_s / p') (GDR MiDi 2004). Infinite where p' <= 0."""
    rate = np.abs(np.asarray(shear_strain_rate_1_s, dtype=float))
    p = np.asarray(mean_effective_stress_pa, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        i = np.where(p > 0, rate * mean_diameter_m * np.sqrt(grain_density_kg_m3 / np.where(p > 0, p, 1.0)), np.inf)
    return i if i.ndim else float(i)


def triaxial_shear_strain_rate(axial_strain_rate_1_s, volumetric_strain_rate_1_s):
    """The largest engineering shear strain rate, eps_dot_1 - eps_dot_3 = (3 eps_dot_a - eps_dot_v)/2
    (eps_dot_r = (eps_dot_v - eps_dot_a)/2)."""
    return 0.5 * (3.0 * np.asarray(axial_strain_rate_1_s, dtype=float) - np.asarray(volumetric_strain_rate_1_s,
                                                                                     dtype=float))


def record_inertial_numbers(time_s, axial_strain_, volumetric_strain_, mean_effective_stress_pa_,
                            mean_diameter_m: float, grain_density_kg_m3: float) -> np.ndarray:
    """I of each record, the strain rates from the records (numpy.gradient, second order).
    Pass NATURAL strains (ln(H_0/H), ln(V_0/V)): their rates are the deformation rates; the
    engineering strains' rates are low by H/H_0 (V/V_0)."""
    t = np.asarray(time_s, dtype=float)
    if t.size < 2:
        raise ValueError("need two or more records")
    rate_a = np.gradient(np.asarray(axial_strain_, dtype=float), t)
    rate_v = np.gradient(np.asarray(volumetric_strain_, dtype=float), t)
    return inertial_number(triaxial_shear_strain_rate(rate_a, rate_v), mean_diameter_m, grain_density_kg_m3,
                           mean_effective_stress_pa_)


def max_axial_strain_rate_1_s(mean_diameter_m: float, grain_density_kg_m3: float, min_mean_effective_stress_pa: float,
                              inertial_limit: float = QUASI_STATIC_INERTIAL_NUMBER,
                              shear_per_axial: float = SHEAR_PER_AXIAL_BOUND) -> float:
    """The largest axial strain rate whose inertial number stays below the limit at the lowest
    p' of the test: eps_dot_a = I_lim / (s d sqrt(rho_s / p'_min)), s = gamma_dot / eps_dot_a
    (1.5 at constant volume; SHEAR_PER_AXIAL_BOUND covers dilating samples)."""
    if not (min_mean_effective_stress_pa > 0 and inertial_limit > 0 and shear_per_axial > 0):
        raise ValueError("p'_min, the limit and the shear ratio must be positive")
    return inertial_limit / (shear_per_axial * mean_diameter_m
                             * math.sqrt(grain_density_kg_m3 / min_mean_effective_stress_pa))


def min_cyclic_period_s(axial_strain_amplitude: float, mean_diameter_m: float, grain_density_kg_m3: float,
                        min_mean_effective_stress_pa: float, inertial_limit: float = QUASI_STATIC_INERTIAL_NUMBER,
                        shear_per_axial: float = SHEAR_PER_AXIAL_BOUND) -> float:
    """The shortest period of a sinusoid of single axial strain amplitude eps_amp that keeps I
    below the limit: its largest rate is 2 pi eps_amp / T, so T >= 2 pi eps_amp / eps_dot_max.
    Near liquefaction p' -> 0 and I grows without bound: p'_min is the lowest p' the test must
    still resolve (e.g. (1 - r_u,liq) p'_0)."""
    if not axial_strain_amplitude > 0:
        raise ValueError("the strain amplitude must be positive")
    rate = max_axial_strain_rate_1_s(mean_diameter_m, grain_density_kg_m3, min_mean_effective_stress_pa,
                                     inertial_limit, shear_per_axial)
    return 2.0 * math.pi * axial_strain_amplitude / rate


class QuasiStaticError(ValueError):
    """A requested rate or period would leave the quasi-static regime."""


def check_axial_strain_rate(axial_strain_rate_1_s: float, mean_diameter_m: float, grain_density_kg_m3: float,
                            min_mean_effective_stress_pa: float, inertial_limit: float = QUASI_STATIC_INERTIAL_NUMBER,
                            shear_per_axial: float = SHEAR_PER_AXIAL_BOUND) -> float:
    """Refuse (QuasiStaticError, naming both numbers) a rate above max_axial_strain_rate_1_s,
    before any DEM step; returns the inertial number the rate gives at p'_min otherwise."""
    limit = max_axial_strain_rate_1_s(mean_diameter_m, grain_density_kg_m3, min_mean_effective_stress_pa,
                                      inertial_limit, shear_per_axial)
    if abs(axial_strain_rate_1_s) > limit:
        raise QuasiStaticError(f"axial strain rate {axial_strain_rate_1_s:.4g} 1/s is above {limit:.4g} 1/s, the largest "
                               f"that keeps the inertial number below {inertial_limit:g} at p' = "
                               f"{min_mean_effective_stress_pa:.4g} Pa")
    return float(inertial_number(shear_per_axial * axial_strain_rate_1_s, mean_diameter_m, grain_density_kg_m3,
                                 min_mean_effective_stress_pa))


def check_cyclic_period(period_s: float, axial_strain_amplitude: float, mean_diameter_m: float,
                        grain_density_kg_m3: float, min_mean_effective_stress_pa: float,
                        inertial_limit: float = QUASI_STATIC_INERTIAL_NUMBER,
                        shear_per_axial: float = SHEAR_PER_AXIAL_BOUND) -> float:
    """Refuse (QuasiStaticError) a period below min_cyclic_period_s; returns the largest
    inertial number of the sinusoid at p'_min otherwise."""
    shortest = min_cyclic_period_s(axial_strain_amplitude, mean_diameter_m, grain_density_kg_m3,
                                   min_mean_effective_stress_pa, inertial_limit, shear_per_axial)
    if period_s < shortest:
        raise QuasiStaticError(f"period {period_s:.4g} s is below {shortest:.4g} s, the shortest that keeps the inertial "
                               f"number below {inertial_limit:g} for an axial strain amplitude of "
                               f"{axial_strain_amplitude:g} at p' = {min_mean_effective_stress_pa:.4g} Pa")
    peak_rate = 2.0 * math.pi * axial_strain_amplitude / period_s
    return float(inertial_number(shear_per_axial * peak_rate, mean_diameter_m, grain_density_kg_m3,
                                 min_mean_effective_stress_pa))
