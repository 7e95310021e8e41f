"""A protocol step's undrained loading (docs/method.md s.3 phase 4, s.8, s.10): the step's
faces set and its load applied with no water leaving, to verified equilibrium.

- the paper's springs (one step): the uniform K_w whose water carries B of the increment (Eq 21
  as a fixed-point step, to tolerance);
- the field: the layers' pressures solved so that each layer's pore-volume decrease is the
  water's own compression, D_L = n V_L C_w (p_L - p_L,start), the balance of s.8 with no flow.
  A step whose times come from its own c_v estimate (a schedule) then measures the DEM's
  response there (finite differences in the direction it consolidates) and the secant m_v of
  its first half, which set the estimate (s.10)."""
from __future__ import annotations

import time

import numpy as np

from postproc import finite_volume as fv
from postproc import geometry, terzaghi
from postproc import oedometer as oe

from . import balance
from .engine import EngineError
from .protocol import SEATED, Step
from .records import Calibration, Drained, Seated, Undrained
from .trial import DemTrial

FD_PRESSURE = 0.05  # finite-difference step of the field, as a fraction of the step's increment
HALF_STEP = 0.5  # the c_v estimate's trial: every layer's pressure lowered by this fraction of the increment
FIELD_SUCTION, FIELD_SEATING_KEPT = 0.25, 0.5  # the field's trials: see field_bounds
MIN_CONTACTS = 2  # a grain with fewer contacts at activation is a rattler: left out of the bands


def field_bounds(d_sigma: float, sigma_before: float) -> tuple[float, float]:
    """Where the field's trial pressures may go in a step from sigma_before by d_sigma. Loading:
    from a quarter of the increment of suction up to the increment plus half the stress before
    (above, the skeleton would keep less than half its effective stress: p near the total stress
    lifts the top wall and floats the grains; consolidation never asks for either end).
    Unloading (d_sigma < 0, the water in suction): from a quarter of the decrease past d_sigma up
    to a quarter of it of pressure, at most half the step's final stress."""
    if d_sigma > 0:
        return -FIELD_SUCTION * d_sigma, d_sigma + FIELD_SEATING_KEPT * sigma_before
    return (d_sigma - FIELD_SUCTION * abs(d_sigma),
            min(FIELD_SUCTION * abs(d_sigma), FIELD_SEATING_KEPT * (sigma_before + d_sigma)))


def flow_column(scene, step: Step, thickness_m, area_m2: float) -> fv.Column:
    """The step's 1D Darcy column over the layers (docs/method.md s.8)."""
    return fv.Column(np.asarray(thickness_m, float), np.asarray(scene.permeability_layers(), float), area_m2,
                     scene.fluid.water_unit_weight_n_m3, step.drainage)


def undrained_update(k_w: float, share: float, b: float) -> float:
    """Eq 21 as a fixed-point step: the water's share u/increment of a uniform K_w system is
    K_w / (K_w + K_s) for uniform linear contacts, so scale K_w by the odds B/(1-B) over the
    measured share's odds; exact in one step for such contacts."""
    return k_w * ((b / (1.0 - b)) / (share / (1.0 - share)))


def exclude_rattlers(system, walls_m) -> int:
    """Leave the rattlers (fewer than MIN_CONTACTS contacts at activation) out of the field's
    interface bands: pushed by a share of a jump, a loose grain moves by microns and with it its
    layer's boundary, swamping the layers' volume changes. Returns how many."""
    x, r = system.positions_radii()
    loose = np.nonzero(geometry.contact_counts(x, r, walls_m) < MIN_CONTACTS)[0] + 1  # ordered by atom ID
    system.exclude_from_bands(loose)
    return len(loose)


def springs_undrained(system, step: Step, seated: Seated, calibration: Calibration) -> Undrained:
    """Activate water at the seated state, load the step, find the uniform K_w that makes the
    water carry B of the increment (Eq 21 as a fixed-point step, to tolerance)."""
    t0 = time.perf_counter()
    s = system.scene
    system.restore(SEATED)
    seated_stress = np.asarray(seated.stress_pa)
    system.phase = "undrained"
    system.activate_water(system.walls()["position_m"])
    b = calibration.b_target
    system.set_faces(step.faces)
    trial = DemTrial(system, "undrained K_w", "k_w", "sample")

    def share_of(k_w: float) -> tuple[float, float, object]:
        m = trial(np.full(s.dissipation.layers, k_w))
        increment = system.stress_in_measure(m.walls["stress_pa"] - seated_stress)
        return m.u_pa / increment, increment, m

    if s.contact.wall_water == "series":  # Eq 18 at the walls caps the share (docs/method.md s.1)
        k = system.stiffness
        cap, _, _ = share_of(1e4 * (k.ball_n_m + k.wall_n_m))
        if b >= cap:
            raise EngineError(
                f"[undrained] target B = {b:.5f} is above {cap:.5f}, the most the water can carry "
                "with contact.wall_water = \"series\" (Eq 18 caps the wall contacts at K_wall): use "
                "\"rigid\" (docs/method.md) or set load.b_value below the cap")
    k_w = system.stiffness.ball_n_m * b / (1.0 - b)  # exact for uniform linear contacts
    for iterations in range(1, s.undrained.max_iterations + 1):
        share, increment, m = share_of(k_w)
        if not 0.0 < share < 1.0:
            raise EngineError(f"[undrained] the water carries {share:.4g} of the increment with K_w = "
                              f"{k_w:.4g} N/m: not a share in (0, 1), the equilibrium is not physical")
        if abs(share - b) / b <= s.undrained.tolerance:
            break
        k_w = undrained_update(k_w, share, b)
    else:
        raise EngineError(f"[undrained] u/increment = {share:.6f} did not reach B = {b:.6f} "
                          f"within {s.undrained.max_iterations} K_w iterations")
    w, n = m.walls, m.porosity
    height = geometry.height(w["position_m"])
    u_initial = b * step.increment_pa
    record = Undrained(step=step.index, k_w_undrained_n_m=k_w, u_initial_pa=u_initial, u_measured_pa=m.u_pa,
                       increment_pa=increment, height_m=height, walls_m=list(w["position_m"]),
                       layer_u_pa=list(system.layer_pore_pressure(n)), porosity=n, iterations=iterations,
                       dem_steps=trial.steps, wall_s=time.perf_counter() - t0,
                       c_v_m2_s=s.consolidation_coefficient(calibration.m_v_m2_n),
                       s_final_m=terzaghi.final_settlement(calibration.m_v_m2_n, u_initial, height),
                       layer_volume_m3=list(system.layer_volumes(w["position_m"])), sigma_from_pa=step.sigma_from_pa,
                       sigma_to_pa=step.sigma_to_pa, times_s=list(step.times_s), balance_porosity=calibration.porosity,
                       balance_m_v_m2_n=calibration.m_v_m2_n)
    system.checkpoint(step.undrained)
    return record


def field_undrained(system, step: Step, start: str, seated: Seated, calibration: Calibration,
                    before: Drained | None, m_v_before: float | None) -> Undrained:
    """The field's undrained loading of step k from checkpoint `start`: the seated state for the
    first step (where the water is activated and the rattlers left out of the bands), the
    previous step's drained end (record `before`, its secant m_v `m_v_before`) otherwise."""
    t0 = time.perf_counter()
    s = system.scene
    system.restore(start)
    system.phase = f"step {step.index} undrained"
    rattlers = 0
    if before is None:
        walls_start, stress_start = seated.walls_m, seated.stress_pa
        activation_walls = system.walls()["position_m"]
        system.activate_water(activation_walls)
        rattlers = exclude_rattlers(system, activation_walls)
        v0 = geometry.base_area(walls_start) * geometry.layer_thicknesses(walls_start, s.dissipation.layers)
        porosity, m_v_layers = calibration.porosity, np.asarray(calibration.m_v_layers_m2_n)
    else:
        walls_start, stress_start = before.walls_m, before.stress_pa
        v0 = np.asarray(before.layer_volume_m3)
        porosity, m_v_layers = before.porosity, np.full(s.dissipation.layers, m_v_before)
    area = geometry.base_area(walls_start)
    m_v_start = m_v_before if m_v_before else calibration.m_v_m2_n
    sol, trial = field_undrained_balance(system, step, v0, area, porosity, m_v_layers * v0, m_v_start)
    w = system.walls()
    height = geometry.height(w["position_m"])
    volumes = system.layer_volumes(w["position_m"])
    n_undrained = system.porosity(w["position_m"])
    u_mean = float(np.sum(sol.u_pa * v0) / v0.sum())  # the realised u_i
    increment = system.stress_in_measure(w["stress_pa"] - np.asarray(stress_start))
    record = Undrained(step=step.index, k_w_undrained_n_m=0.0, u_initial_pa=u_mean, u_measured_pa=u_mean,
                       increment_pa=increment, height_m=height, walls_m=list(w["position_m"]), layer_u_pa=list(sol.u_pa),
                       porosity=n_undrained, iterations=sol.trials, dem_steps=trial.steps, wall_s=0.0,
                       c_v_m2_s=s.consolidation_coefficient(calibration.m_v_m2_n),
                       s_final_m=terzaghi.final_settlement(calibration.m_v_m2_n, u_mean, height),
                       layer_volume_m3=list(volumes),
                       model={**sol.model.to_dict(), "carried_m3": sol.residual_m3.tolist(), "stop": sol.stop},
                       sigma_from_pa=step.sigma_from_pa, sigma_to_pa=step.sigma_to_pa,
                       times_s=list(step.times_s or []), balance_porosity=calibration.porosity,
                       balance_m_v_m2_n=calibration.m_v_m2_n, rattlers=rattlers)
    system.checkpoint(step.undrained)
    if step.times_s is None:
        estimate(system, step, record, area)
    record.wall_s = time.perf_counter() - t0
    return record


def field_undrained_balance(system, step: Step, v0, area_m2: float, porosity: float, storage_m3_pa,
                            m_v_m2_n: float) -> tuple[balance.Solution, DemTrial]:
    """The field's undrained balance from the state the system holds (its layers' volumes v0,
    their pressures zero, its area between the lateral walls area_m2): the step's faces set, and
    the layers' pressures p solved so that each layer's pore-volume decrease is the water's own
    compression, D_L = n V_L C_w p_L (docs/method.md s.8 with no flow). storage_m3_pa: the
    skeleton's expected m_v,L V_L (the model's start; at p = d_sigma the skeleton keeps its
    stresses, so D = 0 there). The system holds the solved state."""
    s = system.scene
    v0 = np.asarray(v0, float)
    d_sigma = step.increment_pa
    system.set_faces(step.faces)
    water = porosity * v0 * s.fluid.water_compressibility_m2_n
    column = flow_column(s, step, v0 / area_m2, area_m2)
    balance_step = balance.Step(0.0, s.dissipation.theta, column.transmissibility(), water, np.zeros_like(v0))
    model = balance.Model(np.full_like(v0, d_sigma), np.full_like(v0, d_sigma), -np.diag(storage_m3_pa),
                          np.eye(len(v0)), True)
    trial = DemTrial(system, f"step {step.index} undrained field", "pressure", "balance", reference_volumes_m3=v0)
    scale = m_v_m2_n * v0 * abs(d_sigma)
    sol = balance.solve(trial, balance_step, model, scale, s.dissipation.balance_tolerance, s.undrained.max_iterations,
                        field_bounds(d_sigma, step.sigma_from_pa))
    return sol, trial


def set_step_estimate(scene, step: Step, record: Undrained, m_v_m2_n: float, c_v_m2_s: float,
                      drainage_path_m: float) -> None:
    """A schedule step's estimate into its undrained record: its times (T_v of load.step_first_time_factor
    to Terzaghi's U of load.step_final_degree), c_v, s_f, and the water balance's m_v and porosity."""
    ld = scene.load
    record.times_s = oe.step_times(c_v_m2_s, drainage_path_m, step.stages, ld.step_first_time_factor,
                                   ld.step_final_degree).tolist()
    record.c_v_m2_s = c_v_m2_s
    record.s_final_m = terzaghi.final_settlement(m_v_m2_n, record.u_initial_pa, record.height_m)
    record.m_v_estimate_m2_n = m_v_m2_n
    record.balance_porosity, record.balance_m_v_m2_n = record.porosity, m_v_m2_n


def estimate(system, step: Step, record: Undrained, area_m2: float) -> None:
    """A schedule step's response at its undrained state (finite differences in the direction it
    consolidates; stage 1 starts its balance from it) and its c_v estimate from the secant m_v of
    its first half (every layer's pressure lowered by HALF_STEP of the increment): nearer the
    step's own secant than the tangent where the skeleton is stiffer at first (an unloading
    frictional skeleton: twice the secant's stiffness). Sets the record's estimate, times, s_f
    and the water balance's porosity and scale."""
    s = system.scene
    d_sigma = step.increment_pa
    volumes, u_pa = np.asarray(record.layer_volume_m3), np.asarray(record.layer_u_pa)
    system.restore(step.undrained)
    trial = DemTrial(system, f"step {step.index} response", "pressure", "balance", start=step.undrained,
                     restore_each=s.dissipation.trial_start == "stage", reference_volumes_m3=volumes)
    response = balance.measure_response(trial, u_pa, u_pa, FD_PRESSURE * d_sigma, True)
    m_v_tangent = float(-response.jd.sum() / volumes.sum())
    half = trial(u_pa - HALF_STEP * d_sigma).volume_decrease_m3
    m_v_est = float(half.sum() / (volumes.sum() * HALF_STEP * d_sigma))
    if not (m_v_est > 0 and m_v_tangent > 0):
        raise EngineError(f"[step {step.index} undrained] the skeleton's measured response has no compressibility "
                          f"(m_v {m_v_tangent:.4g} m2/N tangent, {m_v_est:.4g} m2/N over half the step): not a "
                          "skeleton in equilibrium")
    k_v = oe.vertical_permeability(volumes / area_m2, s.permeability_layers())
    c_v = terzaghi.consolidation_coefficient(k_v, m_v_est, s.fluid.water_unit_weight_n_m3)
    set_step_estimate(s, step, record, m_v_est, c_v, terzaghi.drainage_path(record.height_m, step.drainage))
    record.m_v_tangent_m2_n = m_v_tangent
    record.response, record.response_steps = response.to_dict(), trial.steps
    record.dem_steps += trial.steps
