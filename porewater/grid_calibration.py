"""The calibration's additions for the grid's field and its protocols (docs/method.md s.12), from
the seated state: the 1D faces along the loaded axis, the dry skeleton's E and nu with the
protocol's own faces (plane strain, held faces: Mandel), and a 1D grid's dry storage over the
solver's unknowns (the same-discretisation reference's). Each ends in verified equilibrium."""
from __future__ import annotations

import numpy as np

from postproc.geometry import WALLS, face_axis

from .protocol import SEATED, Face, oedometer_faces
from .records import Seated

GRID_STORAGE_CELLS = 20  # the 1D grids whose dry storage per node layer the reference takes


def one_d_faces(scene, sigma_pa: float) -> tuple[Face, ...]:
    """The 1D calibration's faces: the loaded face servoed to sigma_pa, every other fixed (the held
    faces too: m_v is the constrained compressibility, Eq 39)."""
    return tuple(Face(mode="servo", stress_pa=sigma_pa) if w == scene.load.face else Face()
                 for w in WALLS)


def plane_strain_moduli(strain_load: float, strain_held: float, d_sigma_pa: float) -> tuple[float, float]:
    """E and nu of an isotropic linear skeleton from a plane-strain test (the third axis fixed) with
    the held axis at constant stress: eps_load = (1 - nu^2) d_sigma / E, eps_held = -nu (1 + nu)
    d_sigma / E, so nu = r / (1 + r) with r = -eps_held / eps_load (compression positive)."""
    r = -strain_held / strain_load
    nu = r / (1 + r)
    return (1 - nu**2) * d_sigma_pa / strain_load, nu


def _strain(w0, w1, axis: int) -> float:
    """Compression positive: the shortening of the walls' box along axis over its seated length."""
    return ((w0[2 * axis + 1] - w0[2 * axis]) - (w1[2 * axis + 1] - w1[2 * axis])) / (w0[2 * axis + 1] - w0[2 * axis])


def plate_test(system, seated: Seated, loaded_pa: float) -> tuple[float, float, float, int]:
    """The dry skeleton with the protocol's faces from the seated state: the loaded face to
    loaded_pa, the held faces at the seating stress, the rest fixed (Mandel's plane strain,
    docs/method.md s.12). (The loaded axis's strain, the held axis's, the loaded face's stress
    increment as measured, DEM steps.)"""
    s = system.scene
    axis, held = face_axis(s.load.face), face_axis(s.load.held_faces[0])
    system.restore(SEATED)
    steps, w = system.load("calibrate elastic (the protocol's faces)", oedometer_faces(s, loaded_pa))
    w0, w1 = np.asarray(seated.walls_m), np.asarray(w["position_m"])
    d_sigma = 0.5 * (w["stress_pa"][2 * axis] + w["stress_pa"][2 * axis + 1]
                     - seated.stress_pa[2 * axis] - seated.stress_pa[2 * axis + 1])
    return _strain(w0, w1, axis), _strain(w0, w1, held), d_sigma, steps


def plane_strain_compliances(system, seated: Seated, plate, pressure_pa: float) -> tuple[list[float], float, int]:
    """The drained skeleton's [a11, a13, a33] (1/Pa, compression positive, 1 the held axis, 3 the
    loaded one; postproc/mandel_orthotropic.py) with the protocol's faces: from the plate test
    (plate_test's result: a33 = eps_3 / d_sigma, a13 = eps_1 / d_sigma) and a uniform pore pressure P
    at the seating stress on the field's seated state (s'_11 = s'_33 = -P: a11 = -eps_1 / P - a13).
    Also the elastic skeleton's reciprocity, -eps_3 / P against a13 + a33 (its relative error)."""
    from .grid_stages import FIELD_START

    s = system.scene
    axis, held = face_axis(s.load.face), face_axis(s.load.held_faces[0])
    w0 = np.asarray(seated.walls_m)
    strain_load, strain_held, d_sigma, _ = plate
    a33, a13 = strain_load / d_sigma, strain_held / d_sigma
    system.restore(FIELD_START)
    system.set_faces(oedometer_faces(s, s.load.seating_stress_pa))
    system.set_nodal_pressures(np.full(system.field_model.grid(w0).n_nodes, pressure_pa))
    steps = system.equilibrate("calibrate compliances: a uniform pore pressure")
    w_b = np.asarray(system.walls()["position_m"])
    a11 = -_strain(w0, w_b, held) / pressure_pa - a13
    reciprocity = (-_strain(w0, w_b, axis) / pressure_pa) / (a13 + a33) - 1.0
    return [float(a11), float(a13), float(a33)], float(reciprocity), steps


def grid_dry_storage(system, seated: Seated, d_sigma_pa: float) -> tuple[list[list[float]], int]:
    """A 1D grid's storage measured on the dry sample over the solver's unknowns (a node layer across
    the tied axes, porewater.field.FieldModel.tie), S = D M D with D = diag(m_v,j)^(1/2) (m3/Pa):
    each unknown's own m_v from one 1D loading, the loaded face to the seating stress plus d_sigma
    with every nodal pressure taken from d_sigma to 0 (the skeleton loaded as consolidation loads
    it, from the state where the field carries d_sigma), m_v,j = -dV_j / (d_sigma V_j); M the
    unknowns' mass matrix. Loading one layer at a time instead is not superposable on a frictional
    skeleton (measured on predictive_1000: the columns' sum 0.78 of the whole loading's)."""
    from .grid_stages import FIELD_START

    s = system.scene
    model = system.field_model
    walls = np.asarray(seated.walls_m)
    grid = model.grid(walls)
    tie = model.tie(grid).tocsc()
    system.restore(FIELD_START)
    system.set_faces(one_d_faces(s, s.load.seating_stress_pa + d_sigma_pa))
    system.set_nodal_pressures(np.full(grid.n_nodes, d_sigma_pa))
    steps = system.equilibrate("calibrate grid storage: the skeleton under the field")
    system.reset_volume_changes()
    system.set_nodal_pressures(np.zeros(grid.n_nodes))
    steps += system.equilibrate("calibrate grid storage: the field drained")
    mass = (tie.T @ model.mass(grid, walls) @ tie).toarray()
    m_v = -(tie.T @ system.volume_changes()) / (d_sigma_pa * mass.sum(axis=1))
    d = np.sqrt(np.clip(m_v, 0.0, None))
    return (d[:, None] * mass * d[None, :]).tolist(), steps
