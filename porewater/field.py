"""The pore-pressure field on a grid as a scene defines it (docs/method.md s.12), LAMMPS-free:
its grid on the walls' positions (postproc.grid), its Darcy flow (postproc.grid_flow: drained
faces, line drains, a permeability per cell), and the checks of its keys before any DEM step.

- The grid spans the walls; a drained face's boundary sits at the walls (drained_boundary =
  "wall") or at the centres of the grains against it (inset by the mean radius, "grain_centres").
- Resolution: along an axis with more than one cell, a cell at least a grain diameter wide for Q1
  at the grains' centres (a grain sees the gradient of the cell it sits in), at least half of
  one where the shape functions are smoother (the gradient averaged over the grain's cube,
  0.81 d wide, or quadratic B-splines): a node's kernel then spans 1.8 d or more.
- A line drain stands on a node column (Q1); the grid drains it as a well of radius
  r_eq = 0.1146 h on square cells (postproc.grid_flow.drain_equivalent_radius_m)."""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from postproc.geometry import face_axis
from postproc.grid import FACES, Grid
from postproc.grid_flow import Drain, Flow, cell_matrices_1d, conductance

DEGREE = {"q1": 1, "quadratic": 2}


def initial_walls(scene) -> list[float]:
    """The walls before seating, as the scene gives them (the checks' frame)."""
    p = scene.packing
    if p.kind == "lattice":
        d = 2 * p.radius_m
        return [0.0, p.lattice[0] * d, 0.0, p.lattice[1] * d, 0.0, p.lattice[2] * d]
    if p.kind == "data":
        return p.walls()
    return [0.0, p.base_m[0], 0.0, p.base_m[1], 0.0, p.height_estimate_m]


def read_permeability(path: Path, cells) -> np.ndarray:
    """A permeability file: .npy of shape cells, or text of nx ny nz values in x, y, z order."""
    path = Path(path)
    if not path.exists():
        raise ValueError(f"fluid.permeability_m_s: file {path} does not exist")
    k = np.load(path) if path.suffix == ".npy" else np.loadtxt(path, dtype=float, delimiter=None)
    k = np.asarray(k, float)
    if k.shape != tuple(cells):
        if k.size != int(np.prod(cells)):
            raise ValueError(f"fluid.permeability_m_s: {path.name} holds {k.size} values of shape {k.shape}, the grid "
                             f"has {tuple(cells)} cells ({int(np.prod(cells))} values)")
        k = k.reshape(cells)
    if not np.all(np.isfinite(k) & (k > 0)):
        raise ValueError(f"fluid.permeability_m_s: {path.name} holds values that are not positive")
    return k


@dataclass(frozen=True)
class FieldModel:
    cells: tuple  # the scene's cells (with cell_centres: the layers whose centres carry the nodes)
    degree: int
    average: bool
    loads: str  # consistent or exact (fix water/field's loads)
    weights: str  # local or uniform (fix water/field's weights)
    insets_m: tuple  # per face (WALLS order): a drained face's boundary at the grains' centres
    centred: tuple  # per axis: the nodes at the centres of the cells (drained_boundary = "cell_centres")
    drained: tuple  # drained faces
    drain_fractions: tuple  # (x, y) of each drain as fractions of the grid box
    permeability_m_s: np.ndarray = field(repr=False)  # per scene cell
    unit_weight_n_m3: float = 9810.0
    water_compressibility_m2_n: float = 0.0

    @classmethod
    def of(cls, scene) -> "FieldModel":
        f = scene.fluid
        cells = tuple(f.grid_cells)
        degree = DEGREE[f.grid_shape]
        drained = tuple(f.drained())
        inset = scene.packing.mean_radius_m if f.drained_boundary == "grain_centres" else 0.0
        insets = tuple(inset if face in drained else 0.0 for face in FACES)
        centred = tuple(f.drained_boundary == "cell_centres" and n > 1 for n in cells)
        k = f.permeability_m_s
        if isinstance(k, Path):
            perm = read_permeability(k, cells)
        elif isinstance(k, list):
            if len(k) != cells[2]:
                raise ValueError(f"fluid.permeability_m_s has {len(k)} values for {cells[2]} z cells: give one value, "
                                 "one per z cell (top first) or a file")
            perm = np.broadcast_to(np.asarray(k[::-1], float), cells).copy()  # bottom cell first along z
        else:
            perm = np.full(cells, float(k))
        # two opposite walls both servoed (held): a net horizontal force of the grains' quadrature
        # would drift the sample between them (measured on mandel: 0.15 % servo errors, 70 um of
        # drift); consistent loads leave none
        axes = {face_axis(w) for w in [scene.load.face, *scene.load.held_faces]}
        opposed = any(sum(w in [scene.load.face, *scene.load.held_faces] for w in FACES[2 * a:2 * a + 2]) == 2
                      for a in axes)
        loads = "consistent" if opposed else f.face_loads
        model = cls(cells, degree, f.grain_average, loads, f.grain_weights, insets, centred, drained, (), perm,
                    f.water_unit_weight_n_m3, f.water_compressibility_m2_n)
        grid = model.grid(initial_walls(scene))
        fractions = tuple(tuple((v - grid.lo_m[a]) / grid.lengths_m[a] for a, v in enumerate(xy))
                          for xy in f.drain_xy_m or [])
        return replace(model, drain_fractions=fractions)

    @property
    def grid_cells(self) -> tuple:
        """The Q1 (or quadratic) cells of the grid: between the nodes at the cells' centres along a
        centred axis, one fewer."""
        return tuple(n - 1 if c else n for n, c in zip(self.cells, self.centred))

    def box(self, walls_m) -> list[float]:
        """The grid's bounds: the walls, a drained face's inset, half a cell along a centred axis."""
        out = []
        for k, (w, i) in enumerate(zip(walls_m, self.insets_m)):
            a = k // 2
            half = 0.5 * (walls_m[2 * a + 1] - walls_m[2 * a]) / self.cells[a] if self.centred[a] else 0.0
            out.append(float(w) + (i + half if k % 2 == 0 else -(i + half)))
        return out

    def grid(self, walls_m) -> Grid:
        return Grid(self.box(walls_m), self.grid_cells, self.degree)

    def strips(self, grid: Grid, walls_m) -> np.ndarray:
        """(3, 2) the distances from the grid's bounds to the walls (m): p extends constantly there."""
        lo, hi = grid.lo_m, grid.lo_m + grid.lengths_m
        w = np.asarray(walls_m, float)
        return np.stack([lo - w[0::2], w[1::2] - hi], axis=1)

    def drains(self, grid: Grid) -> tuple:
        return tuple(Drain(*(grid.lo_m[a] + grid.lengths_m[a] * fr for a, fr in enumerate(f)))
                     for f in self.drain_fractions)

    def _flow_permeability(self) -> np.ndarray:
        """k per grid cell: along a centred axis a grid cell spans half of two scene cells, in series
        (the harmonic mean: the finite-volume form's)."""
        k = self.permeability_m_s
        for a, c in enumerate(self.centred):
            if c:
                lo, hi = np.take(k, range(k.shape[a] - 1), axis=a), np.take(k, range(1, k.shape[a]), axis=a)
                k = 2.0 / (1.0 / lo + 1.0 / hi)
        return k

    def _mass_1d(self, grid: Grid, axis: int, strips) -> np.ndarray:
        """int N_a N_b over the axis from wall to wall (m), p constant beyond the grid."""
        first, m, _ = cell_matrices_1d(grid, axis)
        n = grid.functions[axis]
        out = np.zeros((n, n))
        q = grid.degree + 1
        for c, f0 in enumerate(first):
            out[f0:f0 + q, f0:f0 + q] += m[c]
        out[0, 0] += strips[axis, 0]
        out[-1, -1] += strips[axis, 1]
        return out

    def mass(self, grid: Grid, walls_m):
        """M (m3): int N_i N_j dV over the walls' box, the field extended constantly beyond the grid
        (the strips' water and skeleton belong to the boundary nodes)."""
        strips = self.strips(grid, walls_m)
        mx, my, mz = (self._mass_1d(grid, a, strips) for a in range(3))
        return sp.csr_matrix(np.kron(np.kron(mx, my), mz))

    def node_volumes_m3(self, grid: Grid, walls_m) -> np.ndarray:
        return np.asarray(self.mass(grid, walls_m).sum(axis=1)).ravel()

    def flow(self, grid: Grid, walls_m, drained: bool = True) -> Flow:
        """Darcy flow on the grid: the drained faces held at p = 0 (at the wall or the grains' centres),
        or with cell_centres reached through their half cell (a conductance k A / (gamma_w h/2) from
        the face's nodes to p = 0 at the wall, the finite-volume boundary), and the drains; all sealed
        when not drained (the undrained loading)."""
        centred_faces = tuple(face for face in self.drained if self.centred[face_axis(face)])
        held = tuple(face for face in self.drained if face not in centred_faces) if drained else ()
        flow = Flow(grid, self._flow_permeability(), self.unit_weight_n_m3, held, self.drains(grid) if drained else ())
        if drained and centred_faces:
            strips = self.strips(grid, walls_m)
            masses = [self._mass_1d(grid, a, strips) for a in range(3)]
            extra = sp.csr_matrix((grid.n_nodes, grid.n_nodes))
            for face in centred_faces:
                a, end = FACES.index(face) // 2, FACES.index(face) % 2
                parts = list(masses)
                select = np.zeros((grid.functions[a], grid.functions[a]))
                select[-1 if end else 0, -1 if end else 0] = 1.0
                parts[a] = select
                k_face = float(np.mean(np.take(self.permeability_m_s, -1 if end else 0, axis=a)))
                extra = extra + k_face / (self.unit_weight_n_m3 * strips[a, end]) * sp.csr_matrix(
                    np.kron(np.kron(parts[0], parts[1]), parts[2]))
            flow.conductance_matrix = (flow.conductance_matrix + extra).tocsr()
        return flow

    def water_storage(self, grid: Grid, walls_m, porosity: float):
        """n C_w M (m3/Pa)."""
        return (porosity * self.water_compressibility_m2_n * self.mass(grid, walls_m)).tocsr()

    def skeleton_storage(self, grid: Grid, walls_m, m_v_m2_n: float, length_m: float = 0.0):
        """m_v (M + l^2 L), L = int grad N_i . grad N_j dV over the grid (the field is constant beyond
        it): a uniform skeleton's consistent storage m_v M, made stiffer for modes shorter than l
        (the fixed-stress split's stabilisation, docs/method.md s.12)."""
        storage = m_v_m2_n * self.mass(grid, walls_m)
        if length_m > 0:
            storage = storage + m_v_m2_n * length_m**2 * conductance(grid, 1.0, 1.0)
        return storage.tocsr()

    def tied_axes(self) -> tuple:
        """Axes of one cell between two sealed faces (and, across x and y, no drain): no flow along
        them, so their node layers share one pressure (the solver's unknowns are the rest)."""
        out = []
        for a in range(3):
            sealed = not any(face in self.drained for face in FACES[2 * a:2 * a + 2])
            if self.grid_cells[a] == 1 and sealed and not (a < 2 and self.drain_fractions):
                out.append(a)
        return tuple(out)

    def tie(self, grid: Grid):
        """T (nodes x unknowns, 0/1): p = T q, the nodes along a tied axis sharing one q."""
        nf = grid.functions
        tied = self.tied_axes()
        reduced = tuple(1 if a in tied else nf[a] for a in range(3))
        idx = np.indices(nf).reshape(3, -1)
        q = np.ravel_multi_index(tuple(np.zeros_like(idx[a]) if a in tied else idx[a] for a in range(3)), reduced)
        return sp.csr_matrix((np.ones(grid.n_nodes), (np.arange(grid.n_nodes), q)), shape=(grid.n_nodes, int(np.prod(reduced))))

    def fix_options(self) -> str:
        """fix water/field's insets and centred axes."""
        parts = [f"inset {face} {inset!r}" for face, inset in zip(FACES, self.insets_m) if inset > 0]
        return " ".join(parts + [f"centre {'xyz'[a]}" for a, c in enumerate(self.centred) if c])

    def centre_value(self, grid: Grid, p) -> float:
        """The field at the box's centre."""
        centre = grid.lo_m + 0.5 * grid.lengths_m
        return float((grid.shape(centre[None]) @ np.asarray(p, float))[0])


def load_axis(scene) -> int:
    """The axis of the loaded face (load.face): the one the sample settles along."""
    return face_axis(scene.load.face)


def length(walls_m, axis: int) -> float:
    return float(walls_m[2 * axis + 1] - walls_m[2 * axis])


def analytic(scene) -> str:
    """The closed form a grid scene is checked against: mandel (held faces), barron (drains),
    terzaghi (drained faces on the load axis only), or none."""
    f, axis = scene.fluid, load_axis(scene)
    if scene.load.held_faces:
        return "mandel"
    if f.drain_xy_m:
        return "barron"
    drained = f.drained()
    if drained and all(face_axis(face) == axis for face in drained):
        return "terzaghi"
    return "none"


def drainage_path(scene, walls_m) -> float:
    """Terzaghi's d: the sample's length along the load axis, halved when both its faces drain."""
    both = len(scene.fluid.drained()) == 2
    return length(walls_m, load_axis(scene)) / (2 if both else 1)
