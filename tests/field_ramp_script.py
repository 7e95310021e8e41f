"""Run by test_field_plugin.py: a pressure ramp of fix water/field on field_script.py's packing, the
grains pushed 0.8 radii by it, with the operator at every step and frozen at several skins. Writes
(JSON) the grains' places before the ramp and after 150 of its 200 steps. argv: out, skins."""
import json
import sys

import numpy as np

from field_script import packing_in_walls
from porewater.engine import finalize_mpi


def ramp(skin: float):
    rng = np.random.default_rng(11)
    e = packing_in_walls(["degree", "1", "average", "yes", "weights", "uniform", "skin", repr(skin)])
    e.command("fix_modify walls servo zhi 3e4", "run 20")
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
