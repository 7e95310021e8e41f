"""The pore-pressure field on a grid as a scene defines it (docs/method.md s.11), LAMMPS-free:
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

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from postproc import geometry
from postproc.grid import FACES, Grid
from postproc.grid_flow import Drain, Flow, mass, permeability_field, water_storage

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
    cells: tuple
    degree: int
    average: bool
    loads: str  # consistent or exact (fix water/field's loads)
    insets_m: tuple  # per face (WALLS order): the grid's boundary inside the wall
    drained: tuple  # drained faces
    drain_fractions: tuple  # (x, y) of each drain as fractions of the grid box
    permeability_m_s: np.ndarray = field(repr=False)  # per cell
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
        walls = initial_walls(scene)
        box = cls._box(walls, insets)
        fractions = []
        for x, y in f.drain_xy_m or []:
            fractions.append(tuple((v - box[2 * a]) / (box[2 * a + 1] - box[2 * a]) for a, v in enumerate((x, y))))
        return cls(cells, degree, f.grain_average, f.face_loads, insets, drained, tuple(fractions), perm,
                   f.water_unit_weight_n_m3, f.water_compressibility_m2_n)

    @staticmethod
    def _box(walls_m, insets_m) -> list[float]:
        return [float(w) + (i if k % 2 == 0 else -i) for k, (w, i) in enumerate(zip(walls_m, insets_m))]

    def grid(self, walls_m) -> Grid:
        """The grid on the walls' positions (the drained faces' insets applied)."""
        return Grid(self._box(walls_m, self.insets_m), self.cells, self.degree)

    def drains(self, grid: Grid) -> tuple:
        return tuple(Drain(*(grid.lo_m[a] + grid.lengths_m[a] * fr for a, fr in enumerate(f)))
                     for f in self.drain_fractions)

    def flow(self, grid: Grid, drained: bool = True) -> Flow:
        """Darcy flow on the grid: the drained faces and drains held at p = 0, or all sealed (undrained)."""
        return Flow(grid, self.permeability_m_s, self.unit_weight_n_m3, self.drained if drained else (),
                    self.drains(grid) if drained else ())

    def water_storage(self, grid: Grid, porosity: float):
        """n C_w M (m3/Pa), the consistent mass."""
        return water_storage(grid, porosity, self.water_compressibility_m2_n)

    def skeleton_storage(self, grid: Grid, m_v_m2_n: float):
        """m_v M: a uniform skeleton's consistent storage (the fixed-stress split's stabilisation)."""
        return (m_v_m2_n * mass(grid)).tocsr()

    def fix_insets(self) -> str:
        return " ".join(f"inset {face} {inset!r}" for face, inset in zip(FACES, self.insets_m) if inset > 0)

    def centre_value(self, grid: Grid, p) -> float:
        """The field at the box's centre."""
        centre = grid.lo_m + 0.5 * grid.lengths_m
        return float((grid.shape(centre[None]) @ np.asarray(p, float))[0])


def check_grid(scene) -> None:
    """Every grid key against the sample, before any DEM step: each message names its key."""
    f, d = scene.fluid, scene.dissipation
    if scene.water.model != "pressure":
        raise ValueError("fluid.grid_cells needs water.model = \"pressure\": the grid carries the pore pressure as a "
                         "field")
    if scene.load.schedule_pa is not None:
        raise ValueError("fluid.grid_cells with load.schedule_pa: the incremental test runs on the layers "
                         "(dissipation.layers) for now")
    if scene.load.face in scene.load.held_faces:
        raise ValueError(f"load.held_faces: the loaded face {scene.load.face} is servoed to the load, not held")
    degree = DEGREE[f.grid_shape]
    walls = initial_walls(scene)
    diameter = 2 * scene.packing.mean_radius_m
    smooth = f.grain_average or degree > 1
    least = 0.5 * diameter if smooth else diameter
    for a, n in enumerate(f.grid_cells):
        h = (walls[2 * a + 1] - walls[2 * a]) / n
        if n > 1 and h < least * (1 - 1e-9):
            rule = ("half a grain diameter (the shape functions smoothed over the grain)" if smooth
                    else "a grain diameter (Q1 at the grains' centres)")
            raise ValueError(f"fluid.grid_cells = {list(f.grid_cells)}: the cells are {h * 1e3:.3g} mm along "
                             f"{'xyz'[a]}, less than {rule}, {least * 1e3:.3g} mm: at most "
                             f"{int((walls[2 * a + 1] - walls[2 * a]) / least)} cells along {'xyz'[a]}")
    if d.mode == "darcy" and not f.drained() and not f.drain_xy_m:
        raise ValueError("fluid.drained_faces: no drained face and no drain (fluid.drain_xy_m) in darcy mode: the "
                         "water cannot leave")
    if d.mode == "terzaghi" and (set(f.drained()) - {"zlo", "zhi"} or f.drain_xy_m or scene.load.face != "zhi"):
        raise ValueError("dissipation.mode = \"terzaghi\" on a grid prescribes Terzaghi's 1D p(z, t): drained z faces "
                         "and the load on zhi only (fluid.drained_faces, fluid.drain_xy_m, load.face)")
    if f.drain_xy_m:
        if degree != 1:
            raise ValueError("fluid.drain_xy_m needs fluid.grid_shape = \"q1\": a drain holds nodal values at p = 0")
        model = FieldModel.of(scene)
        grid = model.grid(walls)
        for (x, y), fr in zip(f.drain_xy_m, model.drain_fractions):
            if not (walls[0] <= x <= walls[1] and walls[2] <= y <= walls[3]):
                raise ValueError(f"fluid.drain_xy_m: the drain at ({x:g}, {y:g}) m is outside the cell, x in "
                                 f"[{walls[0]:g}, {walls[1]:g}] m and y in [{walls[2]:g}, {walls[3]:g}] m")
            for a, v in enumerate(fr):
                k = v * grid.cells[a]
                if abs(k - round(k)) > 1e-6:
                    nodes = grid.lo_m[a] + grid.lengths_m[a] * np.arange(grid.cells[a] + 1) / grid.cells[a]
                    raise ValueError(f"fluid.drain_xy_m: the drain at ({x:g}, {y:g}) m is not on a node column of the "
                                     f"grid ({'xy'[a]} nodes at " + ", ".join(f"{n * 1e3:.4g}" for n in nodes) + " mm)")
    if f.density_kg_m3 is not None and f.density_kg_m3 >= scene.packing.density_kg_m3:
        raise ValueError(f"fluid.density_kg_m3 = {f.density_kg_m3:g} is not below the grains' density "
                         f"{scene.packing.density_kg_m3:g}: the grains would float")
    k = f.permeability_m_s
    if isinstance(k, Path):
        read_permeability(k, f.grid_cells)
    elif isinstance(k, list) and len(k) != f.grid_cells[2]:
        raise ValueError(f"fluid.permeability_m_s has {len(k)} values for {f.grid_cells[2]} z cells (fluid.grid_cells):"
                         " give one value, one per z cell (top first) or a file")
    permeability_field(Grid(walls, f.grid_cells, degree), 1.0)  # the cells themselves


