#!/usr/bin/env python
"""postproc/mandel.py against an independent numpy evaluation of Mandel's series (bisection on
tan a = k a per branch, no scipy): roots, p(0,T)/p0 at a few T, the Mandel-Cryer peak against nu,
the strain series' T = 0 limit (docs/validation.md, the grid). No LAMMPS."""
import sys
from functools import lru_cache

import numpy as np
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent.parent))
from postproc import mandel as M

@lru_cache(maxsize=None)
def roots_np(nu, nuu, n):
    """tan a = k a on each branch ((i - 1) pi, (i - 1/2) pi), by bisection, vectorised over branches."""
    k = (1 - nu) / (nuu - nu)
    i = np.arange(1, n + 1)
    lo = (i - 1) * np.pi + 1e-9
    hi = (i - 0.5) * np.pi - 1e-12
    for _ in range(200):   # tan a - k a goes from <= 0 (lo) to +inf (hi)
        mid = 0.5 * (lo + hi)
        up = np.tan(mid) - k * mid > 0
        hi = np.where(up, mid, hi)
        lo = np.where(up, lo, mid)
    return 0.5 * (lo + hi)


def p0ratio(T, nu, nuu, n=4000):
    a = roots_np(nu, nuu, n)
    return float(np.sum(2 * np.sin(a) / (a - np.sin(a) * np.cos(a)) * (1 - np.cos(a)) * np.exp(-a * a * T)))

for nu, B in [(0.153, 0.9973), (0.3, 1.0), (0.2, 1.0), (0.1, 1.0), (0.05, 1.0), (0.0, 1.0), (0.25, 0.8)]:
    nuu = (3 * nu + B * (1 - 2 * nu)) / (3 - B * (1 - 2 * nu))
    a = roots_np(nu, nuu, 5); am = M.roots(nu, nuu, 5)
    Ts = np.geomspace(1e-3, 2, 400)
    pn = np.array([p0ratio(T, nu, nuu, 1500) for T in Ts])
    i = pn.argmax()
    pk, tk = M.mandel_cryer_peak(nu, nuu)
    vals = [(T, p0ratio(T, nu, nuu), M.centre_pressure_ratio(T, nu, nuu)) for T in (0.01, 0.05, 0.1, 0.5, 1.0)]
    print(f"nu={nu} B={B} nu_u={nuu:.4f} roots np {np.round(a,6)} module maxdiff {np.abs(a-am).max():.1e}")
    print(f"   peak np {pn[i]:.5f} at T~{Ts[i]:.4f}; module {pk:.5f} at T={tk:.4f}")
    print("   p(0,T)/p0 np vs module:", "; ".join(f"T={T}: {x:.5f}/{y:.5f}" for T, x, y in vals))
    # strain limits: series at T->0 should sum to (nuu-nu)/(2(1-nuu))
    r = roots_np(nu, nuu, 20000)
    s = np.sum(np.sin(r) * np.cos(r) / (r - np.sin(r) * np.cos(r)))
    print(f"   strain series at T=0: {s:.5f} vs (nuu-nu)/(2(1-nuu)) = {(nuu-nu)/(2*(1-nuu)):.5f}")
