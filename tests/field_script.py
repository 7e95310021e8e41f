"""Run under mpirun by test_field_plugin.py: fix water/field on a small polydisperse packing whose
walls a servo moves. Writes (JSON) the field's forces at random nodal pressures, one step's nodes'
volume changes with the positions and walls before and after it, a longer run's volume changes,
work and box, and the walls' loads. argv: out, then the fix's options (KEY VALUE ...)."""
import json
import os
import sys

import numpy as np

from porewater.engine import VECTOR, Engine, _vector_layout, finalize_mpi
from reference import jittered_packing
from small import K_BALL, K_WALL, RADIUS

FIELD_SIZE = _vector_layout("field_vector.h")["SIZE"]
CELLS = (3, 2, 4)
N_SIDE = 5
span = N_SIDE * 2 * RADIUS * 0.995
rng = np.random.default_rng(7)
x_init = jittered_packing(N_SIDE, RADIUS, jitter=0.05, seed=4) - 0.5 * span
radii = RADIUS * rng.uniform(0.8, 1.2, len(x_init))
walls = [0.2 * RADIUS - 0.5 * span, 0.5 * span - 0.2 * RADIUS] * 3


def packing_in_walls(options) -> Engine:
    """The packing between the walls with fix water/field of these options, integrated at 1 us."""
    e = Engine()
    box = 0.02
    e.fragment("system", newton="on", box_lo_x=-box, box_hi_x=box, box_lo_y=-box, box_hi_y=box, box_lo_z=-box, box_hi_z=box)
    for p in x_init:
        e.command(f"create_atoms 1 single {float(p[0])!r} {float(p[1])!r} {float(p[2])!r}")
    for i, r in enumerate(radii, 1):
        e.command(f"set atom {i} diameter {float(2 * r)!r} density 2650")
    e.fragment("water_properties")
    e.fragment("contacts_fused", water_state="", kn_contact=0.5 * K_BALL, kt_contact=0.5 * K_BALL, friction=0.5,
               skin_m=0.2 * RADIUS)
    e.command("fix field all water/field walls walls cells " + " ".join(map(str, CELLS)) + " " + " ".join(options))
    e.fragment("walls", xlo=walls[0], xhi=walls[1], ylo=walls[2], yhi=walls[3], zlo=walls[4], zhi=walls[5],
               kn_contact=K_BALL * K_WALL / (K_BALL + K_WALL), wall_water="rigid", gain=0.5, vmax=0.1, check_every=25)
    e.command("fix integrate all nve/sphere", "timestep 1e-6")
    return e


def measure(options):
    rng = np.random.default_rng(11)  # each case its own draws: a case on 2 ranks meets its 1-rank run
    e = packing_in_walls(options)

    def field_vector():
        n = int(np.prod(np.array(CELLS) + (2 if "degree" in options and options[options.index("degree") + 1] == "2" else 1)))
        v = [e.lmp.numpy.extract_fix("field", 0, 1, i) for i in range(FIELD_SIZE + n)]
        return v[:FIELD_SIZE], v[FIELD_SIZE:]


    def positions():
        return [float(e.lmp.numpy.extract_fix("walls", 0, 1, VECTOR["POSITION"] - 1 + k)) for k in range(6)]


    def set_p(p):
        e.command("fix_modify field pressure " + " ".join(repr(float(v)) for v in p))


    e.command("fix_modify walls servo zhi 3e4", "fix_modify walls servo xlo 2e4", "fix_modify walls servo yhi 2e4",
              "fix_modify walls vmax 0.2", "run 20")
    head, dv = field_vector()
    n_nodes = len(dv)
    p = rng.normal(2e4, 1e4, n_nodes)
    set_p(p)
    e.command("run 0")
    f1 = e.gather("f", 3)
    set_p(np.zeros(n_nodes))
    e.command("run 0")
    f0 = e.gather("f", 3)
    set_p(np.full(n_nodes, 5e4))  # a uniform p: no grain force, p A on every wall
    e.command("run 0")
    uniform_force = e.gather("f", 3) - f0
    uniform_loads = field_vector()[0][6:12]
    set_p(p)
    e.command("run 0")
    x_forces = e.gather("x", 3)
    walls_forces = positions()
    head, _ = field_vector()
    loads = head[6:12]
    # one step: random velocities, the volumes from zero
    ids = e.atoms("id")
    e.atoms("v")[:] = rng.normal(0, 0.02, (len(x_init), 3))[ids - 1]
    e.atoms("omega")[:] = 0.0
    e.command("fix_modify field volumes reset")
    x0, w0 = e.gather("x", 3), positions()
    e.command("run 1")
    x1, w1 = e.gather("x", 3), positions()
    _, dv_step = field_vector()
    # a longer run: the servo moves the walls, the grains move
    e.command("fix_modify field volumes reset")
    walls_reset = positions()
    e.command("run 60")
    head, dv_run = field_vector()
    renewals = head[_vector_layout("field_vector.h")["RENEWALS"] - 1]
    result = {"options": options, "cells": CELLS, "radii": e.gather("radius", 1).tolist(), "p": p.tolist(),
              "field_force": (f1 - f0).tolist(), "x_forces": x_forces.tolist(), "walls_forces": walls_forces,
              "loads": loads, "x0": x0.tolist(), "x1": x1.tolist(), "w0": w0, "w1": w1, "dv_step": dv_step,
              "dv_run": dv_run, "work_run": head[12], "walls_reset": walls_reset, "walls_run": positions(),
              "uniform_force": uniform_force.tolist(), "uniform_loads": uniform_loads,
              "weight_sum": head[16], "ranks": e.nprocs, "nlocal_rank0": int(e.lmp.extract_global("nlocal")),
              "renewals": renewals}
    e.close()
    return result


if __name__ == "__main__":
    out = sys.argv[1]
    option_sets = [o.split() for o in " ".join(sys.argv[2:]).split(" -- ")]  # the fix's options, "--" between sets
    results = [measure(options) for options in option_sets]
    if os.environ.get("PMI_RANK", "0") == "0":  # rank 0 writes (MPICH's launcher names the rank)
        with open(out, "w") as fh:
            json.dump(results, fh)
    finalize_mpi()
