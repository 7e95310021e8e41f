#!/usr/bin/env python
"""Cost of the water element: time per atom-step of a seated 25 x 25 x 5 simple-cubic
lattice (r = 1.5 mm, Table 1) between the oedometer walls, in one process, with granular
contacts only (bare), with granular + water under hybrid/overlay (overlay) and with the
two in one contact loop, pair gran/hooke/history/water (fused); water active, K_w = 264
K_ball; and the fused pair with the grid's pore-pressure field (fix water/field, docs/plugin.md:
cells' centres on 5 x 5 x 5 cells, the gradient averaged over each grain (the scenes' default), local
weights (the scenes' default is uniform: 2 % cheaper, docs/validation.md), nodal pressures varying
in x, y and z, the nodes' volume changes accumulated), its operator evaluated at every step and
frozen within the scenes' skin (dem.field_skin_radii). All interleaved in one run, same steps,
best of the repeats. Each timed run's setup renews every frozen operator (once per grain a run);
beyond that the seated lattice hardly moves: the renewals per grain-step beyond the setup's are
printed (the scenes' own are in stages.csv, field_renewals_per_grain_step).
Last lines: water_overhead_ratio=X (overlay / bare, target X <= 1.2),
fused_overhead_ratio=X (fused / bare, target X <= 1.10),
field_every_step_overhead_ratio=X, the renewals, and
field_overhead_ratio=X (the field at the scenes' skin / the same fused pair without it, target X <= 1.10)."""
from __future__ import annotations

import os

# one BLAS thread per process: MPI ranks fill the cores, and idle BLAS threads spin
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import time

import numpy as np

from porewater.contacts import critical_timestep
from porewater.engine import Engine
from porewater.field_system import FIELD
from porewater.scene import Scene

K_BALL, K_WALL, RADIUS, DENSITY = 1.4e5, 7.0e5, 1.5e-3, 2650.0
NX, NY, NZ = 25, 25, 5


KINDS = ("bare", "overlay", "fused", "fused_dry", "field_every_step", "field")
LABELS = {"bare": "granular only", "overlay": "granular + water (hybrid/overlay)",
          "fused": "gran/hooke/history/water (fused)", "fused_dry": "fused, K_w = 0 (the field's pair)",
          "field_every_step": "fused, K_w = 0 + field, every step",
          "field": "fused, K_w = 0 + field, frozen"}
FIELD_CELLS = (5, 5, 5)
FIELD_SKIN = Scene.model_fields["dem"].default.field_skin_radii  # the scenes' default


def build(kind: str, skin_radii: float = 0.0) -> tuple[Engine, float]:
    water = kind in ("overlay", "fused")
    e = Engine()
    d = 2 * RADIUS
    walls = dict(xlo=0.0, xhi=NX * d, ylo=0.0, yhi=NY * d, zlo=0.0, zhi=NZ * d)
    m = 2 * d
    e.fragment("system", newton="on", box_lo_x=-m, box_hi_x=NX * d + m, box_lo_y=-m, box_hi_y=NY * d + m,
               box_lo_z=-m, box_hi_z=NZ * d + m)
    e.fragment("lattice", diameter_m=d, density_kg_m3=DENSITY, nx=NX, ny=NY, nz=NZ)
    e.fragment("water_properties")
    if kind.startswith("field") or kind == "fused_dry":
        pass  # the fused pair, below, with the field
    elif water:
        e.fragment("contacts" if kind == "overlay" else "contacts_fused", water_state="",
                   kn_contact=0.5 * K_BALL, kt_contact=0.5 * K_BALL, friction=0.5, skin_m=0.1 * RADIUS)
    elif kind == "bare":  # the same solid contact without the overlay
        e.command(f"pair_style gran/hooke/history {0.5 * K_BALL} {0.5 * K_BALL} 0.0 0.0 0.5 0",
                  "pair_coeff * *", f"neighbor {0.1 * RADIUS} bin", "neigh_modify delay 0 every 1 check yes")
    if kind.startswith("field") or kind == "fused_dry":  # the water as the grid's field: the fused pair, K_w = 0
        e.fragment("contacts_fused", water_state="", kn_contact=0.5 * K_BALL, kt_contact=0.5 * K_BALL, friction=0.5,
                   skin_m=0.1 * RADIUS)
    if kind.startswith("field"):  # before the walls: they take its face loads
        cells = " ".join(str(n - 1) for n in FIELD_CELLS)  # the cells' centres carry the nodes
        skin = skin_radii if kind == "field" else 0.0
        e.fragment("field", cells=cells, degree=1, average="yes", weights="local", loads="exact",
                   insets="centre x centre y centre z", skin=repr(float(skin)))
    e.fragment("walls", **walls, kn_contact=K_BALL * K_WALL / (K_BALL + K_WALL),
               wall_water="rigid", gain=0.5, vmax=1.0, check_every=25)
    e.fragment("integrate", damping=0.7)
    mass = DENSITY * 4 / 3 * 3.141592653589793 * RADIUS**3
    kw = 264 * K_BALL if water else 0.0
    dt = 0.25 * critical_timestep(mass, 0.5 * K_BALL + 0.5 * kw, K_BALL * K_WALL / (K_BALL + K_WALL) + kw,
                                  0.5 * K_BALL)
    e.command(f"timestep {dt!r}", "fix_modify walls servo all 1e4", "fix_modify walls fixed zlo", "run 3000")
    if water:
        e.command("activate_water")
        e.atoms("d_kw")[:] = kw
        e.command("fix_modify walls servo zhi 1.1e5", "run 200")
    if kind.startswith("field"):
        n = int(np.prod(np.array(FIELD_CELLS)))
        x, y, z = np.meshgrid(*(np.linspace(0, 1, k) for k in FIELD_CELLS), indexing="ij")
        p = 1e5 * (1 - 0.5 * z - 0.2 * x * y).ravel()[:n]
        e.command("fix_modify field pressure " + " ".join(repr(float(v)) for v in p),
                  "fix_modify walls servo zhi 1.1e5", "run 200")
    return e, dt


def time_per_atom_step(e: Engine, steps: int) -> float:
    e.command("run 0")
    t0 = time.perf_counter()
    e.command(f"run {steps} pre no post no")
    return (time.perf_counter() - t0) / (steps * NX * NY * NZ)


def renewals_per_grain_step(e: Engine, steps: int) -> float:
    """The frozen field's operator renewals in one run of steps, less its setup's (one per grain)."""
    e.command("fix_modify field volumes reset", f"run {steps} pre no post no")
    grains = NX * NY * NZ
    return (e.lmp.numpy.extract_fix("field", 0, 1, FIELD["RENEWALS"] - 1) - grains) / (grains * steps)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    # short timed runs, many of them: on a shared machine a short one more often runs unpreempted
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--skin", type=float, default=FIELD_SKIN,
                        help="the frozen field's skin in radii (default: the scenes' dem.field_skin_radii)")
    args = parser.parse_args()
    engines = {kind: build(kind, args.skin)[0] for kind in KINDS}
    best = dict.fromkeys(KINDS, float("inf"))
    for _ in range(args.repeats):  # interleaved, so a drift of the machine hits all alike
        for kind, e in engines.items():
            best[kind] = min(best[kind], time_per_atom_step(e, args.steps))
    renewed = renewals_per_grain_step(engines["field"], args.steps)
    for kind, e in engines.items():
        print(f"{LABELS[kind]:34s}: {best[kind] * 1e9:8.1f} ns per atom-step ({args.steps} steps, best of "
              f"{args.repeats} interleaved, {e.nprocs} rank(s))")
        e.close()
    print(f"water_overhead_ratio={best['overlay'] / best['bare']:.3f}")
    print(f"fused_overhead_ratio={best['fused'] / best['bare']:.3f}")
    print(f"field_every_step_overhead_ratio={best['field_every_step'] / best['fused_dry']:.3f}")
    print(f"field's operator renewals per grain-step at skin {args.skin}, beyond each run's setup: {renewed:.2e}")
    print(f"field_overhead_ratio={best['field'] / best['fused_dry']:.3f}")


if __name__ == "__main__":
    main()
