"""The pore-pressure field on a structured grid spanning the oedometer box, and its coupling to
the grains (docs/METHOD.md section 7; issue 20).

Grid. The box [xlo, xhi] x [ylo, yhi] x [zlo, zhi] (its six walls) carries [nx, ny, nz] cells
of equal size per axis; node coordinates are fractions of the box, so the grid stretches with
the walls (Grid.with_box). Per axis, clamped (open-knot) B-splines of degree 1 or 2 on the
knots 0 (x deg+1), 1/n, ..., (n-1)/n, 1 (x deg+1):
- degree 1: the hat functions, whose tensor product is trilinear Q1 on the cells (n + 1 nodes);
- degree 2: quadratic B-splines, C1 across cell faces as in MPM (n + 2 functions). The repeated
  end knots keep the partition of unity sum_i N_i = 1 up to the walls and make the end function
  the only one that is nonzero on a wall (it is 1 there): p = 0 on a drained wall is the end
  coefficient set to 0. The "node" of a quadratic function is its Greville point.
N_i(x) = B_a(xi) B_b(eta) B_c(zeta), i = (a ny_f + b) nz_f + c (C order of the per-axis
function indices a, b, c). Values and gradients come from scipy's BSpline.design_matrix; a
gradient on a cell face is the upper cell's (the right-continuous span).

Grain extent. A Q1 gradient jumps at cell faces. The gradient averaged over a sphere of radius
r at x_g is, by the divergence theorem (N_i continuous),

    <grad N_i> = (1 / V_s) int_ball grad N_i dV = (1 / V_s) oint_sphere N_i n dA,

evaluated with a product rule on the sphere: Gauss-Legendre in cos(theta), the trapezoidal rule
in phi. It is exact where N_i is a polynomial of low degree on the sphere (the grain inside one
cell: the average is the gradient at the centre), integrates sum_i N_i = 1 to
oint n dA = 0 exactly (so the averaged gradients still sum to zero), and converges at second
order in the rule's spacing across the kinks of Q1 (measured on a grain of radius 0.4 h across
a face: 1e-3 of 1/h with 16 x 32 points, 1e-5 to 1e-4 with 64 x 128). Points outside the box are clipped onto it
(N constant outside: a grain overlapping a wall).

Coupling (METHOD.md s.7). w_g = V_g / (1 - n) with 1 - n = sum V_g / V_box, so sum_g w_g = V_box.
- Force on grain g: F_g = -w_g sum_i p_i grad N_i(x_g): F = G p, G (3 n_g x n_nodes) sparse.
- Volume change of node i (pore volume increase): dV_i = -sum_g w_g grad N_i(x_g) . dx_g +
  sum_f u_f int_f N_i dA, u_f the outward displacement of wall f: dV = G^T dx + Phi^T u.
  sum_i grad N_i = 0 makes sum_i dV_i = sum_f A_f u_f, the box's volume change (to first order
  in the step: the caller evaluates G and Phi in the configuration it chooses).
- Load on face f (outward): int_f p dA = (Phi p)_f. The work of the field on grains and faces is
  F . dx + (Phi p) . u = p . dV exactly (dV is the transpose).
- Discrete divergence theorem: grains plus faces feel a net force -sum_i p_i D_i with
  D_i = sum_g w_g grad N_i(x_g) - int grad N_i dV (int grad N_i dV = oint N_i n dA, from Phi).
  A uniform p pushes no grain for any w_g (sum_i grad N_i = 0) and its face loads cancel. For a
  non-uniform p the net force vanishes iff D = 0: the grains, as quadrature points with
  weights w_g, integrate every grad N_i exactly. For Q1 a regular lattice of grains at the
  midpoints of equal sub-cells does (the midpoint rule is exact for multilinear functions);
  otherwise consistent_weights corrects the weights (least change, scipy's lsqr). On uniform
  random grains, 111 per node, it changes them by 7 % (median), 53 % at most; with 25 per node
  some turn negative: it needs many grains per node.

Pure numpy/scipy: no LAMMPS."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import BSpline
from scipy.sparse.linalg import lsqr

from .geometry import WALLS as FACES
CUBE_HALF = 0.5 * (4 * np.pi / 3) ** (1 / 3)  # half the side of the cube of a sphere's volume, over its radius


@dataclass(frozen=True)
class Grid:
    box_m: tuple  # (xlo, xhi, ylo, yhi, zlo, zhi)
    cells: tuple  # (nx, ny, nz)
    degree: int = 1  # 1: trilinear Q1; 2: quadratic B-splines (C1)

    def __post_init__(self):
        box = tuple(float(v) for v in self.box_m)
        cells = tuple(int(n) for n in self.cells)
        if len(box) != 6 or any(box[2 * d + 1] <= box[2 * d] for d in range(3)):
            raise ValueError(f"box must be (xlo, xhi, ylo, yhi, zlo, zhi) with lo < hi, got {self.box_m}")
        if len(cells) != 3 or min(cells) < 1:
            raise ValueError(f"cells must be three positive counts, got {self.cells}")
        if self.degree not in (1, 2):
            raise ValueError(f"degree must be 1 (Q1) or 2 (quadratic B-splines), got {self.degree}")
        object.__setattr__(self, "box_m", box)
        object.__setattr__(self, "cells", cells)

    def with_box(self, box_m) -> "Grid":
        """The same cells on the walls' new positions (the grid stretches with the box)."""
        return Grid(box_m, self.cells, self.degree)

    @property
    def lo_m(self) -> np.ndarray:
        return np.array(self.box_m[0::2])

    @property
    def lengths_m(self) -> np.ndarray:
        return np.array(self.box_m[1::2]) - self.lo_m

    @property
    def volume_m3(self) -> float:
        return float(np.prod(self.lengths_m))

    @property
    def cell_size_m(self) -> np.ndarray:
        return self.lengths_m / np.array(self.cells)

    @property
    def functions(self) -> tuple:
        """Shape functions per axis (n + degree)."""
        return tuple(n + self.degree for n in self.cells)

    @property
    def n_nodes(self) -> int:
        return int(np.prod(self.functions))

    def knots(self, axis: int) -> np.ndarray:
        p = self.degree
        return np.r_[np.zeros(p), np.linspace(0.0, 1.0, self.cells[axis] + 1), np.ones(p)]

    def node_fractions(self, axis: int) -> np.ndarray:
        """Greville points (t_{i+1} + ... + t_{i+p}) / p: the nodes for Q1, the control points' places for p = 2."""
        t, p = self.knots(axis), self.degree
        return np.array([t[i + 1:i + 1 + p].mean() for i in range(self.functions[axis])])

    def node_positions_m(self) -> np.ndarray:
        f = [self.lo_m[d] + self.lengths_m[d] * self.node_fractions(d) for d in range(3)]
        return np.stack(np.meshgrid(*f, indexing="ij"), axis=-1).reshape(-1, 3)

    def node_index(self, a, b, c):
        return np.ravel_multi_index((a, b, c), self.functions)

    @cached_property
    def function_integrals_frac(self) -> tuple:
        """int_0^1 B_a dxi = (t_{a+p+1} - t_a) / (p + 1) per axis."""
        p = self.degree
        out = []
        for d in range(3):
            t = self.knots(d)
            out.append((t[p + 1:] - t[:-p - 1]) / (p + 1))
        return tuple(out)

    def node_volumes_m3(self) -> np.ndarray:
        """int N_i dV (the lumped mass)."""
        ix, iy, iz = self.function_integrals_frac
        return np.einsum("a,b,c->abc", ix, iy, iz).ravel() * self.volume_m3

    def basis_1d(self, axis: int, fractions):
        """(first function index, values, d/dxi) at the fractions, local arrays (points, p + 1)."""
        xi = np.clip(np.asarray(fractions, dtype=float), 0.0, 1.0)
        t, p = self.knots(axis), self.degree
        values = BSpline.design_matrix(xi, t, p)
        first = values.indices.reshape(-1, p + 1)[:, 0]
        cols = first[:, None] + np.arange(p + 1)
        rows = np.arange(xi.size)[:, None]
        # B'_i = p [C_{i-1} / (t_{i+p} - t_i) - C_i / (t_{i+p+1} - t_{i+1})], C_j = B_{j+1,p-1}:
        # the degree p - 1 splines on the knots without their first and last entry
        lower = BSpline.design_matrix(xi, t[1:-1], p - 1)
        i = np.arange(self.functions[axis])
        with np.errstate(divide="ignore"):
            up = np.where(t[i + p] > t[i], p / (t[i + p] - t[i]), 0.0)
            down = np.where(t[i + p + 1] > t[i + 1], p / (t[i + p + 1] - t[i + 1]), 0.0)
        nl = self.functions[axis] - 1
        dmat = sp.csr_matrix((np.r_[up[1:], -down[:-1]], (np.r_[i[:-1], i[:-1]], np.r_[i[1:], i[:-1]])),
                             shape=(nl, self.functions[axis]))
        deriv = (lower @ dmat).tocsr()
        return first, values[rows, cols].toarray(), deriv[rows, cols].toarray()

    def _tensor(self, positions_m, which):
        """Rows of N (which = None) or of dN/dx_d (which = d) at the points, as csr."""
        x = np.atleast_2d(np.asarray(positions_m, dtype=float))
        frac = (x - self.lo_m) / self.lengths_m
        parts = [self.basis_1d(d, frac[:, d]) for d in range(3)]
        loc = []
        for d, (first, val, der) in enumerate(parts):
            loc.append(der / self.lengths_m[d] if which == d else val)
        q = self.degree + 1
        vals = np.einsum("pa,pb,pc->pabc", *loc).reshape(len(x), -1)
        ia = parts[0][0][:, None, None, None] + np.arange(q)[None, :, None, None]
        ib = parts[1][0][:, None, None, None] + np.arange(q)[None, None, :, None]
        ic = parts[2][0][:, None, None, None] + np.arange(q)[None, None, None, :]
        cols = self.node_index(*np.broadcast_arrays(ia, ib, ic)).reshape(len(x), -1)
        rows = np.repeat(np.arange(len(x)), q**3)
        return sp.csr_matrix((vals.ravel(), (rows, cols.ravel())), shape=(len(x), self.n_nodes))

    def shape(self, positions_m) -> sp.csr_matrix:
        """N_i(x) at each point (rows), positions clipped into the box."""
        return self._tensor(positions_m, None)

    def gradient(self, positions_m) -> list:
        """[dN/dx, dN/dy, dN/dz] at each point, each csr (points x nodes), in 1/m."""
        return [self._tensor(positions_m, d) for d in range(3)]

    def sphere_averaged_gradient(self, centres_m, radii_m, n_polar: int = 16, n_azimuth: int = 32) -> list:
        """(1/V_s) oint N_i n dA over each sphere: the gradient averaged over the grain's extent."""
        c = np.atleast_2d(np.asarray(centres_m, dtype=float))
        r = np.broadcast_to(np.asarray(radii_m, dtype=float), (len(c),))
        mu, w_mu = np.polynomial.legendre.leggauss(n_polar)
        phi = 2 * np.pi * (np.arange(n_azimuth) + 0.5) / n_azimuth
        s = np.sqrt(1 - mu**2)
        normals = np.stack([np.outer(s, np.cos(phi)), np.outer(s, np.sin(phi)),
                            np.outer(mu, np.ones(n_azimuth))], axis=-1).reshape(-1, 3)
        w = np.outer(w_mu, np.full(n_azimuth, 2 * np.pi / n_azimuth)).ravel()  # sum = 4 pi
        nq = len(w)
        points = (c[:, None, :] + r[:, None, None] * normals[None]).reshape(-1, 3)
        values = self.shape(points)  # (grains nq) x nodes
        grains = np.repeat(np.arange(len(c)), nq)
        out = []
        for d in range(3):
            # per point: r^2 w_q n_qd / V_s = 3 w_q n_qd / (4 pi r)
            scale = np.tile(3 * w * normals[:, d] / (4 * np.pi), len(c)) / np.repeat(r, nq)
            pick = sp.csr_matrix((scale, (grains, np.arange(len(points)))), shape=(len(c), len(points)))
            out.append((pick @ values).tocsr())
        return out

    def cube_averaged_gradient(self, centres_m, radii_m) -> list:
        """The gradient averaged over the cube of each grain's volume centred on it (side
        (4 pi / 3)^(1/3) r): per axis the mean of B_j' over [x - h, x + h], (B_j(x + h) - B_j(x - h)) /
        2h, times the other axes' means of B_j, (I_j(x + h) - I_j(x - h)) / 2h with I_j = int B_j
        (scipy's BSpline.antiderivative); N constant outside the box. Exact for the tensor product
        (what fix water/field's `average yes` computes)."""
        c = np.atleast_2d(np.asarray(centres_m, dtype=float))
        half = CUBE_HALF * np.broadcast_to(np.asarray(radii_m, dtype=float), (len(c),))
        frac = (c - self.lo_m) / self.lengths_m
        means, slopes = [], []
        for d in range(3):
            nf, t, p = self.functions[d], self.knots(d), self.degree
            spline = BSpline(t, np.eye(nf), p, extrapolate=False)
            anti = spline.antiderivative()
            end = np.zeros(nf)
            end[-1] = 1.0
            start = np.zeros(nf)
            start[0] = 1.0
            h = half / self.lengths_m[d]

            def value(u):
                return spline(np.clip(u, 0.0, 1.0))

            def integral(u):
                inside = anti(np.clip(u, 0.0, 1.0)) - anti(0.0)
                return inside + np.minimum(u, 0.0)[:, None] * start + np.maximum(u - 1.0, 0.0)[:, None] * end

            u = frac[:, d]
            means.append((integral(u + h) - integral(u - h)) / (2 * h)[:, None])
            slopes.append((value(u + h) - value(u - h)) / (2 * half)[:, None])  # d/dx: over the width in metres
        out = []
        for d in range(3):
            parts = [slopes[e] if e == d else means[e] for e in range(3)]
            full = np.einsum("pa,pb,pc->pabc", *parts).reshape(len(c), -1)
            out.append(sp.csr_matrix(full))
        return out

    def face_matrix(self) -> sp.csr_matrix:
        """Phi (6 x nodes): Phi_fi = int_f N_i dA, faces in FACES order."""
        ints = self.function_integrals_frac
        rows = []
        for d in range(3):
            others = [e for e in range(3) if e != d]
            area = self.lengths_m[others[0]] * self.lengths_m[others[1]]
            for end in (0, self.functions[d] - 1):  # only the end function is nonzero on a wall
                f = [ints[e] for e in range(3)]
                f[d] = np.eye(self.functions[d])[end]
                rows.append(np.einsum("a,b,c->abc", *f).ravel() * area)
        return sp.csr_matrix(np.array(rows))

    def gradient_integrals(self) -> np.ndarray:
        """int grad N_i dV = oint N_i n dA (nodes x 3), from the face matrix."""
        phi = self.face_matrix().toarray()
        return np.stack([phi[2 * d + 1] - phi[2 * d] for d in range(3)], axis=1)


def grain_weights(grain_volumes_m3, box_volume_m3: float) -> np.ndarray:
    """w_g = V_g / (1 - n), 1 - n = sum V_g / V_box: the mixture volume each grain stands for."""
    v = np.asarray(grain_volumes_m3, dtype=float)
    if np.any(v <= 0) or not box_volume_m3 > v.sum():
        raise ValueError("grain volumes must be positive and sum to less than the box volume")
    return v * box_volume_m3 / v.sum()


def force_operator(grid: Grid, positions_m, weights_m3, radii_m=None, extent: str = "sphere", **rule) -> sp.csr_matrix:
    """G (3 n_g x nodes): F_g = -w_g sum_i p_i grad N_i(x_g), row 3 g + d the d component.
    With radii, the gradient averaged over each grain's sphere (Grid.sphere_averaged_gradient) or,
    extent "cube", over the cube of its volume (Grid.cube_averaged_gradient)."""
    w = np.asarray(weights_m3, dtype=float)
    if radii_m is None:
        grads = grid.gradient(positions_m)
    elif extent == "cube":
        grads = grid.cube_averaged_gradient(positions_m, radii_m)
    else:
        grads = grid.sphere_averaged_gradient(positions_m, radii_m, **rule)
    parts = [sp.diags(-w) @ g for g in grads]  # (n_g x nodes) each
    # interleave the components: row 3 g + d
    stacked = sp.vstack(parts).tocsr()
    order = np.arange(3 * len(w)).reshape(3, -1).T.ravel()
    return stacked[order]


def volume_change(g_op: sp.csr_matrix, face_matrix: sp.csr_matrix, displacements_m, face_displacements_m):
    """dV (nodes, m^3, pore volume increase) = G^T dx + Phi^T u, u the walls' outward displacements."""
    dx = np.asarray(displacements_m, dtype=float).ravel()
    return g_op.T @ dx + face_matrix.T @ np.asarray(face_displacements_m, dtype=float)


def grain_forces(g_op: sp.csr_matrix, pressures_pa) -> np.ndarray:
    """(n_g, 3) forces of the field on the grains (N)."""
    return (g_op @ np.asarray(pressures_pa, dtype=float)).reshape(-1, 3)


def face_loads(face_matrix: sp.csr_matrix, pressures_pa) -> np.ndarray:
    """int_f p dA (N), pushing each wall outward, in FACES order."""
    return face_matrix @ np.asarray(pressures_pa, dtype=float)


def divergence_defect(grid: Grid, g_op: sp.csr_matrix, weights_m3) -> np.ndarray:
    """D_i = sum_g w_g grad N_i(x_g) - int grad N_i dV (nodes x 3): zero iff the grains integrate
    every grad N_i exactly, i.e. iff grains plus faces feel no net force for every p."""
    w = np.asarray(weights_m3, dtype=float)
    n_g = len(w)
    summed = np.stack([-(g_op[d::3].T @ np.ones(n_g)) for d in range(3)], axis=1)  # sum_g w_g dN_i/dx_d
    return summed - grid.gradient_integrals()


def consistent_weights(grid: Grid, positions_m, weights_m3, radii_m=None, **rule) -> np.ndarray:
    """The least change (2-norm) of w_g with D = 0 and sum_g w_g = V_box (lsqr's minimum-norm
    solution of the underdetermined correction); needs more grains than 3 x nodes."""
    w = np.asarray(weights_m3, dtype=float)
    g_op = force_operator(grid, positions_m, np.ones_like(w), radii_m, **rule)  # -grad N_i(x_g)
    a = sp.vstack([-(g_op[d::3].T) for d in range(3)] + [sp.csr_matrix(np.ones((1, len(w))))]).tocsr()
    target = np.r_[grid.gradient_integrals().T.ravel(), grid.volume_m3]
    delta = lsqr(a, target - a @ w, atol=1e-15, btol=1e-15, iter_lim=20 * len(w))[0]
    return w + delta
