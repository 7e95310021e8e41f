"""A small frictional packing in motion, for comparing pair styles: 125 jittered spheres
between the oedometer walls, wet (K_w drawn per particle), kicked with random velocities
and the top wall servoed, so that contacts slide at the Coulomb limit, open and form."""
from __future__ import annotations

import numpy as np

from reference import jittered_packing
from small import K_BALL, RADIUS, set_by_id, system

N_SIDE = 5
SPAN = N_SIDE * 2 * RADIUS * 0.995
WALLS = tuple([0.2 * RADIUS - 0.5 * SPAN, 0.5 * SPAN - 0.2 * RADIUS] * 3)
TIMESTEP = 1e-6  # s: a quarter of the stiffest contact's period and less


def sliding_packing(contacts: str, newton: str = "on", friction: float = 0.5, speed: float = 0.1, seed: int = 5):
    """The packing (centred on the origin, so two ranks split it) with water active, at step 0."""
    x = jittered_packing(N_SIDE, RADIUS, seed=seed) - 0.5 * SPAN
    e = system(x, walls=WALLS, box=0.02, contacts=contacts, newton=newton, friction=friction)
    e.command("run 0", "activate_water")
    rng = np.random.default_rng(seed)
    set_by_id(e, "d_kw", rng.uniform(0.2, 2.0, len(x)) * K_BALL)
    set_by_id(e, "v", rng.normal(0.0, speed, (len(x), 3)))
    e.command(f"timestep {TIMESTEP}", "fix_modify walls servo zhi 2e4", "run 0")
    return e


def contacts_of(x: np.ndarray) -> set[tuple[int, int]]:
    """Overlapping pairs (equal radii) by brute force."""
    d = np.linalg.norm(x[:, None] - x[None], axis=-1)
    i, j = np.nonzero(np.triu(d < 2 * RADIUS, 1))
    return set(zip(i.tolist(), j.tolist()))


def water_stress(e) -> np.ndarray:
    """compute water/stress/atom, ordered by atom ID (serial)."""
    ids = e.atoms("id")
    stress = np.empty((len(ids), 6))
    stress[ids - 1] = e.lmp.numpy.extract_compute("water_stress", 1, 2)[: len(ids)]
    return stress
