"""The sample before the protocol (docs/method.md s.3): seat it (the reference state of everything
that follows) and calibrate its dry skeleton (m_v by Eq 39, C_s by Eq 22, B by Eq 23; for the
grid's field, E and nu with the protocol's faces and a 1D grid's storage). Each phase ends in
verified equilibrium and a checkpoint; the arithmetic is in plain functions."""
from __future__ import annotations

import time

import numpy as np

from postproc import geometry

from . import packing
from .contacts import chain_model
from .grid_calibration import (GRID_STORAGE_CELLS, grid_dry_storage, one_d_faces, plane_strain_compliances,
                               plane_strain_moduli, plate_test)
from .protocol import SEATED, Face
from .records import Calibration, Seated


def isotropic_faces(sigma_pa: float) -> tuple[Face, ...]:
    """Every wall servoed to sigma_pa but the base (zlo), which stays fixed: with gravity it
    carries the weight on top of the stress, so servoing both z walls would let the sample sink."""
    servo = Face(mode="servo", stress_pa=sigma_pa)
    return (servo, servo, servo, servo, Face(), servo)


def b_parameter(porosity: float, water_compressibility: float, skeleton_compressibility: float) -> float:
    """Eq 23: B = 1 / (1 + n0 C_w / C_s)."""
    return 1.0 / (1.0 + porosity * water_compressibility / skeleton_compressibility)


def seat(system) -> tuple[Seated, float]:
    """Pack (or take the cached packing), then servo the walls to the seating stress, dry, to
    equilibrium: the reference state. Returns the record and the wall time spent building a
    packing in this call."""
    t_pack = time.perf_counter()
    packed, built = packing.obtain(system)
    packing_s = time.perf_counter() - t_pack if built else 0.0
    t0 = time.perf_counter()
    system.set_faces(isotropic_faces(system.scene.load.seating_stress_pa))
    steps = system.equilibrate("seat")
    w = system.walls()
    seated = Seated(walls_m=list(w["position_m"]), stress_pa=list(w["stress_pa"]), porosity=system.porosity(w["position_m"]),
                    dem_steps=steps, wall_s=time.perf_counter() - t0, pack_s=packed.pack_s,
                    compaction_friction=packed.compaction_friction, packing_trials=packed.packing_trials)
    system.checkpoint(SEATED)
    return seated, packing_s


def needs_grid_storage(scene) -> bool:
    """A 1D grid's darcy mode: its reference takes each node layer's storage measured on the dry
    sample (porewater.grid_calibration; the layers' reference takes diag(m_v,L V_L), docs/method.md s.8)."""
    if not (scene.fluid.grid and scene.dissipation.mode == "darcy" and scene.load.schedule_pa is None):
        return False
    cells = scene.fluid.grid_cells
    return (sum(n > 1 for n in cells) <= 1 and max(cells) <= GRID_STORAGE_CELLS and not scene.load.held_faces
            and not scene.fluid.drain_xy_m)


def calibrate(system, seated: Seated) -> Calibration:
    """Drained, dry: m_v by Eq 39 (lateral walls fixed), C_s isotropic (Eq 22), B (Eq 23)."""
    t0 = time.perf_counter()
    s = system.scene
    grains = system.grain_volume()
    v0 = geometry.box_volume(seated.walls_m)
    e0 = geometry.void_ratio(v0, grains)  # incompressible grains (docs/method.md)
    sig0 = np.asarray(seated.stress_pa)
    loaded = s.load.seating_stress_pa + s.load.stress_increment_pa

    system.restore(SEATED)
    if not system.grid_field:
        system.record_reference()  # the layer boundaries measure each layer's strain from here
    axis = geometry.face_axis(s.load.face)  # the loaded face's (z by default)
    steps_1d, w1 = system.load("calibrate 1D", one_d_faces(s, loaded))
    e1 = geometry.void_ratio(geometry.box_volume(w1["position_m"]), grains)
    d_sigma_v = 0.5 * ((w1["stress_pa"][2 * axis] - sig0[2 * axis]) + (w1["stress_pa"][2 * axis + 1] - sig0[2 * axis + 1]))
    m_v = (e0 - e1) / ((1.0 + e0) * d_sigma_v)  # Eq 39
    if system.grid_field:  # no layers: the grid's storage below
        m_v_layers = np.array([])
    else:  # each layer's own Eq 39 (lateral walls fixed: the volume strain is the thickness strain)
        h0 = geometry.layer_thicknesses(seated.walls_m, s.dissipation.layers)
        m_v_layers = (h0 + np.diff(system.layer_boundaries())) / h0 / d_sigma_v
    moduli, plate, steps_elastic = (float("nan"), float("nan")), None, 0
    if s.load.held_faces:
        plate = plate_test(system, seated, loaded)
        moduli, steps_elastic = plane_strain_moduli(*plate[:3]), plate[3]

    system.restore(SEATED)
    steps_iso, wi = system.load("calibrate isotropic", isotropic_faces(loaded))
    dv = v0 - geometry.box_volume(wi["position_m"])
    c_s = (dv / v0) / np.mean(wi["stress_pa"] - sig0)  # Eq 22

    steps_storage, grid_storage = 0, []
    if system.grid_field:
        from .grid_stages import field_start

        field_start(system)  # the seated state without the rattlers: the field's start
        if needs_grid_storage(s):
            grid_storage, steps_storage = grid_dry_storage(system, seated, s.load.stress_increment_pa)
    compliances, reciprocity, steps_compliance = [], float("nan"), 0
    if system.grid_field and plate is not None:  # Mandel's skeleton as measured (about its p0: half the increment)
        compliances, reciprocity, steps_compliance = plane_strain_compliances(system, seated, plate,
                                                                              0.5 * s.load.stress_increment_pa)

    n0 = seated.porosity
    cw = s.fluid.water_compressibility_m2_n
    b_eq23, b_1d = b_parameter(n0, cw, c_s), b_parameter(n0, cw, m_v)
    # the field's B is an outcome of C_w and the skeleton: its 1D value is the expectation
    target = b_1d if s.water.model == "pressure" else {"eq23": b_eq23, "1d": b_1d}.get(s.load.b_value, s.load.b_value)
    chain = chain_model(s)
    return Calibration(m_v_m2_n=m_v, m_v_closed_form_m2_n=chain.drained_m_v() if chain else None, c_s_m2_n=c_s,
                       porosity=n0, b_value=b_eq23, b_value_1d=b_1d, b_target=float(target),
                       dem_steps=steps_1d + steps_iso + steps_storage + steps_elastic + steps_compliance,
                       wall_s=time.perf_counter() - t0,
                       m_v_layers_m2_n=m_v_layers.tolist(), youngs_modulus_pa=moduli[0],
                       poisson_ratio=moduli[1], grid_storage_m3_pa=grid_storage,
                       plane_strain_compliances_1_pa=compliances, compliance_reciprocity_error=reciprocity)



