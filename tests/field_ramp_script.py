"""Run by test_field_plugin.py: a pressure ramp of fix water/field on field_script.py's packing, the
grains pushed 0.8 radii by it, with the operator at every step and frozen at several skins. Writes
(JSON) the grains' places before the ramp and after 150 of its 200 steps, the grains that changed
rank and the nodes' volume changes over the ramp. argv: out, skins."""
import json
import os
import sys

import numpy as np

from field_script import packing_in_walls
from porewater.engine import _vector_layout, finalize_mpi


def ramp(skin: float):
    rng = np.random.default_rng(11)
    e = packing_in_walls(["degree", "1", "average", "yes", "weights", "uniform", "skin", repr(skin)])
    e.command("fix_modify walls servo zhi 3e4", "run 20")
    before = e.gather("x", 3)
    ids_before = set(e.atoms("id").tolist())  # this rank's grains
    p = rng.normal(2e5, 1e5, 4 * 3 * 5)
    e.command("fix_modify field volumes reset", "fix_modify field ramp 200", "fix_modify field pressure " + " ".join(repr(float(v)) for v in p), "run 150")
    after = e.gather("x", 3)
    moved = len(ids_before ^ set(e.atoms("id").tolist()))  # grains that changed rank
    size = _vector_layout("field_vector.h")["SIZE"]
    dv = [e.lmp.numpy.extract_fix("field", 0, 1, size + i) for i in range(len(p))]  # since the ramp's start
    e.close()
    return {"skin": skin, "before": before.tolist(), "after": after.tolist(), "changed_rank": moved, "dv": dv}


if __name__ == "__main__":
    results = [ramp(float(s)) for s in sys.argv[2:]]
    if os.environ.get("PMI_RANK", "0") == "0":  # rank 0 writes (MPICH's launcher names the rank)
        with open(sys.argv[1], "w") as fh:
            json.dump(results, fh)
    finalize_mpi()
