"""Run under mpirun by test_fused_pair.py: pair gran/hooke/history/water along the sliding
run of sliding.py (newton on and off), with a write_restart halfway and a restored copy
run on; forces, torques and water stress by atom ID, and which atoms rank 0 owned."""
import json
import sys
from pathlib import Path

import numpy as np

from porewater.engine import Engine, finalize_mpi
from sliding import TIMESTEP, WALLS, sliding_packing  # tests/ is the script's own folder
from small import styles

CHUNKS, CHUNK = 6, 500
out = Path(sys.argv[1])


def state(e):
    stress = np.ctypeslib.as_array(e.lmp.gather("c_water_stress", 1, 6)).reshape(-1, 6)
    return {"forces": e.gather("f", 3).tolist(), "torques": e.gather("torque", 3).tolist(),
            "stress": stress.tolist()}


result = {}
for newton in ("on", "off"):
    e = sliding_packing("contacts_fused", newton)
    owned_start = sorted(e.atoms("id").tolist())
    for chunk in range(CHUNKS):
        if chunk == CHUNKS // 2:
            e.command(f"write_restart {out.with_suffix(f'.{newton}.restart')}")
        e.command(f"run {CHUNK}")
    result[newton] = {**state(e), "ranks": e.nprocs, "nghost_rank0": e.lmp.extract_global("nghost"),
                      "owned_rank0": [owned_start, sorted(e.atoms("id").tolist())]}
    e.close()
    restored = Engine()
    restored.command("units si", "atom_style sphere", f"newton {newton}",
                     f"read_restart {out.with_suffix(f'.{newton}.restart')}", "comm_modify vel yes")
    styles(restored, walls=WALLS, contacts="contacts_fused", water_state="active")
    restored.command("compute water_stress all water/stress/atom", "adopt_contact_history", f"timestep {TIMESTEP}",
                     *[f"run {CHUNK}"] * (CHUNKS - CHUNKS // 2))
    result[newton]["restored"] = state(restored)
if restored.rank == 0:
    out.write_text(json.dumps(result))
finalize_mpi()
