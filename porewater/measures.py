"""The system's measures (a part of porewater.system.OedometerSystem): the walls, the grains, the
porosity (Eqs 45-52), the layers' boundaries and volumes, the springs' pore pressure (Eq 36) in
the scene's measure, the forces at rest, and the dumps OVITO opens. Read once per equilibrium,
reduced inside LAMMPS."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from postproc import geometry
from postproc import porosity as porosity_mod
from postproc.files import set_dump_frame

from .engine import EngineError, render


class Measures:
    def contact_forces(self, water_only: bool = False) -> np.ndarray:
        """Each particle's net contact force (N, ordered by atom ID) from a zero-step run with no
        fix that adds a force to a particle touching no wall (the damping and gravity removed):
        all contacts, or the water elements alone (pair water). Leaves the system so: restore
        before running on."""
        e = self.engine
        if not water_only:
            e.command("unfix damping")
            if self.scene.load.gravity_m_s2 > 0:
                e.command("unfix gravity")
        else:
            e.command("pair_style water active", "pair_coeff * *")
        e.command("run 0")
        return e.gather("f", 3)

    def layer_boundaries(self) -> np.ndarray:
        """The N + 1 layer boundaries (m), top wall first: each interface moves with the mean
        displacement of the grains within one radius of it at activation (docs/method.md s.7)."""
        n = self.scene.dissipation.layers
        return np.array([self.engine.lmp.numpy.extract_fix("pressure", 0, 1, i) for i in range(n + 1)])

    def layer_volumes(self, walls_m) -> np.ndarray:
        """Each layer's volume (m3) between its boundaries and the lateral walls."""
        return -np.diff(self.layer_boundaries()) * geometry.base_area(walls_m)

    def walls(self) -> dict:
        return self.engine.walls()

    def positions_radii(self) -> tuple[np.ndarray, np.ndarray]:
        """Every sphere's centre (N x 3, m) and radius (m), ordered by atom ID (collective)."""
        return self.engine.gather("x", 3), self.engine.gather("radius", 1)

    def porosity(self, walls_m) -> float:
        """Exact porosity between the walls (Eqs 45-52)."""
        return porosity_mod.porosity(*self.positions_radii(), walls_m)

    def grain_volume(self) -> float:
        """The spheres' volume (m3): incompressible grains."""
        return geometry.grain_volume(self.radii_m)

    def _in_measure(self, sums: np.ndarray, measure: str | None = None) -> np.ndarray:
        """Eq 36 sums in a measure (the scene's by default): zz (vertical) or a third of the
        trace (mean)."""
        if (measure or self.scene.dissipation.pore_pressure_measure) == "vertical":
            return sums[..., 2]
        return sums[..., :3].sum(axis=-1) / 3.0

    def layer_pore_pressure(self, porosity: float, measure: str | None = None) -> np.ndarray:
        """Layer means of the springs' u_m = (1 - n) / V_m * sum (Eq 36, V_m each particle's own), Pa."""
        sums = self.engine.compute_array("layer_sums")
        counts = sums[:, 3]
        if np.any(counts == 0):
            raise EngineError(f"[{self.engine.phase}] a layer holds no particle: {counts}")
        return (1.0 - porosity) * self._in_measure(sums, measure) / counts

    def sample_pore_pressure(self, porosity: float) -> float:
        sums = np.array(self.engine.lmp.numpy.extract_compute("sample_sums", 0, 1), copy=True)
        return float((1.0 - porosity) * self._in_measure(sums) / self.scene.n_particles)

    def stress_in_measure(self, stress_pa) -> float:
        """Total stress from the walls in the scene's measure (axis means of wall pairs)."""
        axes = 0.5 * (np.asarray(stress_pa)[0::2] + np.asarray(stress_pa)[1::2])
        return float(axes[2] if self.scene.dissipation.pore_pressure_measure == "vertical" else axes.mean())

    def dump(self, path: Path, porosity: float, layer_pressure_pa=None, time_s: float | None = None) -> None:
        """A stage's dumps, as OVITO opens them: the particles (position, radius, velocity,
        force, K_w, pore pressure: u_m of Eq 36 for springs, the layer's p for the field, layer)
        and, beside them, the contact network (NAME.contacts.dump: the pair's atom IDs, the
        solid normal and the water force). Each frame's cell is the oedometer's walls and its
        time the consolidation time."""
        if self.springs:
            measure = self.scene.dissipation.pore_pressure_measure
            expression = ("c_water_stress[3]" if measure == "vertical"
                          else "(c_water_stress[1] + c_water_stress[2] + c_water_stress[3]) / 3.0")
            self.engine.fragment("dump", measure=measure, porosity=porosity, stress_expression=expression)
        elif self.grid_field:  # the grid's p at each grain (fix water/field's per-atom vector)
            self.engine.fragment("dump_field", expression="f_field")
        else:
            if np.ndim(layer_pressure_pa) == 0:  # one pressure everywhere (a sealed cell's), or none
                expression = repr(float(layer_pressure_pa or 0.0))
            else:
                expression = " + ".join(f"(i_layer == {l}) * {float(p)!r}" for l, p in enumerate(layer_pressure_pa, 1))
            self.engine.fragment("dump_field", expression=expression)
        path = Path(path)
        contacts = path.with_name(path.name.replace(".dump", ".contacts.dump"))
        path.parent.mkdir(parents=True, exist_ok=True)
        lines = render("dump_frames", particles=path, contacts=contacts)
        frames = (path, contacts) if self.contact_network else (path,)
        self.engine.command(*(lines if self.contact_network else [l for l in lines if " local " not in l]))
        if self.is_root:
            walls = self.walls()["position_m"]
            for frame in frames:
                set_dump_frame(frame, walls, time_s)
