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
    """Independent numpy form of fix water/pressure (docs/method.md s.7), by whole arrays: the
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


def lattice_column_storage(rows, layers, k_bb, k_bw, column_area_m2, columns):
    """The pressure field's storage of a simple-cubic lattice, assembled contact by contact
    (independently of postproc.finite_volume): row r (0 = top) belongs to the layer of its
    centre's depth; the contact above row 0 and below the last row are wall contacts; a
    contact carries sigma minus the mean of its two sides' layer pressures (a wall contact its
    one row's), and its compression goes half to each side's layer. Returns S (m3/Pa) with
    dV_L = -sum_j S_Lj dp_j."""
    layer_of = [min(int((r + 0.5) / rows * layers), layers - 1) for r in range(rows)]
    s = np.zeros((layers, layers))
    for c in range(rows + 1):  # contact c lies between rows c - 1 and c
        sides = [layer_of[c - 1]] if c == rows else [layer_of[c]] if c == 0 else [layer_of[c - 1], layer_of[c]]
        k = k_bw if len(sides) == 1 else k_bb
        load = np.zeros(layers)  # d(force) / d(p_j) on this contact, per column: -A_col / len(sides) each
        for side in sides:
            load[side] += column_area_m2 / len(sides)
        for side in sides:  # compression share to each side's layer, times the columns' count
            s[side] += columns * column_area_m2 * load / k / len(sides)
    return s


def darcy_finite_volume(storage, porosity, thickness_m, permeability_m_s, area_m2, gamma_w, c_w, drainage,
                        d_sigma_pa, times_s, theta):
    """Theta-steps of the layers' water balance, by dense solves (the independent reference of
    tests/test_darcy.py). Returns the undrained pressures and the settlement at each time."""
    h = np.asarray(thickness_m, float)
    k = np.broadcast_to(np.asarray(permeability_m_s, float), h.shape)
    n = len(h)
    w = np.diag(porosity * h * area_m2 * c_w)
    t = np.zeros((n, n))
    for i in range(n - 1):  # two half layers' resistances in series
        g = area_m2 / gamma_w / (0.5 * h[i] / k[i] + 0.5 * h[i + 1] / k[i + 1])
        t[i, i] += g
        t[i + 1, i + 1] += g
        t[i, i + 1] -= g
        t[i + 1, i] -= g
    if drainage in ("top", "both"):
        t[0, 0] += area_m2 / gamma_w / (0.5 * h[0] / k[0])
    if drainage in ("bottom", "both"):
        t[-1, -1] += area_m2 / gamma_w / (0.5 * h[-1] / k[-1])
    u0 = np.linalg.solve(storage + w, storage @ np.full(n, d_sigma_pa))
    u, t_old, settlement = u0.copy(), 0.0, []
    for t_new in times_s:
        dt = t_new - t_old
        u = np.linalg.solve(storage + w + theta * dt * t, (storage + w - (1 - theta) * dt * t) @ u)
        settlement.append(np.sum(storage @ (u0 - u)) / area_m2)
        t_old = t_new
    return u0, np.array(settlement)


def lattice_settlement(scene, undrained_record: dict, porosity: float, increment_pa: float, times_s):
    """The finite-volume settlement of a lattice run's own discretisation (its layers as its
    undrained state left them, its theta): lattice_column_storage and darcy_finite_volume."""
    nx, ny, nz = scene.packing.lattice
    kb, kwall = scene.contact.ball_normal_stiffness_n_m, scene.contact.wall_normal_stiffness_n_m
    w = undrained_record["walls_m"]
    area = (w[1] - w[0]) * (w[3] - w[2])
    storage = lattice_column_storage(nz, scene.dissipation.layers, kb / 2, kb * kwall / (kb + kwall), area / (nx * ny),
                                     nx * ny)
    thickness = np.asarray(undrained_record["layer_volume_m3"]) / area
    return darcy_finite_volume(storage, porosity, thickness, scene.permeability_layers(), area,
                               scene.fluid.water_unit_weight_n_m3, scene.fluid.water_compressibility_m2_n,
                               scene.fluid.drainage, increment_pa, times_s, scene.dissipation.theta)
