"""A protocol step's stages (docs/method.md s.3 phase 5, s.7, s.8) and its drained end (s.10),
each a function from the system and the records it needs to its own record, each restoring the
checkpoint it starts from and ending in verified equilibrium and a checkpoint:

- the paper's dissipation (springs, terzaghi): each layer's K_w solved (Eq 35) so that its u/u0
  meets its Terzaghi target (Eqs 37-40);
- the field prescribed (terzaghi): each layer's pressure set to its Terzaghi value;
- darcy: one theta-step of Darcy flow between the layers solved with the DEM;
- the drained end of a schedule step: every pressure 0, equilibrium under the step's load."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from postproc import geometry, terzaghi

from . import balance
from .contacts import HertzContact, chain_model, critical_timestep
from .engine import EngineError
from .protocol import Step
from .records import Drained, Layer, Stage, Undrained
from .solver import LayerSolution, layer_stops, solve_bisection, solve_broyden, stiffness_from_beta, warm_start
from .trial import ChainTrial, DemTrial
from .undrained import FD_PRESSURE, field_bounds, flow_column

FD_BETA = 0.05  # of the springs' beta (Eq 35: u ~ beta u0, so the response is near linear in beta)
# the layer solver on the closed form is cheap: run it to its own optimum, aimed ten times closer
# than the stage's tolerance so that the DEM's equilibrium lands well inside it
CHAIN_ITERATIONS, CHAIN_STALL, CHAIN_TIGHTER = 200, 8, 0.1


def layer_targets(scene, time_factor: float, drainage: str | None = None) -> np.ndarray:
    """alpha per layer: Eq 40 averaged exactly over each layer's depth, for the drained face(s)
    (docs/method.md s.3; default the scene's)."""
    return terzaghi.layer_targets(geometry.layer_depth_fractions(scene.dissipation.layers), time_factor,
                                  drainage or scene.fluid.drainage)


def terzaghi_comparison(scene, step: Step, time_s: float, und: Undrained):
    """Terzaghi's T_v = c_v t / d^2 (Eq 41), U (Eq 44) and layer averages (Eq 40) where a uniform
    permeability allows one (NaN else)."""
    tv = float(terzaghi.time_factor(time_s, und.c_v_m2_s, terzaghi.drainage_path(und.height_m, step.drainage)))
    if np.isnan(tv):
        return tv, float("nan"), np.full(scene.dissipation.layers, np.nan)
    return tv, float(terzaghi.degree_of_consolidation(tv)), layer_targets(scene, tv, step.drainage)


def _settlement(und: Undrained, walls) -> float:
    return und.height_m - geometry.height(walls["position_m"])


def _stage_record(system, step: Step, index: int, time_s: float, und: Undrained, tv: float, u_terz: float,
                  iterations: int, dem_steps: int, t0: float, layers: list[Layer], **extra) -> Stage:
    w = system.walls()
    settlement = _settlement(und, w)
    return Stage(step=step.index, stage=index, time_s=time_s, time_factor=tv, settlement_m=settlement,
                 settlement_terzaghi_m=und.s_final_m * u_terz, U_dem=settlement / und.s_final_m, U_terzaghi=u_terz,
                 iterations=iterations, dem_steps=dem_steps, wall_s=time.perf_counter() - t0,
                 unbalanced_ratio=w["unbalanced_ratio"], servo_error=w["servo_error"], timestep_s=system.dt,
                 layers=layers, **extra)


def _chain_predicted(chain_trial: ChainTrial, dem_trial, d, alpha, beta0, jac, on_iteration) -> LayerSolution:
    """A lattice's stage: the layer solver run on the spring chain's closed form (instant),
    then one DEM equilibrium at its answer. When the DEM's layers agree with the chain's
    prediction within the stage's own tolerance (Eq 38 or the floor), that equilibrium is the
    stage; otherwise the DEM solver goes on from there with the chain's Jacobian. The targets
    the chain finds out of reach (best_attainable) are then known after one equilibrium, not
    after a dozen (the lattice's columns are independent chains, docs/method.md s.3)."""
    predicted = solve_broyden(chain_trial, alpha, beta0, jac, CHAIN_TIGHTER * d.tolerance,
                              CHAIN_TIGHTER * d.absolute_floor, CHAIN_ITERATIONS, CHAIN_STALL)
    u = dem_trial(predicted.beta).u_ratio
    if on_iteration:
        on_iteration(1, float(np.max(np.abs(u - alpha) / np.maximum(d.tolerance * alpha, d.absolute_floor))))
    if np.all(np.abs(u - predicted.u_ratio) <= np.maximum(d.tolerance * alpha, d.absolute_floor)):
        return LayerSolution(predicted.beta, u, layer_stops(u, alpha, d.tolerance, d.absolute_floor), 1,
                             predicted.jacobian, predicted.history)
    sol = solve_broyden(dem_trial, alpha, predicted.beta, predicted.jacobian, d.tolerance, d.absolute_floor,
                        d.max_iterations - 1, d.stall_iterations, on_iteration)
    sol.iterations += 1
    return sol


def dissipate_stage(system, step: Step, index: int, time_s: float, und: Undrained, previous: Stage | None,
                    dump_path: Path | None = None, on_iteration=None) -> Stage:
    """One stage of the paper's dissipation: the layers' K_w solved (Eq 35) so that each
    layer's u/u0 meets its Terzaghi target (Eqs 37-40), the total stress held by the servo."""
    t0 = time.perf_counter()
    s, d = system.scene, system.scene.dissipation
    tv, u_terz, alpha = terzaghi_comparison(s, step, time_s, und)
    u0 = np.asarray(und.layer_u_pa)
    start = step.stage_start(index)
    system.restore(start)
    # Every trial from the stage's start when asked: the accepted state then has a monotone
    # history (the skeleton is frictional, so trial-and-error K_w cycles ratchet it).
    trial = DemTrial(system, f"stage {index} (t = {time_s:g} s)", "beta", "layer_u", start=start,
                     restore_each=d.trial_start == "stage", k_w_undrained_n_m=und.k_w_undrained_n_m, u0_pa=u0)
    if previous is None or d.solver == "bisection":
        beta0, jac = alpha.copy(), None  # Eq 35 with beta = alpha: the first guess
    else:
        prev = LayerSolution(np.array([l.beta for l in previous.layers]),
                             np.array([l.u_ratio for l in previous.layers]), [], 0,
                             np.asarray(previous.jacobian))
        beta0, jac = warm_start(prev, alpha, d.absolute_floor), prev.jacobian
    chain = chain_model(s) if d.solver == "broyden" and d.lattice_predictor else None
    if chain is not None:
        nx, ny, nz = s.packing.lattice
        w = und.walls_m
        force = und.increment_pa * (w[1] - w[0]) * (w[3] - w[2]) / (nx * ny)  # a column's share of the increment
        chain_trial = ChainTrial(chain, force, geometry.layer_of_depth((np.arange(nz) + 0.5) / nz, d.layers),
                                 und.k_w_undrained_n_m, system.stiffness.ball_n_m)
        sol = _chain_predicted(chain_trial, trial, d, alpha, beta0, jac, on_iteration)
    elif d.solver == "broyden":
        sol = solve_broyden(trial, alpha, beta0, jac, d.tolerance, d.absolute_floor,
                            d.max_iterations, d.stall_iterations, on_iteration)
    else:
        sol = solve_bisection(trial, alpha, beta0, d.tolerance, d.absolute_floor, d.max_iterations,
                              d.stall_iterations, on_iteration)
    k_w = stiffness_from_beta(sol.beta, und.k_w_undrained_n_m, system.stiffness.ball_n_m)
    u_pa = sol.u_ratio * u0
    porosity = trial.last.porosity
    u_vertical = system.layer_pore_pressure(porosity, "vertical")
    layers = [Layer(step=step.index, stage=index, time_s=time_s, layer=l + 1, z_bottom_m=zb, z_top_m=zt,
                    u_target_ratio=float(alpha[l]), u_ratio=float(sol.u_ratio[l]), u_pa=float(u_pa[l]),
                    beta=float(sol.beta[l]), k_w_n_m=float(k_w[l]), stop=sol.stop[l], thickness_m=zt - zb,
                    u_vertical_pa=float(u_vertical[l]))
              for l, (zb, zt) in enumerate(geometry.layer_bounds(und.walls_m, d.layers))]
    stage = _stage_record(system, step, index, time_s, und, tv, u_terz, sol.iterations, trial.steps, t0, layers,
                          jacobian=sol.jacobian.tolist())
    if dump_path is not None:
        system.dump(dump_path, porosity, time_s=time_s)
    system.checkpoint(step.stage(index))
    return stage


def field_stage(system, step: Step, index: int, time_s: float, und: Undrained, previous: Stage | None,
                dump_path: Path | None = None) -> Stage:
    """terzaghi mode with the field: each layer's pressure set to its Terzaghi value
    alpha_L u0_L (Eq 40) and the skeleton brought to equilibrium once; only the skeleton is
    tested."""
    t0 = time.perf_counter()
    s = system.scene
    system.restore(step.stage_start(index))
    tv, u_terz, alpha = terzaghi_comparison(s, step, time_s, und)
    p = alpha * np.asarray(und.layer_u_pa)
    trial = DemTrial(system, f"stage {index} (t = {time_s:g} s)", "pressure", "balance",
                     reference_volumes_m3=np.zeros(s.dissipation.layers))
    m = trial(p)
    bounds = system.layer_boundaries()
    area = geometry.base_area(m.walls["position_m"])
    layers = [Layer(step=step.index, stage=index, time_s=time_s, layer=l + 1, z_bottom_m=float(bounds[l + 1]),
                    z_top_m=float(bounds[l]), u_target_ratio=float(alpha[l]), u_ratio=float(alpha[l]), u_pa=float(p[l]),
                    beta=float("nan"), k_w_n_m=float("nan"), stop="prescribed",
                    thickness_m=float(bounds[l] - bounds[l + 1]), volume_m3=float((bounds[l] - bounds[l + 1]) * area))
              for l in range(s.dissipation.layers)]
    stage = _stage_record(system, step, index, time_s, und, tv, u_terz, 1, trial.steps, t0, layers, mode="terzaghi",
                          water_model="pressure")
    if dump_path is not None:
        system.dump(dump_path, None, p, time_s)
    system.checkpoint(step.stage(index))
    return stage


@dataclass
class DarcyStart:
    """Where a darcy stage starts: its old time, the layers' pore pressure, volume and drained
    volume there, the balance's response model (None: to be measured) and the residual carried."""
    time_s: float
    u_pa: np.ndarray
    volume_m3: np.ndarray
    drained_m3: np.ndarray
    x: np.ndarray
    model: balance.Model | None
    carried_m3: np.ndarray

    @classmethod
    def of(cls, und: Undrained, previous: Stage | None, field: bool) -> "DarcyStart":
        """From the step's undrained state (its response, when it measured one) or the last stage."""
        if previous is None:
            u = np.asarray(und.layer_u_pa)
            n = len(u)
            return cls(0.0, u, np.asarray(und.layer_volume_m3), np.zeros(n), u.copy() if field else np.ones(n),
                       balance.Model.from_dict(und.response) if und.response else None,
                       np.asarray(und.model.get("carried_m3", np.zeros(n))))
        model = balance.Model.from_dict(previous.model)
        return cls(previous.time_s, np.array([l.u_pa for l in previous.layers]),
                   np.array([l.volume_m3 for l in previous.layers]),
                   np.array([l.drained_volume_m3 for l in previous.layers]), model.x, model,
                   np.asarray(previous.model["carried_m3"]))


def darcy_balance(trial, scene, step: Step, und: Undrained, start: DarcyStart, time_s: float, area_m2: float,
                  field: bool) -> tuple[balance.Solution, balance.Step]:
    """A darcy stage's water balance (docs/method.md s.8), LAMMPS-free: the theta-step from
    `start` to time_s over the layers (their thickness the start's volumes over area_m2), the
    DEM's response model measured through the trial when none is carried, and the solve. The
    trial measures the layers' volume decrease from the start's volumes."""
    d = scene.dissipation
    column = flow_column(scene, step, start.volume_m3 / area_m2, area_m2)
    water = und.balance_porosity * start.volume_m3 * scene.fluid.water_compressibility_m2_n
    balance_step = balance.Step(time_s - start.time_s, d.theta, column.transmissibility(), water, start.u_pa,
                                start.carried_m3)
    model = start.model
    if model is None:  # the first stage: measure the response from the undrained state
        delta = FD_PRESSURE * step.increment_pa if field else FD_BETA
        model = balance.measure_response(trial, start.x, start.u_pa, delta, field)
    scale = und.balance_m_v_m2_n * start.volume_m3 * abs(und.u_initial_pa)
    bounds = field_bounds(step.increment_pa, step.sigma_from_pa) if field else (0.0, 1.0)
    return balance.solve(trial, balance_step, model, scale, d.balance_tolerance, d.max_iterations, bounds), balance_step


def darcy_stage(system, step: Step, index: int, time_s: float, und: Undrained, previous: Stage | None,
                dump_path: Path | None = None) -> Stage:
    """One theta-step of Darcy flow between the layers, solved with the DEM (docs/method.md
    s.8): the unknowns are the layers' pressures (field) or the beta of their K_w (springs, Eq 35),
    each trial a DEM equilibrium, until every layer's water balance closes. time_s counts from
    the step's undrained state `und`; the DEM's response there is the undrained record's when
    it measured one (a schedule step), else measured here by finite differences."""
    t0 = time.perf_counter()
    s, d = system.scene, system.scene.dissipation
    checkpoint = step.stage_start(index)
    system.restore(checkpoint)
    field = not system.springs
    start = DarcyStart.of(und, previous, field)
    area = geometry.base_area(system.walls()["position_m"])
    trial = DemTrial(system, f"step {step.index} stage {index} (t = {time_s:g} s)", "pressure" if field else "beta",
                     "balance", start=checkpoint, restore_each=d.trial_start == "stage",
                     reference_volumes_m3=start.volume_m3, k_w_undrained_n_m=und.k_w_undrained_n_m)
    sol, balance_step = darcy_balance(trial, s, step, und, start, time_s, area, field)
    w = system.walls()
    boundaries = system.layer_boundaries()
    volumes = system.layer_volumes(w["position_m"])
    drained = start.drained_m3 + balance_step.outflow_m3(sol.u_pa)
    tv, u_terz, alpha = terzaghi_comparison(s, step, time_s, und)
    u0 = np.asarray(und.layer_u_pa)
    beta = np.full(d.layers, np.nan) if field else sol.x
    k_w = np.full(d.layers, np.nan) if field else stiffness_from_beta(beta, und.k_w_undrained_n_m, system.stiffness.ball_n_m)
    layers = [Layer(step=step.index, stage=index, time_s=time_s, layer=l + 1, z_bottom_m=float(boundaries[l + 1]),
                    z_top_m=float(boundaries[l]), u_target_ratio=float(alpha[l]), u_ratio=float(sol.u_pa[l] / u0[l]),
                    u_pa=float(sol.u_pa[l]), beta=float(beta[l]), k_w_n_m=float(k_w[l]), stop=sol.stop,
                    thickness_m=float(boundaries[l] - boundaries[l + 1]), volume_m3=float(volumes[l]),
                    drained_volume_m3=float(drained[l]), u_vertical_pa=float("nan") if field else float(sol.u_pa[l]))
              for l in range(d.layers)]
    stage = _stage_record(system, step, index, time_s, und, tv, u_terz, trial.trials, trial.steps, t0, layers,
                          mode="darcy", water_model=s.water.model, theta=d.theta,
                          drained_volume_m3=float(drained.sum()), balance_residual_m3=float(sol.residual_m3.sum()),
                          model={**sol.model.to_dict(), "carried_m3": sol.residual_m3.tolist()})
    if dump_path is not None:
        system.dump(dump_path, None if field else trial.last.porosity, sol.u_pa, time_s)
    system.checkpoint(step.stage(index))
    return stage


def drained_end(system, step: Step, und: Undrained, dump_path=None) -> Drained:
    """A schedule step's drained end: the pressures 0 from the last stage's state, equilibrium
    under the step's load (the servo keeps it); the largest overlap checked against the time step."""
    t0 = time.perf_counter()
    s = system.scene
    system.restore(step.stage(step.stages))
    if system.grid_field:  # every node at 0
        system.set_faces(step.faces)
        system.set_nodal_pressures(np.zeros(system.n_nodes))
        steps = system.equilibrate(f"step {step.index} drained end")
        w = system.walls()
    else:
        trial = DemTrial(system, f"step {step.index} drained end", "pressure", "balance",
                         reference_volumes_m3=np.zeros(s.dissipation.layers))
        w = trial(np.zeros(s.dissipation.layers)).walls
        steps = trial.steps
    walls = list(w["position_m"])
    x, r = system.positions_radii()
    overlap = geometry.largest_overlap(x, r)
    check_time_step(system, overlap, f"step {step.index} drained end")
    record = Drained(step=step.index, sigma_v_pa=und.sigma_to_pa, walls_m=walls, stress_pa=list(w["stress_pa"]),
                     sigma_eff_v_pa=float(0.5 * (w["stress_pa"][4] + w["stress_pa"][5])),
                     void_ratio=geometry.void_ratio(geometry.box_volume(walls), system.grain_volume()),
                     height_m=geometry.height(walls), porosity=system.porosity(walls),
                     layer_volume_m3=[] if system.grid_field else list(system.layer_volumes(walls)), max_overlap_m=overlap,
                     dem_steps=steps,
                     wall_s=time.perf_counter() - t0)
    if dump_path is not None:
        system.dump(dump_path, None, None if system.grid_field else np.zeros(s.dissipation.layers))
    system.checkpoint(step.drained)
    return record


def check_time_step(system, overlap_m: float, label: str) -> None:
    """Hertz contacts stiffen with overlap: the time step was sized for the reference overlap
    (porewater.contacts.HertzContact); past it, the stable limit at the measured overlap must
    still be above the step in use."""
    k = system.stiffness
    if not isinstance(k, HertzContact) or overlap_m <= k.reference_overlap_m:
        return
    force = k.normal_force_n(overlap_m)
    kt = k.pair_coefficients[1] * math.sqrt(k.effective_radius_m * overlap_m)
    limit = critical_timestep(system.particle_mass_kg, 1.5 * force / overlap_m, k.ball_wall_n_m, kt,
                              k.rolling_stiffness_n_m)
    if system.dt > limit:
        raise EngineError(f"[{label}] the largest overlap {overlap_m:.4g} m is past the {k.reference_overlap_m:.4g} m "
                          f"the time step was sized for, and the step {system.dt:.4g} s is above its stable limit "
                          f"{limit:.4g} s: lower dem.timestep_safety or set dem.timestep_s")
