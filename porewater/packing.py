"""The sample: a simple-cubic lattice (Table 1) or a random packing (Table 3), built in the
system and, for a random packing, cached by everything that shapes it.

A random packing: random insertion at a loose porosity, then, without gravity, 1D
compaction by the top wall to the seating stress with a reduced friction mu_c, and
re-seating with the scene's friction. The porosity after re-seating grows with mu_c; a
scene gives mu_c or a porosity target, for which mu_c is searched (every trial from the
same inserted state)."""
from __future__ import annotations

import hashlib
import json
import os
import time
from pathlib import Path
from typing import Callable

from scipy.optimize import brentq

from postproc.files import write_json

from . import sphere_packing
from .engine import EngineError
from .records import Packed
from .scene import Scene

PROTOCOL = 5  # raise when the generator changes: cached packings of another protocol are not reused
# the packing equilibrates to its own criterion, so these DEM knobs do not shape it
DEM_NOT_IN_PACKING = ("unbalanced_ratio", "servo_tolerance", "max_steps", "local_damping", "consecutive_checks",
                      "unbalanced_reference")
FRICTION_TOLERANCE = 2e-3  # the search's tolerance on the compaction friction
MIN_FRICTION = 0.01  # frictionless packings are floppy: the full dense one took > 200 000 steps
COMPACTION_CRITERION = (1e-3, 2e-3)  # unbalanced ratio, servo tolerance: jammed, not polished
# re-seating: the DEM defaults, fixed so that a packing does not depend on the scene's accuracy
# knobs (the seat phase then equilibrates it to the scene's own criterion)
SEAT_CRITERION = (1e-4, 2e-4)
DAMPING = 0.7  # the default local damping, for the same reason
COMPACTION_CONTACTS = "contacts"  # see compact_and_seat
COMPACTION_STEPS = 5  # the compaction's step budget, in dem.max_steps
FILES = ("packed.restart", "packed.system.json", "packed.json")


def cache_dir(scene: Scene) -> Path | None:
    """Where a random packing (before the seat phase) is kept, keyed by everything that shapes it;
    None for a lattice or a data file (built in no time)."""
    if scene.packing.kind != "random":
        return None
    shape = {"protocol": PROTOCOL, "packing": scene.packing.model_dump(), "contact": scene.contact.model_dump(),
             "seating_stress_pa": scene.load.seating_stress_pa, "gravity": scene.load.gravity_m_s2,
             "dem": scene.dem.model_dump(exclude=set(DEM_NOT_IN_PACKING))}
    if scene.fluid.density_kg_m3 is not None and scene.load.gravity_m_s2 > 0:  # the buoyant weight shapes it
        shape["water_density_kg_m3"] = scene.fluid.density_kg_m3
    key = json.dumps(shape, sort_keys=True)
    root = Path(os.environ.get("POREWATER_CACHE", Path(__file__).resolve().parent.parent / "runs" / ".packings"))
    return root / hashlib.sha1(key.encode()).hexdigest()[:16]


def is_cached(scene: Scene) -> bool:
    cache = cache_dir(scene)
    return cache is not None and all((cache / f).exists() for f in FILES)


def cached_record(scene: Scene) -> Packed | None:
    """The record of the scene's cached random packing, or None."""
    if not is_cached(scene):
        return None
    return Packed.from_dict(json.loads((cache_dir(scene) / "packed.json").read_text())["record"])


def obtain(system) -> tuple[Packed, bool]:
    """Build the packing in the system, or take a random one from the cache; returns it and
    whether it was built here. A random packing is then restored from its checkpoint, fresh
    or cached alike, so both seat the same state."""
    scene = system.scene
    cache = cache_dir(scene)
    if cache is None:
        return build(system), True
    packed = cached_record(scene)
    built = packed is None
    if built:
        packed = build(system)
        system.checkpoint("packed")
        system.export_checkpoint("packed", cache)
        if system.is_root:
            write_json(cache / "packed.json", {"record": packed.to_dict()})
    else:
        system.import_checkpoint("packed", cache)
    system.restore("packed")  # LAMMPS reads a restart on rank 0 only: no race with the copy
    return packed, built


def build(system) -> Packed:
    t0 = time.perf_counter()
    system.phase = "pack"
    walls = system.initial_walls()
    p = system.scene.packing
    friction, trials = None, 0
    if p.kind == "lattice":
        system.build_lattice(walls)
    elif p.kind == "data":
        x, r, density = p.spheres()
        system.place_spheres(walls, x, r, density)
    elif p.generator == "geometric":
        try:
            generated = sphere_packing.pack_spheres(system.radii_m, p.base_m, p.porosity_target, p.seed)
        except sphere_packing.UnreachablePorosity as exc:
            raise EngineError(f"[pack] packing.porosity_target = {p.porosity_target}: {exc}") from None
        walls = list(generated.walls)
        system.place_spheres(walls, generated.positions, generated.radii, p.density_kg_m3)
        trials = 1
    else:
        system.create_box(walls)
        friction, trials = _build_random(system, walls)
    w = system.walls()
    return Packed(walls_m=list(w["position_m"]), stress_pa=list(w["stress_pa"]), porosity=system.porosity(w["position_m"]),
                  pack_s=time.perf_counter() - t0, compaction_friction=friction, packing_trials=trials)


def _build_random(system, walls) -> tuple[float, int]:
    """Insert, then compact at the scene's compaction friction or at the one the porosity
    target needs; the system holds that packing. Returns the friction and the compactions."""
    p = system.scene.packing
    inserted = system.insert_random(walls, p.n_particles, p.seed)
    if inserted != p.n_particles:
        raise EngineError(f"[pack] only {inserted} of {p.n_particles} spheres fit at "
                          f"packing.insertion_porosity = {p.insertion_porosity}: raise it")
    system.checkpoint("inserted")
    compact = lambda mu_c: compact_and_seat(system, mu_c)  # noqa: E731
    if p.compaction_friction is not None:  # at most contact.friction (scene validation)
        compact(p.compaction_friction)
        friction, trials = p.compaction_friction, 1
    else:
        friction, _, trials = search_compaction_friction(compact, p.porosity_target, p.porosity_tolerance,
                                                         MIN_FRICTION, system.scene.contact.friction)
    system.set_equilibrium_criterion()  # the scene's
    return friction, trials


def compact_and_seat(system, mu_c: float) -> float:
    """From the inserted state: 1D compaction by the top wall at friction mu_c (the base keeps
    Table 3's size, only the top moves), then re-seating with the scene's friction. Returns the
    porosity (Eqs 45-52); the system holds the packing."""
    s, r = system.scene, system.radius_m
    system.restore("inserted")
    # the protocol's contacts: the overlay, so that the re-seating at the scene's friction starts
    # without the tangential springs of the compaction's friction (as the validated packings did)
    system.set_contacts(mu_c, COMPACTION_CONTACTS)
    system.set_damping(DAMPING)  # restores reset it
    if s.load.gravity_m_s2 > 0:
        system.set_gravity(0.0)  # no sedimentation while compacting
    seat = s.load.seating_stress_pa
    system.walls_command("fixed all", f"servo zhi {seat}", f"vmax {2e-3 * r / system.dt:.6g}")
    system.set_equilibrium_criterion(*COMPACTION_CRITERION)  # the re-seating then verifies
    # from the insertion's porosity 0.8 to jamming: a long dynamic process, not an equilibrium near a
    # state, so its own budget (the user never has to raise dem.max_steps for a packing)
    system.equilibrate(f"pack: compaction with friction {mu_c:.4f}", COMPACTION_STEPS * s.dem.max_steps)
    system.set_equilibrium_criterion(*SEAT_CRITERION)
    system.walls_command(f"vmax {1e-3 * r / system.dt:.6g}", f"servo all {seat}", "fixed zlo")
    system.set_contacts(s.contact.friction, COMPACTION_CONTACTS)
    if s.load.gravity_m_s2 > 0:
        system.set_gravity(s.load.gravity_m_s2)
    system.equilibrate(f"pack: re-seating after friction {mu_c:.4f}")
    return system.porosity(system.walls()["position_m"])


def search_compaction_friction(compact: Callable[[float], float], target: float, tolerance: float,
                               lo: float, hi: float, max_iterations: int = 8) -> tuple[float, float, int]:
    """The compaction friction whose packing has porosity target +/- tolerance: brentq on
    porosity(mu) - target, bracketed by [lo, hi] (the porosity grows with the friction).
    compact(mu) builds that packing and returns its porosity; each friction is compacted once,
    and the packing of the friction returned is the last one built. Returns (friction,
    porosity, compactions); EngineError when no friction in the bracket meets the target."""
    porosity: dict[float, float] = {}

    def error(mu: float) -> float:
        if mu not in porosity:
            porosity[mu] = compact(mu)
        miss = porosity[mu] - target
        return 0.0 if abs(miss) <= tolerance else miss  # a zero stops brentq at once

    if error(lo) == 0.0:
        return lo, porosity[lo], len(porosity)
    if error(lo) > 0:
        raise EngineError(f"[pack] even compaction with friction {lo} leaves porosity {porosity[lo]:.4f} "
                          f"> packing.porosity_target = {target} (a box this small is loose "
                          "near its walls): lower the target or enlarge packing.base_m")
    if error(hi) == 0.0:
        return hi, porosity[hi], len(porosity)
    if error(hi) < 0:
        raise EngineError(f"[pack] compaction at the scene's friction already gives porosity "
                          f"{porosity[hi]:.4f} < packing.porosity_target = {target}")
    try:
        mu = brentq(error, lo, hi, xtol=FRICTION_TOLERANCE, maxiter=max_iterations)
    except RuntimeError:  # out of iterations
        mu = None
    if mu is not None and error(mu) == 0.0:
        return mu, porosity[mu], len(porosity)
    closest = min(porosity, key=lambda m: abs(porosity[m] - target))
    raise EngineError(f"[pack] no compaction friction in [{lo}, {hi}] gives porosity "
                      f"{target} +/- {tolerance} (closest: friction {closest:.4f}, porosity "
                      f"{porosity[closest]:.4f}); try another packing.seed or widen packing.porosity_tolerance")
