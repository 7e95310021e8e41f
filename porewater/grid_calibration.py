"""The calibration's additions for the grid's field and its protocols (docs/method.md s.11), from
the seated state: the 1D faces along the loaded axis, the dry skeleton's E and nu with the
protocol's own faces (plane strain, held faces: Mandel), and a 1D grid's dry storage over the
solver's unknowns (the same-discretisation reference's). Each ends in verified equilibrium."""
from __future__ import annotations

import numpy as np

from .protocol import SEATED, Face, oedometer_faces
from .records import Seated

GRID_STORAGE_STATE = "calibrated_grid_storage"  # the dry loaded state the storage's columns start from
GRID_STORAGE_CELLS = 20  # a 1D grid's storage costs an equilibrium per node layer: up to this many


def one_d_faces(scene, sigma_pa: float) -> tuple[Face, ...]:
    """The 1D calibration's faces: the loaded face servoed to sigma_pa, every other fixed (the held
    faces too: m_v is the constrained compressibility, Eq 39)."""
    return tuple(Face(mode="servo", stress_pa=sigma_pa) if w == scene.load.face else Face()
                 for w in ("xlo", "xhi", "ylo", "yhi", "zlo", "zhi"))


def plane_strain_moduli(strain_load: float, strain_held: float, d_sigma_pa: float) -> tuple[float, float]:
    """E and nu of an isotropic linear skeleton from a plane-strain test (the third axis fixed) with
    the held axis at constant stress: eps_load = (1 - nu^2) d_sigma / E, eps_held = -nu (1 + nu)
    d_sigma / E, so nu = r / (1 + r) with r = -eps_held / eps_load (compression positive)."""
    r = -strain_held / strain_load
    nu = r / (1 + r)
    return (1 - nu**2) * d_sigma_pa / strain_load, nu


def elastic_moduli(system, seated: Seated, loaded_pa: float) -> tuple[tuple[float, float], int]:
    """The dry skeleton's E and nu with the protocol's boundaries: the loaded face to loaded_pa, the
    held faces at the seating stress, the rest fixed (Mandel's plane strain, docs/method.md s.11)."""
    s = system.scene
    axes = ("xlo", "xhi", "ylo", "yhi", "zlo", "zhi")
    axis, held = axes.index(s.load.face) // 2, axes.index(s.load.held_faces[0]) // 2
    system.restore(SEATED)
    steps, w = system.load("calibrate elastic (the protocol's faces)", oedometer_faces(s, loaded_pa))
    w0, w1 = np.asarray(seated.walls_m), np.asarray(w["position_m"])
    strain = lambda a: ((w0[2 * a + 1] - w0[2 * a]) - (w1[2 * a + 1] - w1[2 * a])) / (w0[2 * a + 1] - w0[2 * a])  # noqa: E731
    d_sigma = 0.5 * (w["stress_pa"][2 * axis] + w["stress_pa"][2 * axis + 1]
                     - seated.stress_pa[2 * axis] - seated.stress_pa[2 * axis + 1])
    return plane_strain_moduli(strain(axis), strain(held), d_sigma), steps


def grid_dry_storage(system, seated: Seated, d_sigma_pa: float) -> tuple[list[list[float]], int]:
    """A 1D grid's storage on the dry sample, S_jk = -dV_j / dp_k (m3/Pa) over the solver's unknowns
    (a node layer across the tied axes, porewater.field.FieldModel.tie): the loaded face to the
    seating stress plus d_sigma with every nodal pressure at d_sigma (the skeleton keeps its seated
    effective stress), then each unknown's nodes in turn taken to 0 from that state (its skeleton
    loaded as consolidation loads it): column k is the unknowns' volume change over d_sigma."""
    from .grid_stages import FIELD_START

    s = system.scene
    model = system.field_model
    grid = model.grid(seated.walls_m)
    tie = model.tie(grid).tocsc()
    system.restore(FIELD_START)
    system.set_faces(one_d_faces(s, s.load.seating_stress_pa + d_sigma_pa))
    system.set_nodal_pressures(np.full(grid.n_nodes, d_sigma_pa))
    steps = system.equilibrate("calibrate grid storage: the skeleton under the field")
    system.checkpoint(GRID_STORAGE_STATE)
    storage = np.empty((tie.shape[1], tie.shape[1]))
    for k in range(tie.shape[1]):
        system.restore(GRID_STORAGE_STATE)
        p = np.full(grid.n_nodes, d_sigma_pa)
        p[tie[:, k].toarray().ravel() > 0] = 0.0
        system.set_nodal_pressures(p)
        steps += system.equilibrate(f"calibrate grid storage: unknown {k} loaded")
        storage[:, k] = -(tie.T @ system.volume_changes()) / d_sigma_pa
    return storage.tolist(), steps

