"""An independent numpy model of the grid's field on the regular lattice (docs/method.md s.11),
written here apart from the plugin and porewater.coupling: every ball of every column a linear
spring chain along z (ball-ball k_bb between rows, ball-wall k_bw at both ends, the base fixed,
the top wall holding the total stress), the field's force on each ball -w <dN_i/dz>, the walls'
consistent loads assembled from the balls' own quadrature, the nodes' volume change the transpose
of the same forces plus the top wall's face share, and the grid's Darcy flow (postproc.grid_flow)
solved monolithically (no fixed-stress iteration) over the same theta-steps."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from postproc.grid import Grid, grain_weights
from postproc.grid_flow import Flow, water_storage


def consistent_deltas(grid: Grid, gradient_sums: np.ndarray) -> np.ndarray:
    """delta (6 x nodes, m2): the walls take each node's quadrature defect D_i = G_i - int grad N_i,
    split by its place xi along the axis, less the node-volume share of the sum."""
    exact = grid.gradient_integrals()  # nodes x 3
    defect = gradient_sums - exact
    volume = grid.node_volumes_m3() / grid.volume_m3
    nf = grid.functions
    out = np.zeros((6, grid.n_nodes))
    for d in range(3):
        place = np.broadcast_to(grid.node_fractions(d).reshape([-1 if e == d else 1 for e in range(3)]), nf).ravel()
        shared = np.sum(place * defect[:, d])
        out[2 * d + 1] = place * defect[:, d] - volume * shared
        out[2 * d] = -(1 - place) * defect[:, d] - volume * shared
    return out


class LatticeGrid:
    """The lattice (nx x ny x nz balls of diameter d, walls at the undrained state) on the grid."""

    def __init__(self, lattice, radius_m, walls_m, cells, k_bb, k_bw, inset_top_m=0.0, average=True,
                 consistent=True, degree=1):
        nx, ny, nz = lattice
        self.nz, self.k_bb, self.k_bw = nz, k_bb, k_bw
        w = np.asarray(walls_m, float)
        h = (w[5] - w[4]) / nz
        gx, gy, gz = np.meshgrid(w[0] + (np.arange(nx) + 0.5) * (w[1] - w[0]) / nx,
                                 w[2] + (np.arange(ny) + 0.5) * (w[3] - w[2]) / ny,
                                 w[4] + (np.arange(nz) + 0.5) * h, indexing="ij")
        self.x = np.stack([gx, gy, gz], -1).reshape(-1, 3)  # column (i, j) then row k (0 at the base)
        self.columns = nx * ny
        box = w.copy()
        box[5] -= inset_top_m
        self.grid = Grid(box, cells, degree)
        radii = np.full(len(self.x), radius_m)
        self.w = grain_weights(4 / 3 * np.pi * radii**3, self.grid.volume_m3)
        grads = (self.grid.cube_averaged_gradient(self.x, radii) if average else self.grid.gradient(self.x))
        self.dndz = grads[2].toarray()  # balls x nodes
        sums = np.stack([(g.toarray() * self.w[:, None]).sum(0) for g in grads], axis=1)
        self.delta = consistent_deltas(self.grid, sums) if consistent else np.zeros((6, self.grid.n_nodes))
        self.area = (w[1] - w[0]) * (w[3] - w[2])
        phi = self.grid.face_matrix().toarray()  # int_f N_i dA
        self.top_load = phi[5] + self.delta[5]  # the top wall's load per unit p_i (m2)
        self._mechanics()

    def _mechanics(self):
        """u (balls' z, then the top wall) = U p + u_load d_sigma, linear."""
        nb, nz = len(self.x), self.nz
        n = nb + 1
        rows, cols, vals = [], [], []

        def add(i, j, v):
            rows.append(i)
            cols.append(j)
            vals.append(v)

        top = nb
        for c in range(self.columns):
            for k in range(nz):
                g = c * nz + k
                below = self.k_bw if k == 0 else self.k_bb  # the force on ball g, up, from below: k (u_below - u_g)
                add(g, g, -below)
                if k > 0:
                    add(g, g - 1, below)
                above = self.k_bw if k == nz - 1 else self.k_bb  # down, from above: k (u_g - u_above)
                add(g, g, -above)
                add(g, top if k == nz - 1 else g + 1, above)
                if k == nz - 1:  # the top wall: sum_columns k_bw (u_g - u_top) + load = d_sigma A
                    add(top, g, self.k_bw)
                    add(top, top, -self.k_bw)
        self.stiffness = sp.csr_matrix((vals, (rows, cols)), shape=(n, n)).tocsc()
        # the right-hand side: balls -F(p), the top wall d_sigma A - load(p)
        force = -(self.w[:, None] * self.dndz)  # balls x nodes: F per unit p_i
        rhs_p = np.vstack([-force, -self.top_load[None, :]])
        rhs_load = np.zeros(n)
        rhs_load[top] = self.area
        self.u_p = spsolve(self.stiffness, rhs_p)
        self.u_load = spsolve(self.stiffness, rhs_load)
        # the nodes' volume change per unit displacement: -w dN_i/dz for the balls, the top's face share
        self.transpose = np.vstack([-(self.w[:, None] * self.dndz), self.top_load[None, :]]).T  # nodes x (balls + 1)

    def volume_change(self, p, d_sigma):
        u = self.u_p @ p + self.u_load * d_sigma
        return self.transpose @ u, u[-1]

    def solve(self, permeability_m_s, unit_weight, porosity, water_compressibility, d_sigma, times_s, theta, drained):
        """The undrained state and each time's p and settlement (m) since it."""
        g = self.grid
        s = self.transpose @ self.u_p  # dV = S p + dV_load d_sigma
        dv_load = self.transpose @ self.u_load
        c = water_storage(g, porosity, water_compressibility).toarray()
        p0 = np.linalg.solve(s + c, -dv_load * d_sigma)
        flow = Flow(g, permeability_m_s, unit_weight, drained)
        k, free = flow.conductance_matrix.toarray(), flow.free
        out, p, t_old = [], p0, 0.0
        top0 = self.volume_change(p0, d_sigma)[1]
        for t in times_s:
            dt = t - t_old
            a = s + c + theta * dt * k
            rhs = (s + c) @ p - (1 - theta) * dt * k @ flow.held(p)
            p_new = np.zeros_like(p)
            p_new[free] = np.linalg.solve(a[np.ix_(free, free)], rhs[free])
            p, t_old = p_new, t
            out.append((p, top0 - self.volume_change(p, d_sigma)[1]))
        return p0, out
