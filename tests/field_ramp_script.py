"""Run by test_field_plugin.py: a pressure ramp of fix water/field on field_script.py's packing, the
grains pushed 0.8 radii by it, with the operator at every step and frozen at several skins. Writes
(JSON) the grains' places before the ramp and after 150 of its 200 steps. argv: out, skins."""
import json
import sys

import numpy as np

from field_script import radii, walls, x_init
from porewater.engine import Engine, finalize_mpi
from small import K_BALL, K_WALL, RADIUS


def ramp(skin: float):
    rng = np.random.default_rng(11)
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
    e.command(f"fix field all water/field walls walls cells 3 2 4 degree 1 average yes weights uniform skin {skin!r}")
    e.fragment("walls", xlo=walls[0], xhi=walls[1], ylo=walls[2], yhi=walls[3], zlo=walls[4], zhi=walls[5],
               kn_contact=K_BALL * K_WALL / (K_BALL + K_WALL), wall_water="rigid", gain=0.5, vmax=0.1, check_every=25)
    e.command("fix integrate all nve/sphere", "timestep 1e-6", "fix_modify walls servo zhi 3e4", "run 20")
    before = e.gather("x", 3)
    p = rng.normal(2e5, 1e5, 4 * 3 * 5)
    e.command("fix_modify field ramp 200", "fix_modify field pressure " + " ".join(repr(float(v)) for v in p), "run 150")
    after = e.gather("x", 3)
    e.close()
    return {"skin": skin, "before": before.tolist(), "after": after.tolist()}


if __name__ == "__main__":
    results = [ramp(float(s)) for s in sys.argv[2:]]
    with open(sys.argv[1], "w") as fh:
        json.dump(results, fh)
    finalize_mpi()
