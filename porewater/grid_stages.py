"""A protocol step on the grid's field (docs/method.md s.12): the undrained loading and the
stages, each a function from the system and the records it needs to its own record, each
restoring the checkpoint it starts from and ending in verified equilibrium and a checkpoint.

- undrained: every face sealed, the load applied, one uniform pressure solved so that the sample's
  pore-volume change is the water's own compression (the balance with dt = 0);
- darcy: one theta-step of Darcy flow on the grid solved with the DEM (porewater.coupling);
- terzaghi: Terzaghi's p(z, t) prescribed at the nodes (only the skeleton is tested).

The trial is the DEM's contract (as porewater.trial's): restore when asked, set the nodal
pressures, equilibrate, measure the nodes' volume changes since the step's start."""
from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp

from postproc import mandel, terzaghi
from postproc.grid import FACES

from . import coupling
from .protocol import SEATED, Step
from .field import analytic, drainage_path, length, load_axis
from .engine import EngineError
from .records import Calibration, Drained, Stage, Undrained
from .undrained import HALF_STEP, exclude_rattlers, field_bounds, set_step_estimate

FIELD_START = "seated_field"  # the seated state with the field's grains chosen (the rattlers left out)



class GridTrial:
    """restore (every trial after the first, when asked; the step's faces set again) -> set the
    nodal pressures -> equilibrate -> the nodes' pore-volume increase since the restore (m3)."""

    def __init__(self, system, label: str, start: str | None, restore_each: bool, faces):
        self.system, self.label, self.start, self.restore_each, self.faces = system, label, start, restore_each, faces
        self.trials = 0
        self.steps = 0
        self.renewals = 0.0
        self._renewals_read = 0.0  # the field's count at the last reading (0 after a restore)

    def __call__(self, p_pa) -> np.ndarray:
        s = self.system
        if self.trials and self.restore_each:
            s.restore(self.start)
            s.set_faces(self.faces)
            self._renewals_read = 0.0
        self.trials += 1
        s.set_nodal_pressures(p_pa)
        self.steps += s.equilibrate(f"{self.label}, trial {self.trials}")
        count = s.field_renewals()
        self.renewals += count - self._renewals_read
        self._renewals_read = count
        return s.volume_changes()

    def renewals_per_grain_step(self) -> float:
        grains = self.system.field_state()["grains"]
        return self.renewals / (grains * self.steps) if self.steps else float("nan")


def undrained_guess(scene, calibration: Calibration, d_sigma: float) -> float:
    """The undrained pressure of a uniform linear skeleton: B d_sigma in 1D (B with m_v, Eq 23);
    Mandel's p0 = B (1 + nu_u) d_sigma / 3 with the plane-strain nu and B with C_s."""
    if analytic(scene) == "mandel" and np.isfinite(calibration.poisson_ratio):
        nu_u = mandel.undrained_poisson_ratio(calibration.poisson_ratio, calibration.b_value)
        return calibration.b_value * (1 + nu_u) * d_sigma / 3
    return calibration.b_value_1d * d_sigma


def split_length_m(scene) -> float:
    """The split's stabilisation length l (m): dissipation.split_length_diameters mean diameters (by
    default 1 for a random or a user's packing, whose nodal response on cells of a diameter is grain
    rearrangement, and 0 for a lattice, whose rows respond as their chains' m_v M)."""
    diameters = scene.dissipation.split_length_diameters
    if diameters is None:
        diameters = 0.0 if scene.packing.kind == "lattice" else 1.0
    return diameters * 2 * scene.packing.mean_radius_m


def _balance_scale(system, grid, walls_m, m_v_m2_n: float, u_pa: float) -> np.ndarray:
    """A node's residual that counts as 1: m_v V_i u_i (V_i = int N_i dV, the field extended to the walls)."""
    return m_v_m2_n * system.field_model.node_volumes_m3(grid, walls_m) * abs(u_pa)


def field_start(system) -> int:
    """The seated state with the rattlers (fewer than 2 contacts) left out of the field's grains,
    checkpointed as FIELD_START for every phase that loads the field from the seated state: a
    seepage force on a grain in its cage, touching nothing, pushes it through the cage by tens of
    microns (measured on predictive_1000), which the nodes' volume changes would count. Returns
    how many were left out."""
    system.restore(SEATED)
    rattlers = exclude_rattlers(system, system.walls()["position_m"])
    system.checkpoint(FIELD_START)
    return rattlers


def grid_undrained(system, step: Step, seated, calibration: Calibration, start_checkpoint: str = FIELD_START,
                   before: Drained | None = None, m_v_before: float | None = None) -> Undrained:
    """The field's seated state (the first step) or the previous step's drained end (record
    `before`, its secant m_v `m_v_before`: a schedule's later steps) -> the step's faces (the load)
    with every face sealed: the nodal pressures solved so that D_i = the water's own compression
    (dt = 0), to the balance tolerance. A schedule step's times follow from its c_v estimate
    (estimate_step)."""
    t0 = time.perf_counter()
    s, model = system.scene, system.field_model
    system.restore(start_checkpoint)
    system.phase = f"step {step.index} undrained"
    system.set_faces(step.faces)
    start = seated if before is None else before
    walls0 = np.asarray(start.walls_m)
    grid = model.grid(walls0)
    flow = model.flow(grid, walls0, drained=False)
    d_sigma = step.increment_pa
    if before is None:
        guess = undrained_guess(s, calibration, d_sigma)
        m_v, n = calibration.m_v_m2_n, calibration.porosity
    else:  # the water against the step's own skeleton: B = 1 / (1 + n C_w / m_v) of Eq 23 with m_v
        m_v, n = m_v_before, before.porosity
        guess = d_sigma / (1.0 + n * s.fluid.water_compressibility_m2_n / m_v)
    # one unknown: sealed, the water cannot move, and the sample's total balance sets one pressure
    # (Skempton's B is the bulk's: METHOD.md s.7's undrained cell); node by node the DEM's scatter
    # drives pressures that differ by tens of per cent (measured on mini_mandel: 0.29 to 0.74 of
    # the increment) and with them seepage forces the undrained state has none of
    uniform = sp.csr_matrix(np.ones((grid.n_nodes, 1)))
    balance = coupling.CoupledStep(flow, model.water_storage(grid, walls0, n), model.skeleton_storage(grid, walls0, m_v),
                                   np.zeros(grid.n_nodes), 0.0, 1.0, np.zeros(grid.n_nodes), uniform)
    # every trial from the step's start: a frictional skeleton's trial-and-error cycles would ratchet it
    trial = GridTrial(system, f"step {step.index} undrained field", start_checkpoint, True, step.faces)
    secants = coupling.SecantModel()
    sol = coupling.solve_step(balance, trial, _balance_scale(system, grid, walls0, m_v, guess),
                              s.dissipation.balance_tolerance, s.undrained.max_iterations,
                              start_p_pa=np.full(grid.n_nodes, guess), bounds=field_bounds(d_sigma, step.sigma_from_pa),
                              model=secants)
    w = system.walls()
    axis = load_axis(s)
    grid_now = model.grid(w["position_m"])
    volumes = model.node_volumes_m3(grid, walls0)
    u_mean = float(volumes @ sol.p_pa / volumes.sum())
    increment = float(0.5 * ((w["stress_pa"] - np.asarray(start.stress_pa))[2 * axis:2 * axis + 2]).sum())
    size = length(w["position_m"], axis)
    # the uniform pressure is every node's undrained state: the first stage starts balanced node by
    # node, the bulk's residual spread over the nodes by their volumes. Carried node by node, the
    # residuals (the DEM's scatter the one unknown leaves: on mini_mandel +44 % to -25 % of a node's
    # compression) were driven out by the first stage's balance in one time step, the seepage forces
    # the uniform state is chosen to exclude (`mandel`: the centre 23 % above the undrained pressure
    # at T = 0.006, where Mandel's rise is 4 %)
    carried = float(sol.residual_m3.sum()) * volumes / volumes.sum()
    record = Undrained(step=step.index, k_w_undrained_n_m=0.0, u_initial_pa=u_mean, u_measured_pa=u_mean,
                       increment_pa=increment, height_m=size, walls_m=list(w["position_m"]), layer_u_pa=[],
                       porosity=system.porosity(w["position_m"]), iterations=sol.trials, dem_steps=trial.steps,
                       wall_s=time.perf_counter() - t0, c_v_m2_s=s.consolidation_coefficient(m_v),
                       s_final_m=terzaghi.final_settlement(m_v, u_mean, size),
                       model={"carried_m3": carried.tolist(), "node_residual_m3": sol.residual_m3.tolist(), "stop": sol.stop,
                              "history": sol.history, "secants": len(secants.u)},
                       sigma_from_pa=step.sigma_from_pa, sigma_to_pa=step.sigma_to_pa, times_s=list(step.times_s or []),
                       balance_porosity=n, balance_m_v_m2_n=m_v, nodal_pressure_pa=sol.p_pa.tolist(),
                       rattlers=len(system.unbanded_ids),
                       grid_box_m=list(map(float, np.r_[grid_now.lo_m, grid_now.lo_m + grid_now.lengths_m][[0, 3, 1, 4, 2, 5]])),
                       p_center_pa=model.centre_value(grid_now, sol.p_pa))
    system.checkpoint(step.undrained)
    if step.times_s is None:
        estimate_step(system, step, record, model.node_volumes_m3(grid_now, w["position_m"]).sum())
    record.wall_s = time.perf_counter() - t0
    return record


def estimate_step(system, step: Step, record: Undrained, volume_m3: float) -> None:
    """A schedule step's c_v estimate from the secant m_v of its first half, every node lowered by
    HALF_STEP of the increment from the undrained state (as porewater.undrained.estimate on the
    layers: nearer the step's own secant than the tangent where an unloading skeleton is stiffer at
    first); sets the step's times (Terzaghi's T_v and U ends of load.step_*), c_v, s_f and the
    balance's m_v and porosity."""
    s = system.scene
    d_sigma = step.increment_pa
    system.restore(step.undrained)
    system.set_faces(step.faces)
    system.set_nodal_pressures(np.asarray(record.nodal_pressure_pa) - HALF_STEP * d_sigma)
    record.dem_steps += system.equilibrate(f"step {step.index} half-step response")
    m_v = float(-np.sum(system.volume_changes()) / (volume_m3 * HALF_STEP * d_sigma))
    if not m_v > 0:
        raise EngineError(f"[step {step.index} undrained] the skeleton's measured response has no compressibility "
                          f"(m_v {m_v:.4g} m2/N over half the step): not a skeleton in equilibrium")
    set_step_estimate(s, step, record, m_v, s.consolidation_coefficient(m_v), drainage_path(s, record.walls_m))


def _box_list(grid) -> list[float]:
    hi = grid.lo_m + grid.lengths_m
    return [float(v) for pair in zip(grid.lo_m, hi) for v in pair]


def _start(und: Undrained, previous: Stage | None):
    """(t_old, p_old, the residual carried, the volume drained so far) of a stage. Each stage's
    secant model starts afresh from the split's stabilisation: carried over from the stage before
    (measured on predictive_1000) it saved no equilibrium, the skeleton stiffening as it goes."""
    last = und if previous is None else previous
    return (0.0 if previous is None else previous.time_s, np.asarray(last.nodal_pressure_pa),
            np.asarray(last.model["carried_m3"]), 0.0 if previous is None else previous.drained_volume_m3)


def _comparison(system, und: Undrained, time_s: float):
    """Terzaghi's T_v (Eq 41) and U (Eq 44) where the scene is Terzaghi's (NaN else)."""
    s = system.scene
    if analytic(s) != "terzaghi" or not np.isfinite(und.c_v_m2_s):
        return float("nan"), float("nan")
    tv = float(terzaghi.time_factor(time_s, und.c_v_m2_s, drainage_path(s, und.walls_m)))
    return tv, float(terzaghi.degree_of_consolidation(tv))


def _record(system, step, index, time_s, und, sol_p, trials, steps, t0, **extra) -> Stage:
    s, model = system.scene, system.field_model
    w = system.walls()
    axis = load_axis(s)
    settlement = und.height_m - length(w["position_m"], axis)
    tv, u_terz = _comparison(system, und, time_s)
    grid = model.grid(w["position_m"])
    return Stage(step=step.index, stage=index, time_s=time_s, time_factor=tv, settlement_m=settlement,
                 settlement_terzaghi_m=und.s_final_m * u_terz, U_dem=settlement / und.s_final_m, U_terzaghi=u_terz,
                 iterations=trials, dem_steps=steps, wall_s=time.perf_counter() - t0,
                 unbalanced_ratio=w["unbalanced_ratio"], servo_error=w["servo_error"], timestep_s=system.dt,
                 layers=[], water_model="grid", nodal_pressure_pa=[float(v) for v in sol_p], grid_box_m=_box_list(grid),
                 p_center_pa=model.centre_value(grid, sol_p), **extra)


def grid_darcy_stage(system, step: Step, index: int, time_s: float, und: Undrained, previous: Stage | None,
                     dump_path=None) -> Stage:
    """One theta-step of Darcy flow on the grid from the previous stage (or the undrained state),
    solved with the DEM by the fixed-stress split (porewater.coupling)."""
    t0 = time.perf_counter()
    s, model, d = system.scene, system.field_model, system.scene.dissipation
    checkpoint = step.stage_start(index)
    system.restore(checkpoint)
    system.set_faces(step.faces)
    t_old, p_old, carried, drained_before = _start(und, previous)
    secants = coupling.SecantModel()
    walls = system.walls()["position_m"]
    grid = model.grid(walls)
    flow = model.flow(grid, walls)
    m_v = und.balance_m_v_m2_n
    balance = coupling.CoupledStep(flow, model.water_storage(grid, walls, und.balance_porosity),
                                   model.skeleton_storage(grid, walls, m_v, split_length_m(s)), p_old,
                                   time_s - t_old, d.theta, carried,
                                   model.tie(grid))
    trial = GridTrial(system, f"step {step.index} stage {index} (t = {time_s:g} s)", checkpoint,
                      d.trial_start == "stage", step.faces)
    sol = coupling.solve_step(balance, trial, _balance_scale(system, grid, walls, m_v, und.u_initial_pa),
                              d.balance_tolerance, d.max_iterations, start_dv_m3=np.zeros(grid.n_nodes),
                              bounds=field_bounds(step.increment_pa, step.sigma_from_pa), model=secants)
    drained = drained_before + float(balance.outflow_m3(sol.p_pa)[flow.free].sum())  # into the held nodes and faces
    stage = _record(system, step, index, time_s, und, sol.p_pa, sol.trials, trial.steps, t0, mode="darcy",
                    theta=d.theta, field_renewals_per_grain_step=trial.renewals_per_grain_step(),
                    drained_volume_m3=drained, balance_residual_m3=float(sol.residual_m3.sum()),
                    model={"carried_m3": sol.residual_m3.tolist(), "stop": sol.stop, "history": sol.history,
                           "secants": len(secants.u)})
    if dump_path is not None:
        system.dump(dump_path, None, None, time_s)
    system.checkpoint(step.stage(index))
    return stage


def terzaghi_nodal_ratio(system, grid, walls_m, time_s: float, und: Undrained) -> np.ndarray:
    """Terzaghi's u/u0 (Eq 40) along the load axis a (load.face; z for the upright oedometer, x for
    `sideways`) as the field represents it: each node the mean of u over its function,
    p_i = int N_i u da / int N_i da (the lumped L2 projection: the profile's mean kept, monotone; the
    consistent one oscillates where the profile is steep), the functions along a extended constantly
    to the walls, Gauss points on each cell and strip; a node held at 0 on a drained face kept so;
    uniform across the other axes. Point values would misstate the mean where the profile is steep
    (the first stages), and the skeleton settles by the mean."""
    from numpy.polynomial.legendre import leggauss

    model = system.field_model
    a = load_axis(system.scene)
    low_face, high_face = FACES[2 * a], FACES[2 * a + 1]
    drained = system.scene.fluid.drained()
    lo, hi = walls_m[2 * a] + model.insets_m[2 * a], walls_m[2 * a + 1] - model.insets_m[2 * a + 1]  # p = 0 held
    both = len(drained) == 2
    path = (hi - lo) / (2 if both else 1)
    tv = float(terzaghi.time_factor(time_s, und.c_v_m2_s, path))

    def exact(z):
        depth = (z - lo) if drained == [low_face] else (hi - z)
        inside = (depth >= 0) & (depth <= 2 * path)
        return np.where(inside, terzaghi.pore_pressure_ratio(np.clip(depth / path, 0, 2), tv), 0.0)

    knots = np.unique(np.r_[walls_m[2 * a], grid.lo_m[a] + grid.lengths_m[a] * np.linspace(0, 1, grid.cells[a] + 1),
                            lo, hi, walls_m[2 * a + 1]])
    xg, wg = leggauss(12)
    z = (0.5 * (knots[1:, None] + knots[:-1, None]) + 0.5 * np.diff(knots)[:, None] * xg).ravel()
    w = (0.5 * np.diff(knots)[:, None] * wg).ravel()
    centre = grid.lo_m + 0.5 * grid.lengths_m
    points = np.tile(centre, (len(z), 1))
    points[:, a] = z
    across = tuple(b + 1 for b in range(3) if b != a)
    shape = grid.shape(points).toarray().reshape(len(z), *grid.functions).sum(axis=across)  # the functions along a
    lumped = shape.T @ w
    rhs = shape.T @ (w * exact(z))
    n_a = grid.functions[a]
    held = np.zeros(n_a, bool)
    if not model.centred[a]:  # a vertex grid holds its drained face's node at 0
        held[[0] if drained == [low_face] else [-1] if drained == [high_face] else [0, -1]] = True
    ratio = np.zeros(n_a)
    ratio[~held] = rhs[~held] / lumped[~held]
    profile = [1, 1, 1]
    profile[a] = n_a
    return np.broadcast_to(ratio.reshape(profile), grid.functions).ravel()


def grid_terzaghi_stage(system, step: Step, index: int, time_s: float, und: Undrained, previous: Stage | None,
                        dump_path=None) -> Stage:
    """terzaghi mode on the grid: the nodal pressures set to Terzaghi's p(a, t) along the load axis
    times the undrained ones, and the skeleton brought to equilibrium once."""
    t0 = time.perf_counter()
    model = system.field_model
    system.restore(step.stage_start(index))
    system.set_faces(step.faces)
    walls = system.walls()["position_m"]
    grid = model.grid(walls)
    if model.degree != 1:
        raise ValueError("dissipation.mode = \"terzaghi\" on a grid prescribes nodal values: fluid.grid_shape = \"q1\"")
    p = np.asarray(und.nodal_pressure_pa) * terzaghi_nodal_ratio(system, grid, walls, time_s, und)
    trial = GridTrial(system, f"stage {index} (t = {time_s:g} s)", None, False, step.faces)
    trial(p)
    stage = _record(system, step, index, time_s, und, p, 1, trial.steps, t0, mode="terzaghi",
                    field_renewals_per_grain_step=trial.renewals_per_grain_step(),
                    model={"carried_m3": [0.0] * grid.n_nodes, "stop": "prescribed"})
    if dump_path is not None:
        system.dump(dump_path, None, None, time_s)
    system.checkpoint(step.stage(index))
    return stage
