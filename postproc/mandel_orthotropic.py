"""Mandel's problem on an orthotropic skeleton aligned with the axes (plane strain): the closed
form of postproc/mandel.py rewritten in the skeleton's measured compliances, for a DEM sample
whose fabric is not isotropic (docs/method.md s.12, docs/validation.md).

The drained plane-strain compliances (eps_yy = 0; compression positive, effective stresses,
incompressible grains):

    eps_xx = a11 s'_xx + a13 s'_zz,     eps_zz = a13 s'_xx + a33 s'_zz.

As in the isotropic problem, the lateral total stress increment is zero everywhere (s'_xx = -p)
and the plates keep eps_zz(t) uniform, their force fixed: mean over x of s_zz = sigma_v. Then
eps_zz = a33 sigma_v - (a33 + a13) pbar(t), pbar the mean of p over the width, and the water
balance with the water's storage n C_w is

    S dp/dt + D dpbar/dt = kappa d2p/dx2,   S = a11 - a13^2 / a33 + n C_w,   D = (a33 + a13)^2 / a33,

p = 0 at x = +-a. It is the isotropic problem's equation with c = kappa / S and the roots of
tan a = k a, k = (S + D) / D (isotropic: (1 - nu) / (nu_u - nu)), so its series are the isotropic
ones with those two numbers; the undrained start (no flow, the water's compression) is

    p0 = (a33 + a13) sigma_v / (S + D)   (S + D = a11 + 2 a13 + a33 + n C_w).

With an isotropic skeleton (a11 = a33 = (1 - nu^2)/E, a13 = -nu (1 + nu)/E) this is
postproc/mandel.py term by term (tests/test_mandel_orthotropic.py). Pure numpy/scipy."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from postproc import mandel


@dataclass(frozen=True)
class OrthotropicMandel:
    a11_1_pa: float  # lateral compliance, eps_xx per s'_xx
    a13_1_pa: float  # cross compliance (negative for a Poisson effect)
    a33_1_pa: float  # vertical compliance, eps_zz per s'_zz
    water_storage_1_pa: float  # n C_w
    conductivity_m2_pa_s: float  # kappa = k / gamma_w
    half_width_m: float

    @property
    def storage_1_pa(self) -> float:
        """S: the pore volume's change per unit p at fixed vertical strain, s_xx fixed."""
        return self.a11_1_pa - self.a13_1_pa**2 / self.a33_1_pa + self.water_storage_1_pa

    @property
    def coupling_1_pa(self) -> float:
        """D: the plates' load shedding onto the water through the mean pressure."""
        return (self.a33_1_pa + self.a13_1_pa) ** 2 / self.a33_1_pa

    @property
    def ratio(self) -> float:
        """k of tan a = k a."""
        return (self.storage_1_pa + self.coupling_1_pa) / self.coupling_1_pa

    @property
    def consolidation_coefficient_m2_s(self) -> float:
        return self.conductivity_m2_pa_s / self.storage_1_pa

    def time_factor(self, time_s):
        return self.consolidation_coefficient_m2_s * np.asarray(time_s, float) / self.half_width_m**2

    def initial_pressure_pa(self, vertical_stress_pa: float) -> float:
        return (self.a33_1_pa + self.a13_1_pa) * vertical_stress_pa / (self.storage_1_pa + self.coupling_1_pa)

    def _terms(self, time_factor_t):
        t = np.atleast_1d(np.asarray(time_factor_t, float))
        a = mandel.roots_of_ratio(self.ratio, mandel.terms_needed(float(t.min())))
        return t, a, np.exp(-np.outer(t, a**2)), np.sin(a), np.cos(a)

    def centre_pressure_ratio(self, time_factor_t):
        """p(0, t) / p0."""
        t, a, decay, s, c = self._terms(time_factor_t)
        out = decay @ (2 * s * (1 - c) / (a - s * c))
        return out if np.ndim(time_factor_t) else float(out[0])

    def mean_pressure_ratio(self, time_factor_t):
        """pbar(t) / p0, the mean over the width of 2 sin a (cos(a x/a) - cos a) / (a - sin a cos a)."""
        t, a, decay, s, c = self._terms(time_factor_t)
        out = decay @ (2 * s * (s / a - c) / (a - s * c))
        return out if np.ndim(time_factor_t) else float(out[0])

    def vertical_strain(self, time_factor_t, vertical_stress_pa: float):
        """eps_zz(t) = a33 sigma_v - (a33 + a13) pbar(t)."""
        p0 = self.initial_pressure_pa(vertical_stress_pa)
        return (self.a33_1_pa * vertical_stress_pa
                - (self.a33_1_pa + self.a13_1_pa) * p0 * self.mean_pressure_ratio(time_factor_t))

    def undrained_vertical_strain(self, vertical_stress_pa: float) -> float:
        """eps_zz(0+) = a33 sigma_v - (a33 + a13) p0 (the series' mean is p0 at T = 0)."""
        return (self.a33_1_pa * vertical_stress_pa
                - (self.a33_1_pa + self.a13_1_pa) * self.initial_pressure_pa(vertical_stress_pa))

    def peak(self) -> tuple[float, float]:
        """(max p(0,t)/p0, T there): scipy's bounded scalar minimiser over log10 T in [-4, 0.3]."""
        best = minimize_scalar(lambda lg: -self.centre_pressure_ratio(10.0**lg), bounds=(-4.0, 0.3),
                               method="bounded", options={"xatol": 1e-7})
        return -float(best.fun), float(10.0**best.x)
