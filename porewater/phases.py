"""The phases of an oedometer run (docs/method.md, section 3), each a function from the
system and the records it needs to its own record, each ending in verified equilibrium:
seat -> calibrate -> undrained -> one dissipation stage per time. Each phase restores the
checkpoint it starts from, so it runs the same after a resume as in one go. The arithmetic
that needs no LAMMPS is in plain functions (undrained_update, b_parameter in postproc)."""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from postproc import finite_volume as fv
from postproc import porosity as porosity_mod
from postproc import terzaghi
from postproc.chain import row_layers

from . import balance, packing
from .engine import EngineError
from .records import Calibration, Layer, Seated, Stage, Undrained
from .contacts import ContactStiffness
from .solver import LayerSolution, layer_stops, solve_bisection, solve_broyden, stiffness_from_beta, warm_start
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
    system.record_reference()  # the layer boundaries measure each layer's strain from here
    steps_1d, w1 = system.load("calibrate 1D", "z", loaded)
    e1 = porosity_mod.box_volume(w1["position_m"]) / grains - 1.0
    d_sigma_v = 0.5 * ((w1["stress_pa"][4] - sig0[4]) + (w1["stress_pa"][5] - sig0[5]))
    m_v = (e0 - e1) / ((1.0 + e0) * d_sigma_v)  # Eq 39
    # each layer's own Eq 39 (lateral walls fixed: the volume strain is the thickness strain)
    h0 = np.array([top - bottom for bottom, top in layer_bounds(seated.walls_m, s.dissipation.layers)])
    m_v_layers = (h0 + np.diff(system.layer_boundaries())) / h0 / d_sigma_v

    system.restore("seated")
    steps_iso, wi = system.load("calibrate isotropic", "xyz", loaded)
    dv = v0 - porosity_mod.box_volume(wi["position_m"])
    c_s = (dv / v0) / np.mean(wi["stress_pa"] - sig0)  # Eq 22

    n0 = seated.porosity
    cw = s.fluid.water_compressibility_m2_n
    b_eq23, b_1d = b_parameter(n0, cw, c_s), b_parameter(n0, cw, m_v)
    # the field's B is an outcome of C_w and the skeleton: its 1D value is the expectation
    target = b_1d if s.water.model == "pressure" else {"eq23": b_eq23, "1d": b_1d}.get(s.load.b_value, s.load.b_value)
    chain = chain_model(s)
    return Calibration(m_v, chain.drained_m_v() if chain else None, c_s, n0, b_eq23, b_1d,
                       float(target), steps_1d + steps_iso, time.perf_counter() - t0, m_v_layers.tolist())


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
    c_v = consolidation_coefficient(s, calibration.m_v_m2_n)
    u_initial = b * s.load.stress_increment_pa
    record = Undrained(k_w, u_initial, u, increment, height, list(w["position_m"]),
                       list(system.layer_pore_pressure(n)), n, iterations, steps, time.perf_counter() - t0,
                       c_v, terzaghi.final_settlement(calibration.m_v_m2_n, u_initial, height),
                       list(system.layer_volumes(w["position_m"])))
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


def layer_targets(scene, time_factor: float) -> np.ndarray:
    """alpha per layer: Eq 40 averaged exactly over each layer's depth, for the scene's drained
    face(s) (docs/method.md s.3)."""
    return terzaghi.layer_targets(terzaghi.equal_layer_bounds(scene.dissipation.layers), time_factor,
                                  scene.fluid.drainage)


def time_factor(scene, time_s: float, undrained_record: Undrained) -> float:
    """T_v = c_v t / d^2 (Eq 41), d the drainage path; NaN where c_v is (a layered soil)."""
    d = terzaghi.drainage_path(undrained_record.height_m, scene.fluid.drainage)
    return float(terzaghi.time_factor(time_s, undrained_record.c_v_m2_s, d))


def consolidation_coefficient(scene, m_v_m2_n: float) -> float:
    """c_v = k / (m_v gamma_w) (Eq 41); NaN for a layered permeability (no single c_v)."""
    k = scene.permeability_layers()
    if len(set(k)) > 1:
        return float("nan")
    return terzaghi.consolidation_coefficient(k[0], m_v_m2_n, scene.fluid.water_unit_weight_n_m3)


def stage_start(index: int) -> str:
    """The checkpoint stage `index` starts from."""
    return f"stage_{index - 1:03d}" if index > 1 else "undrained"


# the layer solver on the closed form is cheap: run it to its own optimum, aimed ten times closer
# than the stage's tolerance so that the DEM's equilibrium lands well inside it
CHAIN_ITERATIONS, CHAIN_STALL, CHAIN_TIGHTER = 200, 8, 0.1


def _chain_predicted(chain, scene, und: Undrained, evaluate, alpha, beta0, jac, on_iteration) -> LayerSolution:
    """A lattice's stage: the layer solver run on the spring chain's closed form (instant),
    then one DEM equilibrium at its answer. When the DEM's layers agree with the chain's
    prediction within the stage's own tolerance (Eq 38 or the floor), that equilibrium is the
    stage; otherwise the DEM solver goes on from there with the chain's Jacobian. The targets
    the chain finds out of reach (best_attainable) are then known after one equilibrium, not
    after a dozen (the lattice's columns are independent chains, docs/method.md s.3)."""
    d = scene.dissipation
    nx, ny, nz = scene.packing.lattice
    w = und.walls_m
    force = und.increment_pa * (w[1] - w[0]) * (w[3] - w[2]) / (nx * ny)
    rows = row_layers(nz, d.layers)
    k_s = ContactStiffness.of_scene(scene).ball_n_m
    u0_chain = chain.layer_pore_pressure(np.full(nz, und.k_w_undrained_n_m), force, rows)

    def closed_form(beta):
        k_w = stiffness_from_beta(beta, und.k_w_undrained_n_m, k_s)[rows - 1]
        return chain.layer_pore_pressure(k_w, force, rows) / u0_chain

    predicted = solve_broyden(closed_form, alpha, beta0, jac, CHAIN_TIGHTER * d.tolerance,
                              CHAIN_TIGHTER * d.absolute_floor, CHAIN_ITERATIONS, CHAIN_STALL)
    u = evaluate(predicted.beta)
    if on_iteration:
        on_iteration(1, float(np.max(np.abs(u - alpha) / np.maximum(d.tolerance * alpha, d.absolute_floor))))
    if np.all(np.abs(u - predicted.u_ratio) <= np.maximum(d.tolerance * alpha, d.absolute_floor)):
        return LayerSolution(predicted.beta, u, layer_stops(u, alpha, d.tolerance, d.absolute_floor), 1,
                             predicted.jacobian, predicted.history)
    sol = solve_broyden(evaluate, alpha, predicted.beta, predicted.jacobian, d.tolerance, d.absolute_floor,
                        d.max_iterations - 1, d.stall_iterations, on_iteration)
    sol.iterations += 1
    return sol


def dissipate_stage(system: OedometerSystem, index: int, time_s: float, undrained_record: Undrained,
                    previous: Stage | None, dump_path: Path | None = None, on_iteration=None) -> Stage:
    """One stage of the paper's dissipation: the layers' K_w solved (Eq 35) so that each
    layer's u/u0 meets its Terzaghi target (Eqs 37-40), the total stress held by the servo."""
    t0 = time.perf_counter()
    s, d = system.scene, system.scene.dissipation
    und = undrained_record
    tv = time_factor(s, time_s, und)
    alpha = layer_targets(s, tv)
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
    chain = chain_model(s) if d.solver == "broyden" and d.lattice_predictor else None
    if chain is not None:
        sol = _chain_predicted(chain, s, und, evaluate, alpha, beta0, jac, on_iteration)
    elif d.solver == "broyden":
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
    u_vertical = system.layer_pore_pressure(last_porosity[0], "vertical")
    layers = [Layer(index, time_s, l + 1, zb, zt, float(alpha[l]), float(sol.u_ratio[l]), float(u_pa[l]),
                    float(sol.beta[l]), float(k_w[l]), sol.stop[l], thickness_m=zt - zb,
                    u_vertical_pa=float(u_vertical[l]))
              for l, (zb, zt) in enumerate(layer_bounds(und.walls_m, d.layers))]
    stage = Stage(index, time_s, tv, settlement, und.s_final_m * u_terz, settlement / und.s_final_m, u_terz,
                  sol.iterations, steps[0], time.perf_counter() - t0, w["unbalanced_ratio"],
                  w["servo_error"], system.dt, layers=layers, jacobian=sol.jacobian.tolist())
    if dump_path is not None:
        system.dump(dump_path, last_porosity[0], time_s=time_s)
    system.checkpoint(f"stage_{index:03d}")
    return stage


# --- beyond the paper: the pressure field and Darcy flow (docs/method.md s.7-8) -------------

FD_PRESSURE = 0.05  # finite-difference step of the field, as a fraction of the increment
FIELD_SUCTION, FIELD_SEATING_KEPT = 0.25, 0.5  # the field's trials: see field_bounds


def field_bounds(scene, d_sigma: float | None = None, sigma_before: float | None = None) -> tuple[float, float]:
    """Where the field's trial pressures may go: from a quarter of the increment of suction up to
    the increment plus half the seating stress. Above, the skeleton would keep less than half
    its seated effective stress (p near the total stress lifts the top wall and floats the
    grains); consolidation never asks for either end.

    A schedule's step (porewater.oedometer) from sigma_before by d_sigma: loading, the same with
    sigma_before for the seating stress; unloading (d_sigma < 0, the water in suction), from a
    quarter of the decrease past d_sigma up to a quarter of it of pressure, at most half the
    step's final stress (the skeleton keeps at least half of it)."""
    ld = scene.load
    if d_sigma is None:
        return -FIELD_SUCTION * ld.stress_increment_pa, ld.stress_increment_pa + FIELD_SEATING_KEPT * ld.seating_stress_pa
    if d_sigma > 0:
        return -FIELD_SUCTION * d_sigma, d_sigma + FIELD_SEATING_KEPT * sigma_before
    return (d_sigma - FIELD_SUCTION * abs(d_sigma),
            min(FIELD_SUCTION * abs(d_sigma), FIELD_SEATING_KEPT * (sigma_before + d_sigma)))


FD_BETA = 0.05  # of the springs' beta (Eq 35: u ~ beta u0, so the response is near linear in beta)


def flow_column(scene, thickness_m, area_m2: float) -> fv.Column:
    return fv.Column(np.asarray(thickness_m, float), np.asarray(scene.permeability_layers(), float), area_m2,
                     scene.fluid.water_unit_weight_n_m3, scene.fluid.drainage)


def _area(walls_m) -> float:
    return (walls_m[1] - walls_m[0]) * (walls_m[3] - walls_m[2])


MIN_CONTACTS = 2  # a grain with fewer contacts at activation is a rattler: left out of the bands


def exclude_rattlers(system: OedometerSystem, walls_m) -> int:
    """Leave the rattlers (fewer than MIN_CONTACTS contacts at activation) out of the field's
    interface bands: pushed by a share of a jump, a loose grain moves by microns and with it its
    layer's boundary, swamping the layers' volume changes. Returns how many."""
    from .oedometer import contact_counts

    x, r = system.engine.gather("x", 3), system.engine.gather("radius", 1)
    loose = np.nonzero(contact_counts(x, r, walls_m) < MIN_CONTACTS)[0] + 1  # gather orders by atom ID
    system.exclude_from_bands(loose)
    return len(loose)


def undrained_field(system: OedometerSystem, seated: Seated, calibration: Calibration) -> Undrained:
    """The field's undrained loading: the top wall to seating + increment (lateral walls
    fixed), and the layers' pressures solved so that each layer's pore-volume decrease is the
    water's own compression, D_L = n V_L C_w p_L (the balance of docs/method.md s.8 with no flow)."""
    t0 = time.perf_counter()
    s = system.scene
    system.restore("seated")
    system.phase = "undrained"
    walls0 = system.walls()["position_m"]
    system.activate_water(walls0)
    exclude_rattlers(system, walls0)
    d_sigma = s.load.stress_increment_pa
    v0 = _area(seated.walls_m) * np.array([top - bottom for bottom, top in layer_bounds(seated.walls_m, s.dissipation.layers)])
    storage = np.asarray(calibration.m_v_layers_m2_n) * v0
    sol, steps = field_undrained_balance(system, s.load.seating_stress_pa + d_sigma, d_sigma, v0, _area(seated.walls_m),
                                         calibration.porosity, storage, calibration.m_v_m2_n, "undrained field",
                                         field_bounds(s))
    # a residual left (stop = "stalled": the equilibria's own scatter) is carried into stage 1
    w = system.walls()
    height = w["position_m"][5] - w["position_m"][4]
    volumes = system.layer_volumes(w["position_m"])
    u_mean = float(np.sum(sol.u_pa * v0) / v0.sum())  # the realised u_i
    c_v = consolidation_coefficient(s, calibration.m_v_m2_n)
    record = Undrained(0.0, u_mean, u_mean, system.stress_in_measure(w["stress_pa"] - np.asarray(seated.stress_pa)),
                       height, list(w["position_m"]), list(sol.u_pa), system.porosity(w["position_m"]), sol.trials,
                       steps, time.perf_counter() - t0, c_v,
                       terzaghi.final_settlement(calibration.m_v_m2_n, u_mean, height), list(volumes),
                       {**sol.model.to_dict(), "carried_m3": sol.residual_m3.tolist(), "stop": sol.stop})
    system.checkpoint("undrained")
    return record


def field_undrained_balance(system: OedometerSystem, stress_pa: float, d_sigma: float, v0, area_m2: float,
                            porosity: float, storage_m3_pa, m_v_m2_n: float, label: str,
                            bounds: tuple[float, float]) -> tuple[balance.Solution, int]:
    """The field's undrained balance from the state the system holds (its layers' volumes v0,
    their pressures zero, its area between the lateral walls area_m2): the top wall servoed to
    stress_pa (lateral walls fixed), a change d_sigma of the vertical total stress, and the
    layers' pressures p solved so that each layer's pore-volume decrease is the water's own compression, D_L = n V_L C_w p_L
    (docs/method.md s.8 with no flow). storage_m3_pa: the skeleton's expected m_v,L V_L (the
    model's start; at p = d_sigma the skeleton keeps its stresses, so D = 0 there); bounds: the
    trial pressures' range (field_bounds). Returns the solution and the DEM steps; the system
    holds the solved state."""
    s = system.scene
    v0 = np.asarray(v0, float)
    system.walls_command("fixed all", f"servo zhi {stress_pa}")
    water = porosity * v0 * s.fluid.water_compressibility_m2_n
    column = flow_column(s, v0 / area_m2, area_m2)
    step = balance.Step(0.0, s.dissipation.theta, column.transmissibility(), water, np.zeros_like(v0))
    model = balance.Model(np.full_like(v0, d_sigma), np.full_like(v0, d_sigma), -np.diag(storage_m3_pa), np.eye(len(v0)),
                          True)
    steps, trials = [0], [0]

    def evaluate(p):
        system.set_layer_pressures(p)
        trials[0] += 1
        steps[0] += system.equilibrate(f"{label}, trial {trials[0]}")
        return v0 - system.layer_volumes(system.walls()["position_m"]), p.copy()

    scale = m_v_m2_n * v0 * abs(d_sigma)
    sol = balance.solve(evaluate, step, model, scale, s.dissipation.balance_tolerance, s.undrained.max_iterations,
                        bounds)
    return sol, steps[0]


def _terzaghi_comparison(scene, index: int, time_s: float, und: Undrained):
    """Terzaghi's T_v, U and layer averages where a uniform permeability allows one (NaN else)."""
    tv = time_factor(scene, time_s, und)
    if np.isnan(tv):
        return tv, float("nan"), np.full(scene.dissipation.layers, np.nan)
    return tv, float(terzaghi.degree_of_consolidation(tv)), layer_targets(scene, tv)


def field_stage(system: OedometerSystem, index: int, time_s: float, und: Undrained, previous: Stage | None,
                dump_path: Path | None = None) -> Stage:
    """terzaghi mode with the field: each layer's pressure set to its Terzaghi value
    alpha_L u0_L (Eq 40) and the skeleton brought to equilibrium once; only the skeleton is
    tested."""
    t0 = time.perf_counter()
    s = system.scene
    system.restore(stage_start(index))
    tv, u_terz, alpha = _terzaghi_comparison(s, index, time_s, und)
    u0 = np.asarray(und.layer_u_pa)
    p = alpha * u0
    system.set_layer_pressures(p)
    steps = system.equilibrate(f"stage {index} (t = {time_s:g} s)")
    w = system.walls()
    bounds = system.layer_boundaries()
    settlement = und.height_m - (w["position_m"][5] - w["position_m"][4])
    layers = [Layer(index, time_s, l + 1, float(bounds[l + 1]), float(bounds[l]), float(alpha[l]), float(alpha[l]),
                    float(p[l]), float("nan"), float("nan"), "prescribed", thickness_m=float(bounds[l] - bounds[l + 1]),
                    volume_m3=float((bounds[l] - bounds[l + 1]) * _area(w["position_m"])))
              for l in range(s.dissipation.layers)]
    stage = Stage(index, time_s, tv, settlement, und.s_final_m * u_terz, settlement / und.s_final_m, u_terz, 1,
                  steps, time.perf_counter() - t0, w["unbalanced_ratio"], w["servo_error"], system.dt,
                  "terzaghi", "pressure", layers=layers)
    if dump_path is not None:
        system.dump(dump_path, None, p, time_s)
    system.checkpoint(f"stage_{index:03d}")
    return stage


def darcy_stage(system: OedometerSystem, index: int, time_s: float, und: Undrained, calibration: Calibration,
                previous: Stage | None, dump_path: Path | None = None, *, prefix: str = "",
                response: balance.Model | None = None, porosity: float | None = None,
                m_v_m2_n: float | None = None, field_range: tuple[float, float] | None = None) -> Stage:
    """One theta-step of Darcy flow between the layers, solved with the DEM (docs/method.md
    s.8): the unknowns are the layers' pressures (field) or the beta of their K_w (springs, Eq 35),
    each trial a DEM equilibrium, until every layer's water balance closes.

    The single load and each step of a schedule (porewater.oedometer) alike: time_s counts from
    the undrained state `und`; prefix names the checkpoints (PREFIXundrained, PREFIXstage_NNN);
    response is the DEM's response at `und` when already measured (else measured here by finite
    differences); porosity (the water's storage n V C_w) and m_v_m2_n (the tolerance's scale)
    default to the calibration's, field_range (the trial pressures' bounds) to field_bounds(scene)."""
    t0 = time.perf_counter()
    s, d = system.scene, system.scene.dissipation
    porosity = calibration.porosity if porosity is None else porosity
    m_v_m2_n = calibration.m_v_m2_n if m_v_m2_n is None else m_v_m2_n
    start = prefix + stage_start(index)
    system.restore(start)
    label = f"{prefix.replace('_', ' ')}stage {index} (t = {time_s:g} s)"
    field = not system.springs
    if previous is None:
        t_old, u_old, v_old = 0.0, np.asarray(und.layer_u_pa), np.asarray(und.layer_volume_m3)
        drained_old, model = np.zeros(d.layers), None
        x_old = u_old.copy() if field else np.ones(d.layers)
        carried = np.asarray(und.model.get("carried_m3", np.zeros(d.layers)))
    else:
        t_old = previous.time_s
        u_old = np.array([l.u_pa for l in previous.layers])
        v_old = np.array([l.volume_m3 for l in previous.layers])
        drained_old = np.array([l.drained_volume_m3 for l in previous.layers])
        model = balance.Model.from_dict(previous.model)
        x_old = model.x
        carried = np.asarray(previous.model["carried_m3"])
    walls0 = system.walls()["position_m"]
    area = _area(walls0)
    column = flow_column(s, v_old / area, area)
    water = porosity * v_old * s.fluid.water_compressibility_m2_n
    step = balance.Step(time_s - t_old, d.theta, column.transmissibility(), water, u_old, carried)
    steps, trials, last = [0], [0], {}

    def evaluate(x):
        if trials[0] and d.trial_start == "stage":
            system.restore(start)
        trials[0] += 1
        if field:
            system.set_layer_pressures(x)
        else:
            system.set_water_stiffness(stiffness_from_beta(x, und.k_w_undrained_n_m, system.stiffness.ball_n_m))
        steps[0] += system.equilibrate(label)
        w = system.walls()
        if field:  # the field's u is its own unknown: no measure, no porosity (Eqs 45-52) to compute
            u = x.copy()
        else:
            last["porosity"] = system.porosity(w["position_m"])
            u = system.layer_pore_pressure(last["porosity"], "vertical")
        return v_old - system.layer_volumes(w["position_m"]), u

    if model is None and response is not None:
        model = response
    elif model is None:  # the first step: measure the response from the undrained state
        delta = FD_PRESSURE * s.load.stress_increment_pa if field else FD_BETA
        model = balance.measure_response(evaluate, x_old, u_old, delta, field)
    scale = m_v_m2_n * v_old * abs(und.u_initial_pa)
    bounds = (field_range or field_bounds(s)) if field else (0.0, 1.0)
    sol = balance.solve(evaluate, step, model, scale, d.balance_tolerance, d.max_iterations, bounds)
    w = system.walls()
    boundaries = system.layer_boundaries()
    volumes = system.layer_volumes(w["position_m"])
    drained = drained_old + step.outflow_m3(sol.u_pa)
    settlement = und.height_m - (w["position_m"][5] - w["position_m"][4])
    tv, u_terz, alpha = _terzaghi_comparison(s, index, time_s, und)
    u0 = np.asarray(und.layer_u_pa)
    beta = np.full(d.layers, np.nan) if field else sol.x
    k_w = np.full(d.layers, np.nan) if field else stiffness_from_beta(beta, und.k_w_undrained_n_m, system.stiffness.ball_n_m)
    layers = [Layer(index, time_s, l + 1, float(boundaries[l + 1]), float(boundaries[l]), float(alpha[l]),
                    float(sol.u_pa[l] / u0[l]), float(sol.u_pa[l]), float(beta[l]), float(k_w[l]), sol.stop,
                    thickness_m=float(boundaries[l] - boundaries[l + 1]), volume_m3=float(volumes[l]),
                    drained_volume_m3=float(drained[l]),
                    u_vertical_pa=float("nan") if field else float(sol.u_pa[l]))
              for l in range(d.layers)]
    stage = Stage(index, time_s, tv, settlement, und.s_final_m * u_terz, settlement / und.s_final_m, u_terz,
                  trials[0], steps[0], time.perf_counter() - t0, w["unbalanced_ratio"], w["servo_error"], system.dt,
                  "darcy", s.water.model, d.theta, float(drained.sum()), float(sol.residual_m3.sum()), layers,
                  model={**sol.model.to_dict(), "carried_m3": sol.residual_m3.tolist()})
    if dump_path is not None:
        system.dump(dump_path, last.get("porosity"), sol.u_pa, time_s)
    system.checkpoint(f"{prefix}stage_{index:03d}")
    return stage
