"""Independent numpy implementation of the water law and Eq 36 for small packings."""
from __future__ import annotations

import numpy as np


def water_forces_and_stress(x, x0, radius, kw, walls, walls0, k_ball, k_wall, wall_water="rigid"):
    """Water forces on each atom (N x 3) and per-atom water stress (N x 6: xx yy zz xy xz yz,
    compression positive), all pairs by brute force, plus the six walls."""
    n = len(x)
    force = np.zeros((n, 3))
    stress = np.zeros((n, 6))
    pairs = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]
    for i in range(n):
        for j in range(i + 1, n):
            d = x[i] - x[j]
            r = np.linalg.norm(d)
            delta = radius[i] + radius[j] - r
            if delta <= 0 or kw[i] <= 0 or kw[j] <= 0:
                continue
            kwc = kw[i] * kw[j] / (kw[i] + kw[j])
            c = min(delta, np.linalg.norm(x0[i] - x0[j]) - r)
            f = kwc * c
            nvec = d / r
            force[i] += f * nvec
            force[j] -= f * nvec
            for k, (a, b) in enumerate(pairs):
                stress[i, k] += (radius[i] - delta / 2) * f * nvec[a] * nvec[b]
                stress[j, k] += (radius[j] - delta / 2) * f * nvec[a] * nvec[b]
    for w in range(6):
        axis, sign = w // 2, (1.0 if w % 2 == 0 else -1.0)
        gap = sign * (x[:, axis] - walls[w])
        gap0 = sign * (x0[:, axis] - walls0[w])
        delta = radius - gap
        touching = (delta > 0) & (kw > 0)
        kwc = kw if wall_water == "rigid" else kw * k_wall / (kw + k_wall)
        c = np.minimum(delta, gap0 - gap)
        f = np.where(touching, kwc * c, 0.0)
        force[:, axis] += sign * f
        stress[:, axis] += gap * f
    return force, stress


def jittered_packing(n_side, radius, spacing_ratio=0.995, jitter=0.02, seed=1):
    """Spheres on a jittered cubic grid with spacing < 2r: overlapping contacts in random
    directions; corner at the origin."""
    rng = np.random.default_rng(seed)
    d = 2 * radius * spacing_ratio
    grid = np.stack(np.meshgrid(*[np.arange(n_side)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    return (grid + 0.5) * d + rng.uniform(-jitter, jitter, size=grid.shape) * d


def pressure_field(x, x0, radius, walls, walls0, pressures):
    """Independent numpy form of fix water/pressure (METHOD.md s.6), by whole arrays: the
    body force on each atom (N x 3), the water load on each wall (6, outward, xlo..zhi), the
    N+1 layer boundaries (top wall first) and the band membership (atoms x interfaces)."""
    p = np.asarray(pressures, float)
    n_layers = len(p)
    walls, walls0 = np.asarray(walls, float), np.asarray(walls0, float)
    planes = walls0[5] - (walls0[5] - walls0[4]) * np.arange(1, n_layers) / n_layers
    member = np.abs(x0[:, 2, None] - planes[None, :]) <= radius[:, None]
    volume = 4.0 / 3.0 * np.pi * radius**3
    band_volume = member.T.astype(float) @ volume
    area = (walls[1] - walls[0]) * (walls[3] - walls[2])
    force = np.zeros((len(x), 3))
    force[:, 2] = volume * (member.astype(float) @ (area * np.diff(p) / band_volume))
    shift = member.T.astype(float) @ (volume * (x[:, 2] - x0[:, 2])) / band_volume
    boundaries = np.concatenate([[walls[5]], planes + shift, [walls[4]]])
    layer_load = (p * -np.diff(boundaries)).sum()  # sum of p_L t_L, per unit width
    loads = np.array([walls[3] - walls[2]] * 2 + [walls[1] - walls[0]] * 2 + [0.0, 0.0]) * layer_load
    loads[4], loads[5] = p[-1] * area, p[0] * area
    return force, loads, boundaries, member
