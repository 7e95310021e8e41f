"""An independent numpy model of the grid's field on the regular lattice (docs/method.md s.12),
written here apart from the plugin, porewater.field and porewater.coupling: every ball of every
column a linear spring chain along z (ball-ball k_bb between rows, ball-wall k_bw at both ends,
the base fixed, the top wall holding the total stress), the field's force on each ball
-w <dN_i/dz> (w = V_g V_walls / sum V_g), the top wall's load int p dA, the nodes' volume change
the transpose of the same forces plus the top wall's face share, and the grid's Darcy flow
(postproc.grid_flow's conductance) solved monolithically (no fixed-stress iteration) over the
same theta-steps. centred: the nodes at the centres of the z cells, the field constant from the
end node layers to the walls, the drained top reached through its half cell."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from postproc.grid import Grid, grain_weights
from postproc.grid_flow import Flow, cell_matrices_1d


def consistent_deltas(grid: Grid, gradient_sums: np.ndarray) -> np.ndarray:
    """delta (6 x nodes, m2): the walls take each node's quadrature defect D_i = G_i - int grad N_i,
    split by its place xi along the axis, less the node-volume share of the sum."""
    defect = gradient_sums - grid.gradient_integrals()
    volume = grid.node_volumes_m3() / grid.volume_m3
    nf = grid.functions
    out = np.zeros((6, grid.n_nodes))
    for d in range(3):
        place = np.broadcast_to(grid.node_fractions(d).reshape([-1 if e == d else 1 for e in range(3)]), nf).ravel()
        shared = np.sum(place * defect[:, d])
        out[2 * d + 1] = place * defect[:, d] - volume * shared
        out[2 * d] = -(1 - place) * defect[:, d] - volume * shared
    return out


def mass_1d(grid: Grid, axis: int) -> np.ndarray:
    """int N_a N_b along one axis (m), assembled from postproc.grid_flow's cell matrices."""
    first, cell, _ = cell_matrices_1d(grid, axis)
    n, q = grid.functions[axis], grid.degree + 1
    out = np.zeros((n, n))
    for c, f0 in enumerate(first):
        out[f0:f0 + q, f0:f0 + q] += cell[c]
    return out


class LatticeGrid:
    """The lattice (nx x ny x nz balls, walls at the undrained state) on the grid."""

    def __init__(self, lattice, radius_m, walls_m, cells, k_bb, k_bw, inset_top_m=0.0, average=True,
                 consistent=False, degree=1, centred=False):
        nx, ny, nz = lattice
        self.nz, self.k_bb, self.k_bw = nz, k_bb, k_bw
        w = np.asarray(walls_m, float)
        h = (w[5] - w[4]) / nz
        gx, gy, gz = np.meshgrid(w[0] + (np.arange(nx) + 0.5) * (w[1] - w[0]) / nx,
                                 w[2] + (np.arange(ny) + 0.5) * (w[3] - w[2]) / ny,
                                 w[4] + (np.arange(nz) + 0.5) * h, indexing="ij")
        self.x = np.stack([gx, gy, gz], -1).reshape(-1, 3)  # column (i, j) then row k (0 at the base)
        self.columns = nx * ny
        box, grid_cells = w.copy(), list(cells)
        box[5] -= inset_top_m
        self.half = 0.0
        if centred:
            self.half = 0.5 * (w[5] - w[4]) / cells[2]
            box[4] += self.half
            box[5] -= self.half
            grid_cells[2] = cells[2] - 1
        self.grid = Grid(box, tuple(grid_cells), degree)
        radii = np.full(len(self.x), radius_m)
        self.w = grain_weights(4 / 3 * np.pi * radii**3, float(np.prod(w[1::2] - w[0::2])))
        grads = self.grid.cube_averaged_gradient(self.x, radii) if average else self.grid.gradient(self.x)
        self.dndz = grads[2].toarray()  # balls x nodes
        sums = np.stack([(g.toarray() * self.w[:, None]).sum(0) for g in grads], axis=1)
        delta = consistent_deltas(self.grid, sums) if consistent else np.zeros((6, self.grid.n_nodes))
        self.area = (w[1] - w[0]) * (w[3] - w[2])
        # the top wall's load per unit p_i (m2): the grid spans the walls along x and y
        self.top_load = self.grid.face_matrix().toarray()[5] + delta[5]
        self._mechanics()

    def _mechanics(self):
        """u (the balls' z, then the top wall) = U p + u_load d_sigma, linear."""
        nb, nz = len(self.x), self.nz
        top = nb
        rows, cols, vals = [], [], []

        def add(i, j, v):
            rows.append(i)
            cols.append(j)
            vals.append(v)

        for c in range(self.columns):
            for k in range(nz):
                g = c * nz + k
                below = self.k_bw if k == 0 else self.k_bb  # up on ball g from below: below (u_below - u_g)
                add(g, g, -below)
                if k > 0:
                    add(g, g - 1, below)
                above = self.k_bw if k == nz - 1 else self.k_bb  # down from above: above (u_g - u_above)
                add(g, g, -above)
                add(g, top if k == nz - 1 else g + 1, above)
                if k == nz - 1:  # the top wall: sum over columns k_bw (u_g - u_top) + load = d_sigma A
                    add(top, g, self.k_bw)
                    add(top, top, -self.k_bw)
        stiffness = sp.csr_matrix((vals, (rows, cols)), shape=(nb + 1, nb + 1)).tocsc()
        per_p = self.w[:, None] * self.dndz  # -F per unit p_i
        rhs_load = np.zeros(nb + 1)
        rhs_load[top] = self.area
        self.u_p = spsolve(stiffness, np.vstack([per_p, -self.top_load[None, :]]))
        self.u_load = spsolve(stiffness, rhs_load)
        # the nodes' volume change per unit displacement: -w dN_i/dz of the balls, the top's face share
        self.transpose = np.vstack([-per_p, self.top_load[None, :]]).T  # nodes x (balls + 1)

    def volume_change(self, p, d_sigma):
        u = self.u_p @ p + self.u_load * d_sigma
        return self.transpose @ u, u[-1]

    def masses(self):
        """(M, the top node layer's x-y face mass): int N_i N_j over the walls' box, the end node layers'
        half cells along z added when centred."""
        mx, my, mz = (mass_1d(self.grid, a) for a in range(3))
        mz = mz.copy()
        mz[0, 0] += self.half
        mz[-1, -1] += self.half
        return np.kron(np.kron(mx, my), mz), np.kron(mx, my)

    def solve(self, permeability_m_s, unit_weight, porosity, water_compressibility, d_sigma, times_s, theta, drained):
        """The undrained state (one uniform pressure) and each time's p and settlement (m) since it."""
        g = self.grid
        s = self.transpose @ self.u_p  # dV = S p + dV_load d_sigma
        dv_load = self.transpose @ self.u_load
        m, face = self.masses()
        c = porosity * water_compressibility * m
        if self.half > 0:  # the drained top through its half cell, k A / (gamma_w h/2) on its face mass
            k = Flow(g, permeability_m_s, unit_weight, ()).conductance_matrix.toarray()
            top = np.zeros(g.functions, bool)
            top[:, :, -1] = True
            top = top.ravel()
            k[np.ix_(top, top)] += permeability_m_s / (unit_weight * self.half) * face
            free = np.ones(g.n_nodes, bool)

            def held(v):
                return v
        else:
            flow = Flow(g, permeability_m_s, unit_weight, drained)
            k, free, held = flow.conductance_matrix.toarray(), flow.free, flow.held
        # sealed, the water cannot move: one pressure balances the sample's whole pore-volume
        # change (the undrained loading of porewater.grid_stages)
        one = np.ones(g.n_nodes)
        p0 = one * (-(one @ dv_load) * d_sigma / (one @ (s + c) @ one))
        out, p, t_old = [], p0, 0.0
        top0 = self.volume_change(p0, d_sigma)[1]
        for t in times_s:
            dt = t - t_old
            a = s + c + theta * dt * k
            rhs = (s + c) @ p - (1 - theta) * dt * k @ held(p)
            p_new = np.zeros_like(p)
            p_new[free] = np.linalg.solve(a[np.ix_(free, free)], rhs[free])
            p, t_old = p_new, t
            out.append((p, top0 - self.volume_change(p, d_sigma)[1]))
        return p0, out
