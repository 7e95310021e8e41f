"""The grid field's keys checked against the sample before any DEM step (docs/method.md s.12):
each message names its key. LAMMPS-free."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from postproc.geometry import face_axis

from .field import DEGREE, FieldModel, analytic, initial_walls, read_permeability


def check_grid(scene) -> None:
    """Every grid key against the sample, before any DEM step: each message names its key."""
    f, d = scene.fluid, scene.dissipation
    if scene.water.model != "pressure":
        raise ValueError("fluid.grid_cells needs water.model = \"pressure\": the grid carries the pore pressure as a "
                         "field")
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
    if f.drained_boundary == "cell_centres":
        for face in f.drained():
            a = face_axis(face)
            if f.grid_cells[a] < 2:
                raise ValueError(f"fluid.grid_cells = {list(f.grid_cells)}: one cell along {'xyz'[a]}, which drains "
                                 f"through {face}: the cells' centres carry the nodes, so a drained axis needs two or more")
    if d.mode == "darcy" and not f.drained() and not f.drain_xy_m:
        raise ValueError("fluid.drained_faces: no drained face and no drain (fluid.drain_xy_m) in darcy mode: the "
                         "water cannot leave")
    if d.mode == "terzaghi" and analytic(scene) != "terzaghi":
        raise ValueError("dissipation.mode = \"terzaghi\" on a grid prescribes Terzaghi's 1D p(a, t) along the load "
                         "axis a (load.face): drained faces on that axis only and no drain (fluid.drained_faces, "
                         "fluid.drain_xy_m)")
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


