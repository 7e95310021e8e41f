"""The phases of an oedometer run (docs/method.md, section 3), each a function from the
system and the records it needs to its own record, each ending in verified equilibrium:
seat -> calibrate -> undrained -> one dissipation stage per time. Each phase restores the
checkpoint it starts from, so it runs the same after a resume as in one go. The arithmetic
that needs no LAMMPS is in plain functions (undrained_update, b_parameter in postproc)."""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from postproc import porosity as porosity_mod
from postproc import terzaghi

from . import packing
from .engine import EngineError
from .records import Calibration, Layer, Seated, Stage, Undrained
from .solver import LayerSolution, solve_bisection, solve_broyden, stiffness_from_beta, warm_start
from .system import OedometerSystem, chain_model


def seat(system: OedometerSystem) -> tuple[Seated, float]:
    """Pack (or take the cached packing), then servo the walls to the seating stress, dry, to
    equilibrium: the reference state. The base (zlo) stays fixed: with gravity it carries the
    weight on top of the seating stress, so servoing both z walls would let the sample sink.
    Returns the record and the wall time spent building a packing in this call."""
    t_pack = time.perf_counter()
    packed, built = packing.obtain(system)
    packing_s = time.perf_counter() - t_pack if built else 0.0
    t0 = time.perf_counter()
    system.walls_command(f"servo all {system.scene.load.seating_stress_pa}", "fixed zlo")
    steps = system.equilibrate("seat")
    w = system.walls()
    seated = Seated(list(w["position_m"]), list(w["stress_pa"]), system.porosity(w["position_m"]), steps,
                    time.perf_counter() - t0, packed.pack_s, packed.compaction_friction, packed.packing_trials)
    system.checkpoint("seated")
    return seated, packing_s


def calibrate(system: OedometerSystem, seated: Seated) -> Calibration:
    """Drained, dry: m_v by Eq 39 (lateral walls fixed), C_s isotropic (Eq 22), B (Eq 23)."""
    t0 = time.perf_counter()
    s = system.scene
    grains = system.grain_volume()
    v0 = porosity_mod.box_volume(seated.walls_m)
    e0 = v0 / grains - 1.0  # void ratio with incompressible grains (docs/method.md)
    sig0 = np.asarray(seated.stress_pa)
    loaded = s.load.seating_stress_pa + s.load.stress_increment_pa

    system.restore("seated")
    steps_1d, w1 = system.load("calibrate 1D", "z", loaded)
    e1 = porosity_mod.box_volume(w1["position_m"]) / grains - 1.0
    d_sigma_v = 0.5 * ((w1["stress_pa"][4] - sig0[4]) + (w1["stress_pa"][5] - sig0[5]))
    m_v = (e0 - e1) / ((1.0 + e0) * d_sigma_v)  # Eq 39

    system.restore("seated")
    steps_iso, wi = system.load("calibrate isotropic", "xyz", loaded)
    dv = v0 - porosity_mod.box_volume(wi["position_m"])
    c_s = (dv / v0) / np.mean(wi["stress_pa"] - sig0)  # Eq 22

    n0 = seated.porosity
    cw = s.fluid.water_compressibility_m2_n
    b_eq23, b_1d = b_parameter(n0, cw, c_s), b_parameter(n0, cw, m_v)
    target = {"eq23": b_eq23, "1d": b_1d}.get(s.load.b_value, s.load.b_value)
    chain = chain_model(s)
    return Calibration(m_v, chain.drained_m_v() if chain else None, c_s, n0, b_eq23, b_1d,
                       float(target), steps_1d + steps_iso, time.perf_counter() - t0)


def b_parameter(porosity: float, water_compressibility: float, skeleton_compressibility: float) -> float:
    """Eq 23: B = 1 / (1 + n0 C_w / C_s)."""
    return 1.0 / (1.0 + porosity * water_compressibility / skeleton_compressibility)


def undrained_update(k_w: float, share: float, b: float) -> float:
    """Eq 21 as a fixed-point step: the water's share u/increment of a uniform K_w system is
    K_w / (K_w + K_s) for uniform linear contacts, so scale K_w by the odds B/(1-B) over the
    measured share's odds; exact in one step for such contacts."""
    return k_w * ((b / (1.0 - b)) / (share / (1.0 - share)))


def undrained(system: OedometerSystem, seated: Seated, calibration: Calibration) -> Undrained:
    """Activate water at the seated state, load 1D, find the uniform K_w that makes the
    water carry B of the increment (Eq 21 as a fixed-point step, to tolerance)."""
    t0 = time.perf_counter()
    s = system.scene
    system.restore("seated")
    seated_stress = np.asarray(seated.stress_pa)
    system.phase = "undrained"
    system.activate_water(system.walls()["position_m"])
    b = calibration.b_target
    loaded = s.load.seating_stress_pa + s.load.stress_increment_pa
    steps, iterations = 0, 0
    if s.contact.wall_water == "series":
        steps += _series_reachable(system, b, seated_stress, loaded)
    k_w = system.stiffness.ball_n_m * b / (1.0 - b)  # exact for uniform linear contacts
    for iterations in range(1, s.undrained.max_iterations + 1):
        system.set_water_stiffness(np.full(s.dissipation.layers, k_w))
        n_steps, w = system.load(f"undrained K_w iteration {iterations}", "z", loaded)
        steps += n_steps
        n = system.porosity(w["position_m"])
        increment = system.stress_in_measure(w["stress_pa"] - seated_stress)
        u = system.sample_pore_pressure(n)
        share = u / increment
        if not 0.0 < share < 1.0:
            raise EngineError(f"[undrained] the water carries {share:.4g} of the increment with K_w = "
                              f"{k_w:.4g} N/m: not a share in (0, 1), the equilibrium is not physical")
        if abs(share - b) / b <= s.undrained.tolerance:
            break
        k_w = undrained_update(k_w, share, b)
    else:
        raise EngineError(f"[undrained] u/increment = {share:.6f} did not reach B = {b:.6f} "
                          f"within {s.undrained.max_iterations} K_w iterations")
    height = w["position_m"][5] - w["position_m"][4]
    c_v = terzaghi.consolidation_coefficient(s.fluid.permeability_m_s, calibration.m_v_m2_n,
                                             s.fluid.water_unit_weight_n_m3)
    u_initial = b * s.load.stress_increment_pa
    record = Undrained(k_w, u_initial, u, increment, height, list(w["position_m"]),
                       list(system.layer_pore_pressure(n)), n, iterations, steps, time.perf_counter() - t0,
                       c_v, terzaghi.final_settlement(calibration.m_v_m2_n, u_initial, height))
    system.checkpoint("undrained")
    return record


def _series_reachable(system: OedometerSystem, b: float, seated_stress, loaded: float) -> int:
    """With Eq 18's series form at the walls the water's share is capped however stiff
    the water (docs/method.md): measure the cap with very stiff water, stop if B is above."""
    k = system.stiffness
    system.set_water_stiffness(np.full(system.scene.dissipation.layers, 1e4 * (k.ball_n_m + k.wall_n_m)))
    steps, w = system.load("undrained: reachable B with series wall water", "z", loaded)
    share = system.sample_pore_pressure(system.porosity(w["position_m"])) / system.stress_in_measure(
        w["stress_pa"] - seated_stress)
    if b >= share:
        raise EngineError(
            f"[undrained] target B = {b:.5f} is above {share:.5f}, the most the water can carry "
            "with contact.wall_water = \"series\" (Eq 18 caps the wall contacts at K_wall): use "
            "\"rigid\" (docs/method.md) or set load.b_value below the cap")
    return steps


def layer_bounds(walls_m, layers: int) -> list[tuple[float, float]]:
    """(z_bottom, z_top) of each layer, layer 1 on top, between the given walls."""
    lo, hi = walls_m[4], walls_m[5]
    h = (hi - lo) / layers
    return [(hi - (l + 1) * h, hi - l * h) for l in range(layers)]


def layer_targets(layers: int, time_factor: float) -> np.ndarray:
    """alpha per layer: Eq 40 averaged exactly over the layer's depth (single drainage)."""
    return np.array([terzaghi.layer_average_ratio(l / layers, (l + 1) / layers, time_factor)
                     for l in range(layers)])


def stage_start(index: int) -> str:
    """The checkpoint stage `index` starts from."""
    return f"stage_{index - 1:03d}" if index > 1 else "undrained"


def dissipate_stage(system: OedometerSystem, index: int, time_s: float, undrained_record: Undrained,
                    previous: Stage | None, dump_path: Path | None = None, on_iteration=None) -> Stage:
    """One stage of the paper's dissipation: the layers' K_w solved (Eq 35) so that each
    layer's u/u0 meets its Terzaghi target (Eqs 37-40), the total stress held by the servo."""
    t0 = time.perf_counter()
    s, d = system.scene, system.scene.dissipation
    und = undrained_record
    tv = float(terzaghi.time_factor(time_s, und.c_v_m2_s, und.height_m))
    alpha = layer_targets(d.layers, tv)
    u0 = np.asarray(und.layer_u_pa)
    label = f"stage {index} (t = {time_s:g} s)"
    start = stage_start(index)
    system.restore(start)
    steps, trials, last_porosity = [0], [0], [None]

    def evaluate(beta):
        # Every trial from the stage's start: the accepted state then has a monotone
        # history (the skeleton is frictional, so trial-and-error K_w cycles ratchet it).
        if trials[0] and d.trial_start == "stage":
            system.restore(start)
        trials[0] += 1
        system.set_water_stiffness(stiffness_from_beta(beta, und.k_w_undrained_n_m, system.stiffness.ball_n_m))
        steps[0] += system.equilibrate(label)
        last_porosity[0] = system.porosity(system.walls()["position_m"])
        return system.layer_pore_pressure(last_porosity[0]) / u0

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
    w = system.walls()
    settlement = und.height_m - (w["position_m"][5] - w["position_m"][4])
    u_terz = float(terzaghi.degree_of_consolidation(tv))
    k_w = stiffness_from_beta(sol.beta, und.k_w_undrained_n_m, system.stiffness.ball_n_m)
    u_pa = sol.u_ratio * u0
    layers = [Layer(index, time_s, l + 1, zb, zt, float(alpha[l]), float(sol.u_ratio[l]), float(u_pa[l]),
                    float(sol.beta[l]), float(k_w[l]), sol.stop[l])
              for l, (zb, zt) in enumerate(layer_bounds(und.walls_m, d.layers))]
    stage = Stage(index, time_s, tv, settlement, und.s_final_m * u_terz, settlement / und.s_final_m, u_terz,
                  sol.iterations, steps[0], time.perf_counter() - t0, w["unbalanced_ratio"],
                  w["servo_error"], system.dt, layers, sol.jacobian.tolist())
    if dump_path is not None:
        system.dump(dump_path, last_porosity[0])
    system.checkpoint(f"stage_{index:03d}")
    return stage
