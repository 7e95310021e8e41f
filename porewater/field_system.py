"""The grid field in the system (a part of porewater.system.OedometerSystem): fix water/field
defined with the styles, its nodal pressures set, its nodes' volume changes and face loads read
once per equilibrium (docs/plugin.md: fix water/field; docs/method.md s.12)."""
from __future__ import annotations

from functools import cached_property

import numpy as np

from .engine import CRITERION, _vector_layout
from .field import FieldModel

FIELD = _vector_layout("field_vector.h")  # fix field (water/field)


class FieldSystem:
    @property
    def grid_field(self) -> bool:
        """The pore pressure on a grid (fluid.grid_cells), not in layers."""
        return self.scene.fluid.grid

    @cached_property
    def field_model(self) -> FieldModel:
        return FieldModel.of(self.scene)

    def define_field(self) -> None:
        """fix water/field, between gravity and the walls (the walls take its face loads)."""
        m = self.field_model
        self.engine.fragment("field", cells=" ".join(map(str, m.grid_cells)), degree=m.degree,
                             average="yes" if m.average else "no", loads=m.loads, weights=m.weights,
                             insets=m.fix_options(), skin=repr(float(self.scene.dem.field_skin_radii)))
        self.engine.command(f"fix_modify field ramp {self.scene.dem.field_ramp_steps}")

    def field_criterion(self, consecutive_checks: int) -> None:
        """The equilibrium variable with the field's ramp finished (fix halt reads it)."""
        self.engine.command("variable equilibrium delete",
                            f'variable equilibrium equal "f_criterion[{CRITERION["CHECKS"]}] >= {consecutive_checks} '
                            f'&& f_field[{FIELD["RAMPING"]}] == 0"')

    @property
    def n_nodes(self) -> int:
        return int(np.prod(np.array(self.field_model.grid_cells) + self.field_model.degree))

    def set_nodal_pressures(self, p_pa) -> None:
        """The field's nodal pressures (Pa, postproc.grid's node order)."""
        p = np.asarray(p_pa, float)
        if p.shape != (self.n_nodes,) or not np.all(np.isfinite(p)):
            raise ValueError(f"nodal pressures: {self.n_nodes} finite values expected, got shape {p.shape}")
        self.engine.command("fix_modify field pressure " + " ".join(f"{float(v)!r}" for v in p))

    def reset_volume_changes(self) -> None:
        self.engine.command("fix_modify field volumes reset")

    def _field_entry(self, index: int) -> float:
        return self.engine.lmp.numpy.extract_fix("field", 0, 1, index - 1)

    def volume_changes(self) -> np.ndarray:
        """Each node's pore-volume increase since the last reset or restore (m3), reduced in LAMMPS."""
        base = FIELD["SIZE"]
        return np.array([self._field_entry(base + 1 + i) for i in range(self.n_nodes)])

    def field_renewals(self) -> float:
        """The grains' operator renewals since the field was defined or its volumes reset (each
        run's setup renews every grain)."""
        return self._field_entry(FIELD["RENEWALS"])

    def field_state(self) -> dict:
        """The grid box (m), the face loads (N), the field's work since the reset (J), its net force
        on the grains (N) and the grains it acts on."""
        block = lambda name, n: np.array([self._field_entry(FIELD[name] + k) for k in range(n)])  # noqa: E731
        return {"box_m": block("BOX", 6), "face_load_n": block("FACE_LOAD", 6), "work_j": self._field_entry(FIELD["WORK"]),
                "net_force_n": block("NET_FORCE", 3), "grains": int(self._field_entry(FIELD["GRAINS"]))}
