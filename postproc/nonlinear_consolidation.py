"""1D consolidation of a skeleton with a measured loading curve eps(sigma') (docs/method.md s.12):
Terzaghi's problem with m_v(sigma') = d eps / d sigma' instead of one secant, to tell the
skeleton's own non-linearity from the coupling's error in a DEM run.

Water balance per unit volume (grains incompressible, the water's compressibility C_w):

    d eps/dt - n C_w du/dt = -d/dz ((k/gamma_w) du/dz),   eps = f(sigma_total - u),

eps the compression, u the excess pore pressure, sealed at z = 0 (or drained, both_faces), drained
at z = H (u = 0 at the face, reached through half a cell). Finite volumes on `cells` equal cells
in space (the method of lines), scipy's BDF in time. With a linear curve it is Terzaghi's
(tests/test_nonlinear_consolidation.py)."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import PchipInterpolator
from scipy.integrate import solve_ivp


def curve(sigma_pa, strain):
    """eps(sigma') through the measured points, monotone (PCHIP), and its slope m_v(sigma');
    beyond the points: the end slopes."""
    sigma_pa, strain = np.asarray(sigma_pa, float), np.asarray(strain, float)
    order = np.argsort(sigma_pa)
    inner = PchipInterpolator(sigma_pa[order], strain[order], extrapolate=False)
    slope = inner.derivative()
    lo, hi = sigma_pa[order][[0, -1]]

    def f(s):
        s = np.asarray(s, float)
        c = np.clip(s, lo, hi)
        return inner(c) + slope(lo) * np.minimum(s - lo, 0) + slope(hi) * np.maximum(s - hi, 0)

    def df(s):
        return slope(np.clip(np.asarray(s, float), lo, hi))
    return f, df


def _laplacian(cells: int, h_m: float, both_faces: bool) -> sp.csr_matrix:
    """-d/dz (d/dz) on the cells (per unit conductivity): sealed or drained at z = 0, drained at H."""
    main = np.full(cells, 2.0)
    main[0] = 3.0 if both_faces else 1.0  # a drained face through half a cell: 2 / h^2
    main[-1] = 3.0
    off = -np.ones(cells - 1)
    return sp.diags([off, main, off], [-1, 0, 1], format="csr") / h_m**2


def consolidate(sigma_pa, strain, sigma_start_pa: float, u0_pa: float, height_m: float, conductivity_m2_pa_s: float,
                times_s, both_faces: bool = False, water_storage_1_pa: float = 0.0, cells: int = 200) -> dict:
    """Settlement at times_s (m) of a sample seated at sigma_start_pa, loaded undrained to a uniform
    excess u0_pa (the total stress sigma_start + u0: the skeleton starts at the seating stress),
    conductivity k / gamma_w (m2/(Pa s)); also the profiles u(z) at those times and the final
    settlement (u = 0 everywhere)."""
    f, df = curve(sigma_pa, strain)
    h = height_m / cells
    total = sigma_start_pa + u0_pa
    lap = conductivity_m2_pa_s * _laplacian(cells, h, both_faces)
    eps0 = float(f(sigma_start_pa))
    times_s = np.asarray(times_s, float)

    def rate(_t, u):  # (m_v(sigma') + n C_w) du/dt = -lap u
        return -(lap @ u) / (df(total - u) + water_storage_1_pa)

    def jacobian(_t, u):  # the storage's own dependence on u left out: BDF needs only an approximation
        return sp.diags(1.0 / (df(total - u) + water_storage_1_pa)) @ (-lap)

    sol = solve_ivp(rate, (0.0, float(times_s.max())), np.full(cells, float(u0_pa)), method="BDF", t_eval=times_s,
                    jac=jacobian, rtol=1e-8, atol=1e-6 * abs(u0_pa), first_step=1e-6 * float(times_s[times_s > 0].min()))
    if not sol.success:
        raise RuntimeError(f"non-linear consolidation did not integrate: {sol.message}")
    settle = np.array([h * np.sum(f(total - u) - eps0) for u in sol.y.T])
    return dict(settlement_m=settle, profiles=sol.y.T, z_m=(np.arange(cells) + 0.5) * h,
                final_settlement_m=float(height_m * (f(total) - eps0)))
