"""The phases of an oedometer run (METHOD.md section 3), each ending in verified
equilibrium and a checkpoint: pack -> seat -> calibrate -> undrained -> dissipate."""
from __future__ import annotations

import math
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from postproc import porosity as porosity_mod
from postproc import terzaghi
from postproc.chain import Chain
from postproc.report import write_json

from .contacts import ContactStiffness, critical_timestep
from .engine import WALLS, Engine, EngineError
from .records import Calibration, Layer, Seated, Stage, Undrained
from .scene import Scene
from .solver import LayerSolution, solve_bisection, solve_broyden, stiffness_from_beta, warm_start


def b_parameter(porosity: float, water_compressibility: float, skeleton_compressibility: float) -> float:
    """Eq 23: B = 1 / (1 + n0 C_w / C_s)."""
    return 1.0 / (1.0 + porosity * water_compressibility / skeleton_compressibility)


PACK_FRICTION_TOLERANCE = 2e-3  # brentq's tolerance on the compaction friction
PACK_UNBALANCED_RATIO, PACK_SERVO_TOLERANCE = 1e-3, 2e-3  # compaction: jammed, not polished
PACK_MIN_FRICTION = 0.01  # frictionless packings are floppy: the full dense one took > 200 000 steps
# re-seating: the DEM defaults, fixed so that a packing does not depend on the scene's accuracy
# knobs (the seat phase then equilibrates it to the scene's own criterion)
PACK_SEAT_UNBALANCED_RATIO, PACK_SEAT_SERVO_TOLERANCE = 1e-4, 2e-4
PACK_DAMPING = 0.7  # the default local damping, for the same reason


class _PackingFound(Exception):
    def __init__(self, friction: float):
        self.friction = friction


class Oedometer:
    """One scene on one engine. Files go to out_dir (rank 0 only)."""

    def __init__(self, scene: Scene, out_dir: Path):
        self.scene = scene
        self.out = Path(out_dir)
        self.state_dir = self.out / "state"
        self.engine = Engine(log_file=self.out / "lammps.log")
        self.is_root = self.engine.rank == 0
        p, c = scene.packing, scene.contact
        self.radius = p.radius_m
        self.diameter = 2 * p.radius_m
        self.volume_particle = 4.0 / 3.0 * math.pi * p.radius_m**3
        self.mass = p.density_kg_m3 * self.volume_particle
        self.stiffness = ContactStiffness.of_scene(scene)
        self.k_ball = c.ball_normal_stiffness_n_m
        self.k_wall = c.wall_normal_stiffness_n_m
        self.k_ball_wall = self.k_ball * self.k_wall / (self.k_ball + self.k_wall)  # PFC series
        self.k_tangential = 0.5 * self.k_ball / c.ball_stiffness_ratio
        self.water_active = False
        self.k_w_max = 0.0
        self.dt = None
        self.compaction_friction = None  # random packing: the mu_c that met the target
        self.packing_trials: list[tuple[float, float]] = []  # (mu_c, porosity) per compaction

    # --- building and restoring the LAMMPS system ----------------------------------
    def _initial_walls(self) -> list[float]:
        p, d = self.scene.packing, self.diameter
        if p.kind == "lattice":
            nx, ny, nz = p.lattice
            return [0.0, nx * d, 0.0, ny * d, 0.0, nz * d]
        solids = p.n_particles * self.volume_particle
        height = solids / (1.0 - p.insertion_porosity) / (p.base_m[0] * p.base_m[1])
        return [0.0, p.base_m[0], 0.0, p.base_m[1], 0.0, height]

    def _box(self, walls) -> dict:
        margin = 2 * self.diameter
        return {f"box_{s}_{a}": walls[2 * i + (s == "hi")] + (margin if s == "hi" else -margin)
                for i, a in enumerate("xyz") for s in ("lo", "hi")}

    def _contacts(self, friction: float) -> None:
        self.engine.fragment("contacts", water_state="active" if self.water_active else "",
                             kn_contact=0.5 * self.k_ball, kt_contact=self.k_tangential, friction=friction,
                             skin_m=self.scene.dem.neighbor_skin_fraction * self.radius)

    def _styles(self, walls, friction: float | None = None) -> None:
        """Everything after atoms and box: the same on a fresh build and on a restore."""
        e, s = self.engine, self.scene
        e.fragment("water_properties")
        self._contacts(s.contact.friction if friction is None else friction)
        if s.load.gravity_m_s2 > 0:  # a scene without gravity gets no gravity fix
            e.fragment("gravity", gravity_m_s2=s.load.gravity_m_s2, density_kg_m3=s.packing.density_kg_m3)
        e.fragment("walls", **dict(zip(WALLS, walls)), kn_contact=self.k_ball_wall,
                   wall_water=self.stiffness.wall_water_option(), gain=s.dem.servo_gain,
                   vmax=1e-3 * self.radius / self._timestep(0.0),
                   servo_tolerance=s.dem.servo_tolerance, check_every=s.dem.check_every)
        e.fragment("integrate", damping=s.dem.local_damping)
        e.fragment("equilibrium_criterion", unbalanced_ratio=s.dem.unbalanced_ratio,
                   servo_tolerance=s.dem.servo_tolerance)
        e.fragment("equilibrium", check_every=s.dem.check_every)
        e.fragment("measures")
        if self.water_active:
            e.fragment("layers")
        self.set_timestep()

    def pack(self) -> float:
        """Build the packing; returns the wall time spent (s)."""
        t0 = time.perf_counter()
        e, p = self.engine, self.scene.packing
        e.phase = "pack"
        walls = self._initial_walls()
        e.fragment("system", newton="on", **self._box(walls))
        if p.kind == "lattice":  # regular packing: simple-cubic lattice of touching spheres (Table 1)
            nx, ny, nz = p.lattice
            e.fragment("lattice", diameter_m=self.diameter, density_kg_m3=p.density_kg_m3, nx=nx, ny=ny, nz=nz)
            self._styles(walls)
        else:
            self._pack_random(walls)
        return time.perf_counter() - t0

    def _pack_random(self, walls) -> None:
        """Irregular packing (Table 3): random insertion at a loose porosity, then, without
        gravity, 1D compaction by the top wall to the seating stress with a reduced friction mu_c, and
        re-seating with the scene's friction. The final porosity grows with mu_c: brentq
        finds the mu_c that gives the target (every trial from the same inserted state), or
        packing.compaction_friction gives mu_c."""
        e, p = self.engine, self.scene.packing
        r = self.radius
        e.fragment("random_insert", xlo=walls[0] + r, xhi=walls[1] - r, ylo=walls[2] + r, yhi=walls[3] - r,
                   zlo=walls[4] + r, zhi=walls[5] - r, n_particles=p.n_particles, seed=p.seed,
                   diameter_m=self.diameter, density_kg_m3=p.density_kg_m3)
        inserted = self.engine.lmp.get_natoms()
        if inserted != p.n_particles:
            raise EngineError(f"[pack] only {inserted} of {p.n_particles} spheres fit at "
                              f"packing.insertion_porosity = {p.insertion_porosity}: raise it")
        self._styles(walls)
        self.checkpoint("inserted", {})
        trials = self.packing_trials = []

        def porosity_after(mu_c: float) -> float:
            self.restore("inserted")
            self._contacts(mu_c)
            e.command(f"fix damping all damping/cundall {PACK_DAMPING} {PACK_DAMPING}")  # restores reset it
            if self.scene.load.gravity_m_s2 > 0:
                e.command("variable gravity_m_s2 equal 0.0")  # no sedimentation while compacting
            seat = self.scene.load.seating_stress_pa
            # 1D compaction: the base keeps its size (Table 3's 75 x 75 mm), only the top moves
            e.command("fix_modify walls fixed all", f"fix_modify walls servo zhi {seat}",
                      f"fix_modify walls vmax {2e-3 * r / self.dt:.6g}")
            # the compaction only has to jam: a looser criterion, the re-seating then verifies
            self._equilibrium_criterion(PACK_UNBALANCED_RATIO, PACK_SERVO_TOLERANCE)
            self.equilibrate(f"pack: compaction with friction {mu_c:.4f}")
            self._equilibrium_criterion(PACK_SEAT_UNBALANCED_RATIO, PACK_SEAT_SERVO_TOLERANCE)
            e.command(f"fix_modify walls vmax {1e-3 * r / self.dt:.6g}",
                      f"fix_modify walls servo all {seat}", "fix_modify walls fixed zlo")
            self._contacts(self.scene.contact.friction)
            if self.scene.load.gravity_m_s2 > 0:
                e.command(f"variable gravity_m_s2 equal {self.scene.load.gravity_m_s2}")
            self.equilibrate(f"pack: re-seating after friction {mu_c:.4f}")
            n = self.porosity(self.walls()["position_m"])
            trials.append((mu_c, n))
            # a given compaction friction compacts once; a target is met within its tolerance
            if p.porosity_target is None or abs(n - p.porosity_target) <= p.porosity_tolerance:
                raise _PackingFound(mu_c)
            return n - p.porosity_target

        try:
            if p.compaction_friction is not None:  # at most contact.friction (scene validation)
                porosity_after(p.compaction_friction)
            self._bracket_compaction_friction(porosity_after)
        except _PackingFound as found:  # the engine holds the packing that met the target
            self.compaction_friction = found.friction
        self._equilibrium_criterion(self.scene.dem.unbalanced_ratio, self.scene.dem.servo_tolerance)

    def _bracket_compaction_friction(self, porosity_after) -> None:
        p = self.scene.packing
        lo, hi = PACK_MIN_FRICTION, self.scene.contact.friction
        f_lo = porosity_after(lo)
        if f_lo > 0:
            raise EngineError(f"[pack] even compaction with friction {lo} leaves porosity {f_lo + p.porosity_target:.4f} "
                              f"> packing.porosity_target = {p.porosity_target} (a box this small is loose "
                              "near its walls): lower the target or enlarge packing.base_m")
        f_hi = porosity_after(hi)
        if f_hi < 0:
            raise EngineError(f"[pack] compaction at the scene's friction already gives porosity "
                              f"{f_hi + p.porosity_target:.4f} < packing.porosity_target = {p.porosity_target}")
        try:
            mu = brentq(porosity_after, lo, hi, xtol=PACK_FRICTION_TOLERANCE, maxiter=8)
        except RuntimeError:  # brentq out of iterations
            mu = min(self.packing_trials, key=lambda t: abs(t[1] - p.porosity_target))[0]
        porosity_after(mu)  # within xtol of the root but not of the target: the porosity is noisy
        raise EngineError(f"[pack] no compaction friction in [{lo}, {hi}] gives porosity "
                          f"{p.porosity_target} +/- {p.porosity_tolerance} (closest: friction {mu:.4f}); "
                          "try another packing.seed or widen packing.porosity_tolerance")

    def restore(self, name: str) -> None:
        e = self.engine
        e.phase = f"restore {name}"
        e.command("clear", "units si", "atom_style sphere", "newton on",
                  f"read_restart {self.state_dir / (name + '.restart')}", "comm_modify vel yes")
        self._styles(self._initial_walls())  # wall positions come back from the restart
        e.command("adopt_contact_history")  # else the tangential forces restart from zero

    def checkpoint(self, name: str, record) -> None:
        """State (LAMMPS restart) and record (JSON), each written atomically."""
        self.state_dir.mkdir(parents=True, exist_ok=True)
        tmp = self.state_dir / f"{name}.restart.tmp"
        self.engine.command(f"write_restart {tmp}")
        if self.is_root:
            tmp.replace(self.state_dir / f"{name}.restart")
            write_json(self.state_dir / f"{name}.json", {"water_active": self.water_active,
                                                         "k_w_max": self.k_w_max, "record": record})

    # --- time step and water stiffness ---------------------------------------------
    def _timestep(self, k_w_max: float, safety: float | None = None) -> float:
        """dt = safety * min sqrt(m_eff / k_total), water included (METHOD.md s.5)."""
        k_wall_water = (k_w_max * self.k_wall / (k_w_max + self.k_wall)
                        if self.scene.contact.wall_water == "series" and k_w_max > 0 else k_w_max)
        dt = critical_timestep(self.mass, 0.5 * self.k_ball + 0.5 * k_w_max,
                               self.k_ball_wall + k_wall_water, self.k_tangential)
        return (self.scene.dem.timestep_safety if safety is None else safety) * dt

    def set_timestep(self) -> None:
        """Follows the stiffest contact whenever K_w changes (density scaling keeps it dry)."""
        k_w = 0.0 if self.scene.dem.density_scaling else self.k_w_max
        fixed = self.scene.dem.timestep_s
        if fixed is None:
            self.dt = self._timestep(k_w)
        else:
            limit = self._timestep(k_w, safety=1.0)
            if fixed > limit:
                raise EngineError(f"[{self.engine.phase}] dem.timestep_s = {fixed:.4g} s is above the stable "
                                  f"limit {limit:.4g} s of the stiffest contact (K_w max {self.k_w_max:.4g} N/m)")
            self.dt = fixed
        self.engine.command(f"timestep {self.dt:.10g}")

    def set_water_stiffness(self, k_w_layers) -> None:
        """K_w per layer (layer 1 on top) on the local atoms; ghosts refresh on the next run."""
        k_w_layers = np.asarray(k_w_layers, float)
        layer = self.engine.atoms("i_layer")
        kw = self.engine.atoms("d_kw")
        kw[:] = np.where(layer > 0, k_w_layers[np.clip(layer - 1, 0, len(k_w_layers) - 1)], 0.0)
        self.k_w_max = float(k_w_layers.max())
        if self.scene.dem.density_scaling:
            self.scale_masses()
        self.set_timestep()

    def scale_masses(self) -> None:
        """m_i = m (1 + 2 K_w,i / K_ball): the ball-ball contact is the stiffest one a particle
        can have (0.5 K_ball + K_w,c with K_w,c <= K_w,i, Eq 18; a wall contact moves the full
        mass against less), so sqrt(m_eff / k) stays at or above its dry value on every contact,
        also on those that form during the run (a rattler wets the moment it touches)."""
        kw = self.engine.atoms("d_kw")
        self.engine.atoms("rmass")[:] = self.mass * (1.0 + 2.0 * kw / self.k_ball)

    # --- measures -------------------------------------------------------------------
    def _equilibrium_criterion(self, unbalanced_ratio: float, servo_tolerance: float) -> None:
        self.engine.command("variable equilibrium delete")
        self.engine.fragment("equilibrium_criterion", unbalanced_ratio=unbalanced_ratio,
                             servo_tolerance=servo_tolerance)

    def equilibrate(self, stage: str) -> int:
        self.engine.phase = stage
        return self.engine.run_to_equilibrium(stage, self.scene.dem.max_steps)

    def walls(self) -> dict:
        return self.engine.walls()

    def porosity(self, walls_m) -> float:
        x = self.engine.gather("x", 3)
        r = self.engine.gather("radius", 1)
        return porosity_mod.porosity(x, r, walls_m)

    def grain_volume(self) -> float:
        return self.scene.n_particles * self.volume_particle

    def _measure_stress(self, sums: np.ndarray) -> np.ndarray:
        """Eq 36 sums in the scene's measure: zz (vertical) or a third of the trace (mean)."""
        if self.scene.dissipation.pore_pressure_measure == "vertical":
            return sums[..., 2]
        return sums[..., :3].sum(axis=-1) / 3.0

    def layer_pore_pressure(self, porosity: float) -> np.ndarray:
        """Layer means of u_m = (1 - n) / V_m * sum (Eq 36), Pa."""
        sums = self.engine.compute_array("layer_sums")
        counts = sums[:, 3]
        if np.any(counts == 0):
            raise EngineError(f"[{self.engine.phase}] a layer holds no particle: {counts}")
        return (1.0 - porosity) / self.volume_particle * self._measure_stress(sums) / counts

    def sample_pore_pressure(self, porosity: float) -> float:
        sums = np.array(self.engine.lmp.numpy.extract_compute("sample_sums", 0, 1), copy=True)
        return float((1.0 - porosity) / self.volume_particle * self._measure_stress(sums)
                     / self.scene.n_particles)

    def stress_in_measure(self, stress_pa) -> float:
        """Total stress from the walls in the scene's measure (axis means of wall pairs)."""
        axes = 0.5 * (np.asarray(stress_pa)[0::2] + np.asarray(stress_pa)[1::2])
        return float(axes[2] if self.scene.dissipation.pore_pressure_measure == "vertical" else axes.mean())

    # --- phases ---------------------------------------------------------------------
    def packed_record(self, pack_s: float) -> Seated:
        """The random packing as built (before the seat phase), for the cache."""
        w = self.walls()
        return Seated(list(w["position_m"]), list(w["stress_pa"]), self.porosity(w["position_m"]), 0, 0.0,
                      pack_s, self.compaction_friction, len(self.packing_trials))

    def seat(self) -> Seated:
        """Servo the walls to the seating stress, dry, to equilibrium (the reference). The
        base (zlo) stays fixed: with gravity it carries the weight on top of the seating
        stress, so servoing both z walls would let the sample sink."""
        t0 = time.perf_counter()
        self.engine.command(f"fix_modify walls servo all {self.scene.load.seating_stress_pa}",
                            "fix_modify walls fixed zlo")
        steps = self.equilibrate("seat")
        w = self.walls()
        return Seated(list(w["position_m"]), list(w["stress_pa"]), self.porosity(w["position_m"]),
                      steps, time.perf_counter() - t0)

    def _load(self, stage: str, axes: str) -> tuple[int, dict]:
        """Servo the walls of `axes` to seating + increment (others fixed), equilibrate."""
        s = self.scene.load
        self.engine.command("fix_modify walls fixed all")
        loaded = s.seating_stress_pa + s.stress_increment_pa
        for a in axes:
            self.engine.command(f"fix_modify walls servo {a}hi {loaded}")
            if a != "z":
                self.engine.command(f"fix_modify walls servo {a}lo {loaded}")
        return self.equilibrate(stage), self.walls()

    def calibrate(self, seated: Seated) -> Calibration:
        """Drained, dry: m_v by Eq 39 (lateral walls fixed), C_s isotropic (Eq 22), B (Eq 23)."""
        t0 = time.perf_counter()
        s = self.scene
        grains = self.grain_volume()
        v0 = porosity_mod.box_volume(seated.walls_m)
        e0 = v0 / grains - 1.0  # void ratio with incompressible grains (see README)
        sig0 = np.asarray(seated.stress_pa)

        self.restore("seated")
        steps_1d, w1 = self._load("calibrate 1D", "z")
        e1 = porosity_mod.box_volume(w1["position_m"]) / grains - 1.0
        d_sigma_v = 0.5 * ((w1["stress_pa"][4] - sig0[4]) + (w1["stress_pa"][5] - sig0[5]))
        m_v = (e0 - e1) / ((1.0 + e0) * d_sigma_v)  # Eq 39

        self.restore("seated")
        steps_iso, wi = self._load("calibrate isotropic", "xyz")
        dv = v0 - porosity_mod.box_volume(wi["position_m"])
        c_s = (dv / v0) / np.mean(wi["stress_pa"] - sig0)  # Eq 22

        n0 = seated.porosity
        cw = s.fluid.water_compressibility_m2_n
        b_eq23, b_1d = b_parameter(n0, cw, c_s), b_parameter(n0, cw, m_v)
        target = {"eq23": b_eq23, "1d": b_1d}.get(s.load.b_value, s.load.b_value)
        chain = self.chain()
        record = Calibration(m_v, chain.drained_m_v() if chain else None, c_s, n0, b_eq23, b_1d,
                             float(target), steps_1d + steps_iso, time.perf_counter() - t0)
        if self.is_root:
            write_json(self.state_dir / "calibration.json", asdict(record))
        return record

    def chain(self) -> Chain | None:
        """The lattice's closed form (regular packing only)."""
        if self.scene.packing.kind != "lattice":
            return None
        return Chain(self.scene.packing.lattice[2], self.radius, self.k_ball, self.k_wall,
                     self.scene.load.seating_stress_pa * self.diameter**2,
                     self.mass * self.scene.load.gravity_m_s2, self.scene.contact.wall_water)

    def assign_layers(self, walls_m) -> None:
        """Layer 1 next to the drained top boundary; equal thickness; by centre height."""
        n = self.scene.dissipation.layers
        z = self.engine.atoms("x")[:, 2]
        depth = (walls_m[5] - z) / (walls_m[5] - walls_m[4])
        self.engine.atoms("i_layer")[:] = np.clip((depth * n).astype(int) + 1, 1, n)
        self.engine.fragment("layers")

    def undrained(self, seated: Seated, calibration: Calibration) -> Undrained:
        """Activate water at the seated state, load 1D, find the uniform K_w that makes the
        water carry B of the increment (Eq 21 as a fixed-point step, to tolerance)."""
        t0 = time.perf_counter()
        s = self.scene
        self.restore("seated")
        seated_stress = np.asarray(seated.stress_pa)
        self.engine.phase = "undrained"
        self.engine.command("activate_water")
        self.water_active = True
        self.assign_layers(self.walls()["position_m"])
        b = calibration.b_target
        steps, iterations = 0, 0
        if s.contact.wall_water == "series":
            steps += self._series_reachable(b, seated_stress)
        k_w = self.k_ball * b / (1.0 - b)  # exact for uniform linear contacts
        for iterations in range(1, s.undrained.max_iterations + 1):
            self.set_water_stiffness(np.full(s.dissipation.layers, k_w))
            n_steps, w = self._load(f"undrained K_w iteration {iterations}", "z")
            steps += n_steps
            n = self.porosity(w["position_m"])
            increment = self.stress_in_measure(w["stress_pa"] - seated_stress)
            u = self.sample_pore_pressure(n)
            ratio = u / increment
            if not 0.0 < ratio < 1.0:
                raise EngineError(f"[undrained] the water carries {ratio:.4g} of the increment with K_w = "
                                  f"{k_w:.4g} N/m: not a share in (0, 1), the equilibrium is not physical")
            if abs(ratio - b) / b <= s.undrained.tolerance:
                break
            k_w *= (b / (1.0 - b)) / (ratio / (1.0 - ratio))
        else:
            raise EngineError(f"[undrained] u/increment = {ratio:.6f} did not reach B = {b:.6f} "
                              f"within {s.undrained.max_iterations} K_w iterations")
        height = w["position_m"][5] - w["position_m"][4]
        c_v = terzaghi.consolidation_coefficient(s.fluid.permeability_m_s, calibration.m_v_m2_n,
                                                 s.fluid.water_unit_weight_n_m3)
        record = Undrained(k_w, b * s.load.stress_increment_pa, u, increment, height,
                           list(w["position_m"]), list(self.layer_pore_pressure(n)), n,
                           iterations, steps, time.perf_counter() - t0, c_v)
        self.checkpoint("undrained", asdict(record))
        return record

    def _series_reachable(self, b: float, seated_stress) -> int:
        """With Eq 18's series form at the walls the water's share is capped however stiff
        the water (METHOD.md s.1): measure the cap with very stiff water, stop if B is above."""
        self.set_water_stiffness(np.full(self.scene.dissipation.layers, 1e4 * (self.k_ball + self.k_wall)))
        steps, w = self._load("undrained: reachable B with series wall water", "z")
        share = self.sample_pore_pressure(self.porosity(w["position_m"])) / self.stress_in_measure(
            w["stress_pa"] - seated_stress)
        if b >= share:
            raise EngineError(
                f"[undrained] target B = {b:.5f} is above {share:.5f}, the most the water can carry "
                "with contact.wall_water = \"series\" (Eq 18 caps the wall contacts at K_wall): use "
                "\"rigid\" (METHOD.md section 1) or set load.b_value below the cap")
        return steps

    def layer_bounds(self, undrained: Undrained) -> list[tuple[float, float]]:
        """(z_bottom, z_top) of each layer, layer 1 on top, at the end of undrained loading."""
        n = self.scene.dissipation.layers
        lo, hi = undrained.walls_m[4], undrained.walls_m[5]
        h = (hi - lo) / n
        return [(hi - (l + 1) * h, hi - l * h) for l in range(n)]

    def targets(self, time_factor: float) -> np.ndarray:
        """alpha per layer: Eq 40 averaged exactly over the layer's depth (single drainage)."""
        n = self.scene.dissipation.layers
        return np.array([terzaghi.layer_average_ratio(l / n, (l + 1) / n, time_factor) for l in range(n)])

    def dissipate_stage(self, index: int, time_s: float, undrained: Undrained, calibration: Calibration,
                        previous: Stage | None, on_iteration=None) -> Stage:
        t0 = time.perf_counter()
        s, d = self.scene, self.scene.dissipation
        tv = float(terzaghi.time_factor(time_s, undrained.c_v_m2_s, undrained.height_m))
        alpha = self.targets(tv)
        u0 = np.asarray(undrained.layer_u_pa)
        steps = [0]
        label = f"stage {index} (t = {time_s:g} s)"

        start = f"stage_{index - 1:03d}" if index > 1 else "undrained"
        trials = [0]

        def evaluate(beta):
            # Every trial from the stage's start: the accepted state then has a monotone
            # history (the skeleton is frictional, so trial-and-error K_w cycles ratchet it).
            if trials[0] and s.dissipation.trial_start == "stage":
                self.restore(start)
            trials[0] += 1
            self.set_water_stiffness(stiffness_from_beta(beta, undrained.k_w_undrained_n_m, self.k_ball))
            steps[0] += self.equilibrate(label)
            self._last_porosity = self.porosity(self.walls()["position_m"])
            return self.layer_pore_pressure(self._last_porosity) / u0

        if previous is None or d.solver == "bisection":
            beta0, jac = alpha.copy(), None  # Eq 35 with beta = alpha: the first guess
        else:
            prev = LayerSolution(np.array([l.beta for l in previous.layers]),
                                 np.array([l.u_ratio for l in previous.layers]), [], 0,
                                 np.asarray(previous.jacobian))
            beta0, jac = warm_start(prev, alpha, d.absolute_floor), prev.jacobian
        if d.solver == "broyden":
            sol = solve_broyden(evaluate, alpha, beta0, jac, d.tolerance, d.absolute_floor,
                                d.max_iterations, d.stall_iterations, on_iteration)
        else:
            sol = solve_bisection(evaluate, alpha, beta0, d.tolerance, d.absolute_floor, d.max_iterations,
                                  d.stall_iterations, on_iteration)
        w = self.walls()
        settlement = undrained.height_m - (w["position_m"][5] - w["position_m"][4])
        s_final = calibration.m_v_m2_n * undrained.u_initial_pa * undrained.height_m  # Eq 42
        u_terz = float(terzaghi.degree_of_consolidation(tv))
        k_w = stiffness_from_beta(sol.beta, undrained.k_w_undrained_n_m, self.k_ball)
        u_pa = sol.u_ratio * u0
        layers = [Layer(index, time_s, l + 1, zb, zt, float(alpha[l]), float(sol.u_ratio[l]), float(u_pa[l]),
                        float(sol.beta[l]), float(k_w[l]), sol.stop[l])
                  for l, (zb, zt) in enumerate(self.layer_bounds(undrained))]
        stage = Stage(index, time_s, tv, settlement, s_final * u_terz, settlement / s_final, u_terz,
                      sol.iterations, steps[0], time.perf_counter() - t0, w["unbalanced_ratio"],
                      w["servo_error"], self.dt, layers, sol.jacobian.tolist())
        if s.output.dump:
            self.dump(index)
        self.checkpoint(f"stage_{index:03d}", asdict(stage))
        return stage

    def dump(self, index: int) -> None:
        """Stage-end dump that OVITO opens as it is."""
        measure = self.scene.dissipation.pore_pressure_measure
        expression = ("c_water_stress[3]" if measure == "vertical"
                      else "(c_water_stress[1] + c_water_stress[2] + c_water_stress[3]) / 3.0")
        self.engine.fragment("dump", measure=measure, porosity=self._last_porosity,
                             stress_expression=expression)
        (self.out / "dumps").mkdir(parents=True, exist_ok=True)
        self.engine.command(f"write_dump all custom {self.out / 'dumps' / f'stage_{index:03d}.dump'} "
                            "id type x y z radius d_kw v_pore_pressure i_layer")
