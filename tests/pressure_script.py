"""Run under mpirun by test_water_pressure.py: the pore-pressure field on a small irregular
packing (polydisperse, displaced since activation, walls moved by the servo). Writes the
forces with and without the layer pressures, the walls' vector and the field's vector, and the
field's vector after a run with every pressure zero."""
import json
import sys
from pathlib import Path

import numpy as np

from reference import jittered_packing
from small import RADIUS, system
from porewater.engine import CRITERION, VECTOR, finalize_mpi

out, newton = sys.argv[1], sys.argv[2]
N_SIDE, LAYERS = 5, 5
PRESSURES = [1.0e4, 3.5e4, 2.0e4, 6.0e4, 8.0e4]  # Pa, top layer first; not monotonic
span = N_SIDE * 2 * RADIUS * 0.995
rng = np.random.default_rng(3)
x_init = jittered_packing(N_SIDE, RADIUS, jitter=0.05, seed=9) - 0.5 * span  # centred: the ranks split it
radii = RADIUS * rng.uniform(0.85, 1.15, len(x_init))
walls = np.array([0.2 * RADIUS - 0.5 * span, 0.5 * span - 0.2 * RADIUS] * 3)
e = system(x_init, radii=radii, walls=tuple(walls), box=0.02, newton=newton, pressure_layers=LAYERS)


def wall_vector():
    return [e.lmp.numpy.extract_fix("walls", 0, 1, i) for i in range(VECTOR["SIZE"])]


def criterion_vector():
    return [e.lmp.numpy.extract_fix("criterion", 0, 1, i) for i in range(CRITERION["SIZE"])]


def field_vector():
    return [e.lmp.numpy.extract_fix("pressure", 0, 1, i) for i in range(3 * LAYERS)]


e.command("run 0", "activate_water")
walls0 = wall_vector()[VECTOR["POSITION"] - 1: VECTOR["POSITION"] + 5]
x0 = e.gather("x", 3)
# displace every atom since activation, then let the servo move four walls
moved = x0 + rng.normal(0, 3e-5, x0.shape)
ids = e.atoms("id")
e.atoms("x")[:] = moved[ids - 1]
e.command("fix_modify walls vmax 50", "fix_modify walls servo zhi 1e6", "fix_modify walls servo xlo 1.0",
          "fix_modify walls servo yhi 1e6", "fix_modify walls servo zlo 1.0", "run 30")
e.command("fix_modify pressure pressure " + " ".join(repr(p) for p in PRESSURES), "run 0")
with_field = {"f": e.gather("f", 3).tolist(), "x": e.gather("x", 3).tolist(), "walls": wall_vector(),
              "criterion": criterion_vector(), "field": field_vector()}
nlocal = e.lmp.extract_global("nlocal")
e.command("fix_modify pressure pressure " + " ".join(["0.0"] * LAYERS), "run 0")
without = {"f": e.gather("f", 3).tolist(), "walls": wall_vector(), "field": field_vector()}
# a zero field measures its interfaces at the end of a run only: move the grains under it
e.command("run 20")
dry = {"x": e.gather("x", 3).tolist(), "walls": wall_vector(), "field": field_vector()}
if e.rank == 0:
    Path(out).write_text(json.dumps({
        "ranks": e.nprocs, "nlocal_rank0": nlocal, "x0": x0.tolist(), "radius": radii.tolist(),
        "walls0": walls0, "pressures": PRESSURES, "with": with_field, "without": without,
        "dry": dry}))
e.close()
finalize_mpi()
