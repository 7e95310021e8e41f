#!/usr/bin/env python
"""Geometric random packing (porewater/sphere_packing.py) and its DEM seating: for each base
and porosity target, generate, load into LAMMPS (read_data) and seat with the project's deck
fragments: six frictionless walls servoed to 10 kPa (the base fixed), friction 0.5, Hooke
contacts (K_ball 3e5, kn = kt = K_ball/2, K_wall 1.5e6), density 2650, no gravity, local damping
0.7, equilibrium at unbalanced ratio 1e-4 and servo error 2e-4. Then, optionally (--load), a dry
1D load: lateral walls fixed, the top servoed to 110 kPa, m_v = strain / (delta sigma_v).
Prints one table row per case; --json writes the rows."""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core: no idle BLAS threads

import argparse
import json
import math
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from porewater.contacts import critical_timestep
from porewater.engine import WALLS, Engine, EquilibriumError
from porewater.sphere_packing import UnreachablePorosity, pack_spheres, write_lammps_data
from postproc.porosity import box_volume, core_porosity, porosity

RADIUS, DENSITY = 1.5e-3, 2650.0
K_BALL, K_WALL, FRICTION = 3.0e5, 1.5e6, 0.5
SEATING, INCREMENT = 1.0e4, 1.0e5
UNBALANCED, SERVO_TOLERANCE, DAMPING, CHECK_EVERY = 1e-4, 2e-4, 0.7, 25
SAFETY = 0.6
BASES = {300: 0.020, 1000: 0.030, 3879: 0.075, 10000: 0.075}


def coordination(x, r, walls) -> dict:
    """Mean contacts per sphere (sphere-sphere and wall), with and without rattlers (< 4)."""
    pairs = cKDTree(x).query_pairs(2.0 * r.max(), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    touching = np.linalg.norm(x[i] - x[j], axis=1) < r[i] + r[j]
    z = np.bincount(i[touching], minlength=len(r)) + np.bincount(j[touching], minlength=len(r))
    for k in range(6):
        a, sign = k // 2, (1 if k % 2 == 0 else -1)
        z += (r - sign * (x[:, a] - walls[k]) > 0).astype(int)
    stable = z >= 4
    return {"z": float(z.mean()), "z_nonrattler": float(z[stable].mean()), "rattlers": float(1 - stable.mean())}


class Seat:
    """One LAMMPS instance holding the packing, built from the deck fragments."""

    def __init__(self, packing, max_steps: int):
        self.packing, self.max_steps = packing, max_steps
        e = self.engine = Engine()
        walls = packing.walls
        margin = 4 * RADIUS
        e.fragment("system", newton="on", **{f"box_{s}_{a}": walls[2 * k + (s == "hi")] + (margin if s == "hi" else -margin)
                                            for k, a in enumerate("xyz") for s in ("lo", "hi")})
        with tempfile.TemporaryDirectory() as tmp:
            data = Path(tmp) / "packing.data"
            write_lammps_data(data, packing, DENSITY, margin)
            e.command(f"read_data {data} add append")
        mass = DENSITY * 4 / 3 * math.pi * packing.radii.min() ** 3
        kn = 0.5 * K_BALL
        self.dt = SAFETY * critical_timestep(mass, kn, K_BALL * K_WALL / (K_BALL + K_WALL), kn)
        e.fragment("water_properties")
        e.fragment("contacts", water_state="", kn_contact=kn, kt_contact=kn, friction=FRICTION, skin_m=0.1 * RADIUS)
        e.fragment("walls", **dict(zip(WALLS, walls)), kn_contact=K_BALL * K_WALL / (K_BALL + K_WALL),
                   wall_water="rigid", gain=0.5, vmax=1e-3 * RADIUS / self.dt, check_every=CHECK_EVERY)
        e.fragment("integrate", damping=DAMPING)
        e.fragment("equilibrium_criterion", unbalanced_ratio=UNBALANCED, servo_tolerance=SERVO_TOLERANCE,
                   consecutive_checks=1, reference="contact")
        e.fragment("equilibrium", check_every=CHECK_EVERY)
        e.fragment("measures")
        e.command(f"timestep {self.dt!r}")

    def state(self) -> dict:
        w = self.engine.walls()
        x = self.engine.gather("x", 3)
        r = self.engine.gather("radius", 1)
        return {"walls": w["position_m"], "stress": w["stress_pa"], "x": x, "r": r,
                "porosity": porosity(x, r, w["position_m"]), "core": core_porosity(x, r, w["position_m"]),
                **coordination(x, r, w["position_m"])}

    def seat(self) -> tuple[int, float]:
        t0 = time.perf_counter()
        self.engine.command(f"fix_modify walls servo all {SEATING}", "fix_modify walls fixed zlo")
        steps = self.engine.run_to_equilibrium("seat", self.max_steps)
        return steps, time.perf_counter() - t0

    def load_1d(self) -> tuple[int, float, float]:
        """Lateral walls fixed, top to seating + increment: returns steps, seconds, m_v (m2/N)."""
        before = self.engine.walls()
        t0 = time.perf_counter()
        self.engine.command("fix_modify walls fixed all", f"fix_modify walls servo zhi {SEATING + INCREMENT}")
        steps = self.engine.run_to_equilibrium("1D load", self.max_steps)
        after = self.engine.walls()
        strain = 1.0 - box_volume(after["position_m"]) / box_volume(before["position_m"])
        d_sigma = 0.5 * ((after["stress_pa"][4] - before["stress_pa"][4]) + (after["stress_pa"][5] - before["stress_pa"][5]))
        return steps, time.perf_counter() - t0, strain / d_sigma


def run_case(n: int, target: float, seed: int, load: bool, max_steps: int) -> dict:
    row = {"n": n, "base_mm": BASES[n] * 1e3, "target": target, "seed": seed}
    t0 = time.perf_counter()
    try:
        packing = pack_spheres(np.full(n, RADIUS), (BASES[n], BASES[n]), target, seed)
    except UnreachablePorosity as exc:
        row.update(status="unreachable", gen_s=time.perf_counter() - t0, densest=exc.reachable[0])
        return row
    row.update(gen_s=packing.seconds, gen_iterations=packing.iterations, max_overlap=packing.max_overlap,
               gen_porosity=packing.porosity, gen_core=core_porosity(packing.positions, packing.radii, packing.walls),
               gen_z=packing.coordination, height_d=packing.walls[5] / (2 * RADIUS))
    seat = Seat(packing, max_steps)
    try:
        steps, seconds = seat.seat()
    except EquilibriumError as exc:
        row.update(status="no equilibrium", error=str(exc))
        return row
    s = seat.state()
    row.update(status="seated", seat_steps=steps, seat_s=seconds, porosity=s["porosity"], core=s["core"],
               z=s["z"], z_nonrattler=s["z_nonrattler"], rattlers=s["rattlers"],
               total_s=row["gen_s"] + seconds)
    if load:
        steps, seconds, m_v = seat.load_1d()
        row.update(load_steps=steps, load_s=seconds, m_v_m2_mn=m_v * 1e6)
    seat.engine.close()
    return row


def run_baseline(n: int, target: float, seed: int) -> dict:
    """The old protocol (porewater/phases.py::_pack_random: insertion at 0.8, 1D compaction with a
    brentq-searched friction, re-seating), on the mini_dense scene resized, without gravity, then
    the scene's seat phase."""
    from porewater.phases import Oedometer
    from porewater.scene import load_scene

    b = BASES[n]
    scene = load_scene("mini_dense", [f"packing.n_particles={n}", f"packing.base_m=[{b},{b}]",
                                      f"packing.porosity_target={target}", f"packing.seed={seed}",
                                      "load.gravity_m_s2=0.0", "dem.unbalanced_ratio=1e-4"])
    row = {"n": n, "base_mm": b * 1e3, "target": target, "seed": seed, "protocol": "old compaction"}
    with tempfile.TemporaryDirectory() as tmp:
        oed = Oedometer(scene, Path(tmp))
        t0 = time.perf_counter()
        try:
            pack_s = oed.pack()
            seated = oed.seat()
        except Exception as exc:  # the old protocol's own errors (no friction meets the target)
            row.update(status="failed", gen_s=time.perf_counter() - t0, error=str(exc).splitlines()[0])
            oed.engine.close()
            return row
        x, r = oed.engine.gather("x", 3), oed.engine.gather("radius", 1)
        row.update(status="seated", gen_s=pack_s, seat_steps=oed.engine.step, seat_s=seated.wall_s,
                   porosity=seated.porosity, core=core_porosity(x, r, seated.walls_m),
                   compactions=len(oed.packing_trials), friction=oed.compaction_friction,
                   total_s=time.perf_counter() - t0, **coordination(x, r, seated.walls_m))
        oed.engine.close()
    return row


def fmt(row: dict) -> str:
    head = f"| {row['n']} | {row['base_mm']:.0f} | {row['target']:.3f} | {row['seed']} | "
    if row["status"] == "unreachable":
        return head + f"unreachable (densest ~{row['densest']:.3f}) | {row['gen_s']:.1f} | | | | | | | |"
    gen = f"{row['gen_s']:.1f} | {row['height_d']:.1f} | {row['gen_core']:.4f} | "
    if row["status"] != "seated":
        return head + "generated | " + gen + row["status"] + " | | | | |"
    mv = f"{row['m_v_m2_mn']:.4f}" if "m_v_m2_mn" in row else ""
    return (head + "seated | " + gen + f"{row['seat_steps']} | {row['seat_s']:.1f} | {row['porosity']:.4f} | "
            f"{row['core']:.4f} | {row['z']:.2f} / {row['z_nonrattler']:.2f} ({100 * row['rattlers']:.0f} %) | {mv} |")


def fmt_baseline(row: dict) -> str:
    head = f"| {row['n']} | {row['base_mm']:.0f} | {row['target']:.3f} | {row['seed']} | "
    if row["status"] != "seated":
        return head + f"old protocol failed: {row['error']} | {row['gen_s']:.1f} |"
    return (head + f"old protocol ({row['compactions']} compactions, friction {row['friction']:.3f}) | "
            f"{row['gen_s']:.1f} | | | {row['seat_steps']} (all) | {row['seat_s']:.1f} | {row['porosity']:.4f} | "
            f"{row['core']:.4f} | {row['z']:.2f} / {row['z_nonrattler']:.2f} ({100 * row['rattlers']:.0f} %) | |")


HEADER = ("| N | base mm | target | seed | status | generator s | H / d | core after gen | seat steps | seat s | "
          "porosity seated | core seated | z / z w/o rattlers (rattlers) | m_v m2/MN |\n" + "|---" * 14 + "|")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--n", type=int, nargs="+", default=[300, 1000, 3879], choices=sorted(BASES))
    parser.add_argument("--targets", type=float, nargs="+", default=[0.38, 0.40, 0.42, 0.44])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1])
    parser.add_argument("--load", action="store_true", help="also the dry 1D load of +0.1 MPa (m_v)")
    parser.add_argument("--max-steps", type=int, default=400_000)
    parser.add_argument("--json", type=Path)
    parser.add_argument("--baseline", action="store_true",
                        help="also the old compaction protocol, interleaved (same N, base, target, seed)")
    args = parser.parse_args()
    rows = []
    print(HEADER, flush=True)
    for n in args.n:
        for target in args.targets:
            for seed in args.seeds:
                row = run_case(n, target, seed, args.load, args.max_steps)
                rows.append(row)
                print(fmt(row), flush=True)
                if args.baseline:
                    old = run_baseline(n, target, seed)
                    rows.append(old)
                    print(fmt_baseline(old), flush=True)
                if args.json:
                    args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
