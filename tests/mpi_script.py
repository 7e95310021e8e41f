"""Run under mpirun by test_mpi.py: forces, water stress and layer sums of a small random
packing, with K_w written from numpy on each rank's own atoms (ghosts refresh at setup)."""
import json
import sys
from pathlib import Path

import numpy as np

from porewater.engine import finalize_mpi
from reference import jittered_packing, water_forces_and_stress  # tests/ is the script's own folder
from small import K_BALL, K_WALL, RADIUS, system

N_SIDE = 5
span = N_SIDE * 2 * RADIUS * 0.995
x_init = jittered_packing(N_SIDE, RADIUS, seed=7) - 0.5 * span  # centred: the ranks split it
walls = np.array([0.2 * RADIUS - 0.5 * span, 0.5 * span - 0.2 * RADIUS] * 3)
e = system(x_init, walls=tuple(walls), box=0.02)
e.command("run 0", "activate_water")
x0 = e.gather("x", 3)
rng = np.random.default_rng(11)
kw_all = rng.uniform(1e6, 5e7, len(x0))
moved = x0 + rng.normal(0, 2e-5, x0.shape)
ids = e.atoms("id")
e.atoms("x")[:] = moved[ids - 1]
e.atoms("d_kw")[:] = kw_all[ids - 1]  # each rank writes its own atoms
e.atoms("i_layer")[:] = np.where(e.atoms("x")[:, 2] > 0.0, 1, 2)
e.command("uncompute water_stress")
e.fragment("measures")  # the tool's own: each particle's Eq 36 sum over its volume
e.fragment("layers")
e.command("run 0")
local_atoms = e.lmp.extract_global("nlocal")
ghost_atoms = e.lmp.extract_global("nghost")
forces = e.gather("f", 3)
layer_sums = e.compute_array("layer_sums")
# the numpy reference needs the solid forces too: switch the water off and re-run
kw_zero = e.atoms("d_kw")
kw_zero[:] = 0.0
e.command("run 0")
solid = e.gather("f", 3)
ref_force, ref_stress = water_forces_and_stress(moved, x0, np.full(len(x0), RADIUS), kw_all, walls, walls,
                                                K_BALL, K_WALL)
if e.rank == 0:
    layer_of = np.where(moved[:, 2] > 0.0, 1, 2)
    volume = 4.0 / 3.0 * np.pi * RADIUS**3
    ref_layers = [(ref_stress[layer_of == l, :3].sum(axis=0) / volume).tolist() for l in (1, 2)]
    Path(sys.argv[1]).write_text(json.dumps({
        "ranks": e.nprocs, "nlocal_rank0": local_atoms, "nghost_rank0": ghost_atoms, "forces": forces.tolist(), "water_forces": (forces - solid).tolist(),
        "ref_water_forces": ref_force.tolist(), "layer_sums": layer_sums.tolist(), "ref_layers": ref_layers}))
e.close()
finalize_mpi()
