"""Exact porosity of spheres between six walls (Eqs 45-52): box volume minus sphere
volumes, plus lens volumes of sphere-sphere overlaps and caps cut off by walls."""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def lens_volume(r_a, r_b, distance):
    """Volume shared by two overlapping spheres (Eq 48 without its 1/2 per particle)."""
    r_a, r_b, d = (np.asarray(v, dtype=float) for v in (r_a, r_b, distance))
    h = np.clip(r_a + r_b - d, 0.0, None)
    return np.pi / (12.0 * d) * h**2 * (d**2 + 2.0 * d * (r_a + r_b) - 3.0 * (r_a - r_b) ** 2)


def cap_volume(radius, overlap):
    """Spherical cap of height h = overlap cut by a wall plane (Eqs 50-51)."""
    h = np.clip(np.asarray(overlap, dtype=float), 0.0, None)
    return np.pi * h**2 * (3.0 * np.asarray(radius, dtype=float) - h) / 3.0


def solid_volume(positions_m: np.ndarray, radii_m: np.ndarray, walls_m) -> float:
    """V_s = V_b - V_bb - V_bw (Eq 46); walls_m = (xlo, xhi, ylo, yhi, zlo, zhi)."""
    x = np.asarray(positions_m, dtype=float)
    r = np.asarray(radii_m, dtype=float)
    v_balls = np.sum(4.0 / 3.0 * np.pi * r**3)
    pairs = cKDTree(x).query_pairs(2.0 * r.max(), output_type="ndarray")
    v_lens = 0.0
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        d = np.linalg.norm(x[i] - x[j], axis=1)
        touching = d < r[i] + r[j]
        v_lens = np.sum(lens_volume(r[i][touching], r[j][touching], d[touching]))
    v_caps = 0.0
    for axis in range(3):
        lo, hi = walls_m[2 * axis], walls_m[2 * axis + 1]
        v_caps += np.sum(cap_volume(r, r - (x[:, axis] - lo))) + np.sum(cap_volume(r, r - (hi - x[:, axis])))
    return float(v_balls - v_lens - v_caps)


def box_volume(walls_m) -> float:
    """V_T = dx dy dz between the walls (Eq 45)."""
    w = np.asarray(walls_m, dtype=float)
    return float((w[1] - w[0]) * (w[3] - w[2]) * (w[5] - w[4]))


def porosity(positions_m, radii_m, walls_m) -> float:
    """n = (V_T - V_s) / V_T (Eq 52)."""
    v_total = box_volume(walls_m)
    return 1.0 - solid_volume(positions_m, radii_m, walls_m) / v_total
