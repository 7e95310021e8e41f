"""The LAMMPS system of one scene and all its engine-side state: the styles, checkpoints
with their own metadata, the water stiffness, the time step, the masses, the faces and the
measures. It is the only code that speaks to LAMMPS (through porewater.engine): the packings,
the phases and diagnose drive it; nothing else sets its state."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np

from postproc import geometry
from postproc.files import write_json

from . import contacts
from .building import Building
from .engine import WALLS, Engine, EngineError
from .field_system import FieldSystem
from .measures import Measures
from .scene import Scene


class OedometerSystem(Building, Measures, FieldSystem):
    """One scene's LAMMPS system. Checkpoints go to state_dir (rank 0 writes)."""

    def __init__(self, scene: Scene, state_dir: Path, log_file: Path | None = None):
        self.scene = scene
        self.state_dir = Path(state_dir)
        self.engine = Engine(log_file=log_file)
        self.is_root = self.engine.rank == 0
        p = scene.packing
        self.stiffness = contacts.of_scene(scene)
        self.radii_m = p.radii()
        self.radius_m = p.mean_radius_m  # the length scale of skins and speeds
        self.diameter_m = 2 * float(self.radii_m.max())  # the largest sphere's, for box margins
        # the lightest sphere sets the time step (Hooke: the same stiffness on every contact)
        self.particle_mass_kg = geometry.grain_mass(float(self.radii_m.min()), p.density_kg_m3)
        self.water_active = False
        self.k_w_max = 0.0
        self.dt = None
        self.unbanded_ids: list[int] = []  # grains left out of the interface bands (exclude_from_bands)
        self._written: dict[str, dict] = {}  # metadata of the checkpoints this process wrote
        if self.rolling and self.engine.nprocs > 1:
            raise EngineError(
                f"contact.rolling_friction > 0 runs on one MPI process (this run has {self.engine.nprocs}): the "
                "LAMMPS wheel (22Jul2025) reverses a contact's rolling spring when the contact changes owner, which "
                "a processor boundary makes it do (docs/method.md s.11)")

    @property
    def rolling(self) -> bool:
        """Rolling resistance (pair granular): newton off and no atom sorting, so no contact ever
        changes owner and the wheel's sign-flipping transfer of the rolling history never runs."""
        return getattr(self.stiffness, "rolling_friction", 0.0) > 0

    @property
    def newton(self) -> str:
        return "off" if self.rolling else "on"

    def close(self) -> None:
        self.engine.close()

    def barrier(self) -> None:
        self.engine.barrier()

    @property
    def phase(self) -> str:
        return self.engine.phase

    @phase.setter
    def phase(self, label: str) -> None:
        self.engine.phase = label

    # --- the styles ---------------------------------------------------------------------
    def set_damping(self, coefficient: float) -> None:
        """Cundall local damping (fix damping/cundall) at this coefficient."""
        self.engine.command(f"fix damping all damping/cundall {coefficient} {coefficient}")

    def set_gravity(self, g_m_s2: float) -> None:
        """The weight's acceleration (a scene with gravity only: its fix exists): 0 turns it off."""
        self.engine.command(f"fix_modify gravity g {g_m_s2}")

    @property
    def contact_network(self) -> bool:
        """Whether the dumps carry the contact network: compute contact/local reads the water
        pairs, which Hertz contacts (gran/hertz/history alone) do not use."""
        return self.stiffness.law == "hooke"

    @property
    def springs(self) -> bool:
        """The pore water as contact springs (the paper); else as the layers' pressure field."""
        return self.scene.water.model == "springs"

    def set_contacts(self, friction: float, fragment: str = "contacts_fused") -> None:
        """The solid contact (GRANULAR's gran/hooke/history law) and the water element: by
        default in one pass over the contacts (the field leaves K_w at zero), their contact
        history kept when the style is given again (a new friction); "contacts" is the overlay of
        gran/hooke/history and pair water, whose history restarts when the style is given again."""
        k = self.stiffness
        skin_m = self.scene.dem.neighbor_skin_fraction * self.radius_m
        if k.law == "hertz" and k.rolling_friction > 0:  # pair granular; a reduced (compaction) friction
            c = self.scene.contact                      # reduces mu_roll in proportion
            self.engine.fragment("contacts_granular", youngs_modulus_pa=c.youngs_modulus_pa,
                                 poisson_ratio=c.poisson_ratio, friction=friction, skin_m=skin_m,
                                 rolling_stiffness_n_m=k.rolling_stiffness_n_m,
                                 rolling_friction=c.rolling_friction * (friction / c.friction if c.friction else 1.0))
            return
        if k.law == "hertz":  # no fused or overlay variant: the solid law alone (the field only)
            kn, kt = k.pair_coefficients
            self.engine.fragment("contacts_hertz", kn_contact=kn, kt_contact=kt, friction=friction, skin_m=skin_m)
            return
        self.engine.fragment(fragment, water_state="active" if self.water_active else "", kn_contact=k.ball_ball_n_m,
                             kt_contact=k.tangential_n_m, friction=friction,
                             skin_m=self.scene.dem.neighbor_skin_fraction * self.radius_m)

    def define_styles(self, walls, friction: float | None = None) -> None:
        """Everything after atoms and box: the same on a fresh build and on a restore."""
        e, s = self.engine, self.scene
        e.fragment("water_properties")
        self.set_contacts(s.contact.friction if friction is None else friction)
        if s.load.gravity_m_s2 > 0:  # a scene without gravity gets no gravity fix
            # with the pore water's density the skeleton carries its buoyant weight (the field is the excess)
            density = s.packing.density_kg_m3 - (s.fluid.density_kg_m3 or 0.0)
            e.fragment("gravity", gravity_m_s2=s.load.gravity_m_s2, density_kg_m3=density)
        if s.shear is not None:  # a triaxial test: the cell (sealed for B, and for an undrained shear)
            e.fragment("cell", compressibility_1_pa=s.fluid.cell_compressibility_1_pa())
        else:
            if self.grid_field:
                self.define_field()  # the grid's field (docs/method.md s.12)
            else:
                e.fragment("pressure", layers=s.dissipation.layers)  # the layers' boundaries (and field)
            self._apply_band_exclusion()
        e.fragment("walls", **dict(zip(WALLS, walls)), kn_contact=self.stiffness.ball_wall_n_m,
                   wall_water=self.stiffness.wall_water_option(), gain=s.dem.servo_gain,
                   vmax=1e-3 * self.radius_m / self.timestep(0.0), check_every=s.dem.check_every)
        e.fragment("integrate", damping=s.dem.local_damping)
        self._criterion_fragment()
        e.fragment("equilibrium", check_every=s.dem.check_every)
        if s.output.dump and self.contact_network:
            e.command("compute contacts all contact/local")  # the contact network of the dumps
        if self.springs:
            e.fragment("measures")
            if self.water_active:
                e.fragment("layers")
        if s.shear is not None:
            e.fragment("coordination")
        self.set_timestep()

    def set_equilibrium_criterion(self, unbalanced_ratio: float | None = None,
                                  servo_tolerance: float | None = None) -> None:
        """The packing's own criterion (one check, wall contact force), or with no arguments
        the scene's (dem.unbalanced_ratio, servo_tolerance, consecutive_checks, unbalanced_reference)."""
        self.engine.command("variable equilibrium delete")
        self._criterion_fragment(unbalanced_ratio, servo_tolerance)

    def _criterion_fragment(self, unbalanced_ratio: float | None = None, servo_tolerance: float | None = None) -> None:
        d = self.scene.dem
        checks, reference = 1, "contact"
        if unbalanced_ratio is None:
            unbalanced_ratio, servo_tolerance = d.unbalanced_ratio, d.servo_tolerance
            checks, reference = d.consecutive_checks, d.unbalanced_reference
        self.engine.fragment("equilibrium_criterion", unbalanced_ratio=unbalanced_ratio,
                             servo_tolerance=servo_tolerance, consecutive_checks=checks, reference=reference)
        if self.grid_field:  # no equilibrium while the field's pressure change is still ramping in
            self.field_criterion(checks)

    # --- checkpoints --------------------------------------------------------------------
    def checkpoint(self, name: str) -> None:
        """The LAMMPS state (NAME.restart) and the engine-side state that the restart does
        not hold (NAME.system.json), each written atomically by rank 0."""
        self.state_dir.mkdir(parents=True, exist_ok=True)
        tmp = self.state_dir / f"{name}.restart.tmp"
        self.engine.command(f"write_restart {tmp}")
        meta = {"water_active": self.water_active, "k_w_max": self.k_w_max, "unbanded_ids": self.unbanded_ids}
        self._written[name] = meta
        if self.is_root:
            tmp.replace(self.state_dir / f"{name}.restart")
            write_json(self.state_dir / f"{name}.system.json", meta)

    def export_checkpoint(self, name: str, directory: Path) -> None:
        """Copy checkpoint NAME (written by this process) to another directory (rank 0)."""
        if self.is_root:
            Path(directory).mkdir(parents=True, exist_ok=True)
            for suffix in (".restart", ".system.json"):
                shutil.copyfile(self.state_dir / f"{name}{suffix}", Path(directory) / f"{name}{suffix}")

    def import_checkpoint(self, name: str, directory: Path) -> None:
        """Take checkpoint NAME from another directory (a cache an earlier process wrote):
        rank 0 copies it into state_dir, every rank reads its metadata from there."""
        self._written[name] = json.loads((Path(directory) / f"{name}.system.json").read_text())
        if self.is_root:
            self.state_dir.mkdir(parents=True, exist_ok=True)
            for suffix in (".restart", ".system.json"):
                shutil.copyfile(Path(directory) / f"{name}{suffix}", self.state_dir / f"{name}{suffix}")

    def restore(self, name: str) -> None:
        """Back to checkpoint NAME. Its metadata come from memory when this process wrote it
        (rank 0 may not have renamed the file yet), else from the file an earlier process wrote."""
        meta = self._written.get(name)
        if meta is None:
            meta = json.loads((self.state_dir / f"{name}.system.json").read_text())
        self.water_active, self.k_w_max = meta["water_active"], meta["k_w_max"]
        self.unbanded_ids = list(meta.get("unbanded_ids", []))
        e = self.engine
        e.phase = f"restore {name}"
        e.command("clear", "units si", "atom_style sphere", f"newton {self.newton}",
                  f"read_restart {self.state_dir / (name + '.restart')}", "comm_modify vel yes")
        if self.rolling:
            e.command("atom_modify sort 0 0.0")
        self.define_styles(self.initial_walls())  # wall positions come back from the restart
        e.command("adopt_contact_history")  # else the tangential forces restart from zero

    # --- time step, water stiffness, masses --------------------------------------------
    def timestep(self, k_w_max: float, safety: float | None = None) -> float:
        """dt = safety * min sqrt(m_eff / k_total), water included (docs/method.md)."""
        dt = self.stiffness.critical_timestep(self.particle_mass_kg, k_w_max)
        return (self.scene.dem.timestep_safety if safety is None else safety) * dt

    def set_timestep(self) -> None:
        """Follows the stiffest contact whenever K_w changes (density scaling keeps it dry)."""
        k_w = 0.0 if self.scene.dem.density_scaling else self.k_w_max
        fixed = self.scene.dem.timestep_s
        if fixed is None:
            self.dt = self.timestep(k_w)
        else:
            limit = self.timestep(k_w, safety=1.0)
            if fixed > limit:
                raise EngineError(f"[{self.engine.phase}] dem.timestep_s = {fixed:.4g} s is above the stable "
                                  f"limit {limit:.4g} s of the stiffest contact (K_w max {self.k_w_max:.4g} N/m)")
            self.dt = fixed
        self.engine.command(f"timestep {self.dt:.10g}")

    def activate_water(self, walls_m) -> None:
        """Water from now on: x0 recorded at this state (the water's reference and the layer
        boundaries' bands), layers assigned."""
        self.engine.command("activate_water")
        self.water_active = True
        self.assign_layers(walls_m)

    def exclude_from_bands(self, atom_ids) -> None:
        """Leave these grains out of the interface bands of fix water/pressure (its group
        `banded`): they then neither carry a share of a pressure jump nor move a layer boundary.
        Kept in the checkpoints' metadata and applied again after every restore."""
        self.unbanded_ids = sorted(int(i) for i in atom_ids)
        self._apply_band_exclusion()

    def _apply_band_exclusion(self) -> None:
        if not self.unbanded_ids:
            return
        e = self.engine
        e.command("group banded clear", "group unbanded empty", "group unbanded clear")
        for start in range(0, len(self.unbanded_ids), 200):  # one command line of ids at a time
            e.command("group unbanded id " + " ".join(map(str, self.unbanded_ids[start:start + 200])))
        e.command("group banded subtract all unbanded")

    def record_reference(self) -> None:
        """x0 and the walls' reference at this state, without water: the layer boundaries
        then measure each layer's strain from here (the dry calibration)."""
        self.engine.command("activate_water")

    def set_layer_pressures(self, p_pa) -> None:
        """The field's pore pressure per layer, layer 1 on top (water.model = "pressure")."""
        self.engine.command("fix_modify pressure pressure " + " ".join(f"{float(v)!r}" for v in p_pa))

    def assign_layers(self, walls_m) -> None:
        """Layer 1 next to the drained top boundary; equal thickness; by centre height."""
        z = self.engine.atoms("x")[:, 2]
        depth = (walls_m[5] - z) / (walls_m[5] - walls_m[4])
        self.engine.atoms("i_layer")[:] = geometry.layer_of_depth(depth, self.scene.dissipation.layers)
        if self.springs:
            self.engine.fragment("layers")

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
        self.engine.atoms("rmass")[:] = self.particle_mass_kg * (1.0 + 2.0 * kw / self.stiffness.ball_n_m)

    # --- faces and runs -----------------------------------------------------------------
    def walls_command(self, *lines: str) -> None:
        """fix_modify of the walls: servo WALL STRESS, fixed WALL, vmax V (docs/plugin.md)."""
        self.engine.command(*(f"fix_modify walls {line}" for line in lines))

    def set_faces(self, faces) -> None:
        """What each wall does (porewater.protocol.Face, in WALLS order): fixed, servoed, at a
        rate, cyclic, or servoed with the box's volume held."""
        self.walls_command("fixed all", *(f.command(w) for w, f in zip(WALLS, faces) if f.mode != "fixed"))

    def run_steps(self, label: str, steps: int, first: bool) -> None:
        """A run of `steps` steps that no equilibrium ends (a test's shear: the walls move on),
        with no set-up but the first's; a blow-up stops it, naming the label."""
        e = self.engine
        e.phase = label
        if first:
            e.command("variable equilibrium delete", "variable equilibrium equal 0")
        e.run_steps(label, steps, first)

    def seal_cell(self) -> None:
        """The triaxial cell sealed at this state: its water's volume is the pore volume now."""
        self.engine.command("fix_modify cell seal")

    def equilibrate(self, label: str, max_steps: int | None = None) -> int:
        self.engine.phase = label
        return self.engine.run_to_equilibrium(label, max_steps or self.scene.dem.max_steps)

    def load(self, label: str, faces) -> tuple[int, dict]:
        """The faces set (set_faces), then equilibrium; the DEM steps and the walls' state."""
        self.set_faces(faces)
        return self.equilibrate(label), self.walls()
