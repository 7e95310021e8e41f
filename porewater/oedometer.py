"""A virtual incremental oedometer test (ASTM D2435, ISO 17892-5) on the DEM sample:
load.schedule_pa (docs/method.md section 10).

After seating and calibration, each step k of the schedule is
1. an undrained step (porewater.phases.field_undrained_balance): from step k-1's drained state
   (the seated state for k = 1, where the water is activated), the top wall to sigma_k with
   the lateral walls fixed, the layers' pressures solved so that no water moves (their change
   from 0 carries the increment sigma_k - sigma_k-1); then the DEM's response there, measured
   by finite differences in the direction the step consolidates, which gives the step's c_v
   estimate and so its times: log-spaced from T_v = load.step_first_time_factor to
   U = load.step_final_degree (Eq 44);
2. its consolidation, one darcy stage per time (porewater.phases.darcy_stage, the same stage
   function as the single load's);
3. its drained end: every layer's pressure set to 0 (t -> infinity) and the skeleton brought to
   equilibrium under sigma_k: the state the next step starts from, where e and sigma'_v are read.
Each ends in a checkpoint and a record (RunDirectory), so --resume works. The arithmetic that
needs no LAMMPS (times, Eq 39, C_c, the fits) is in plain functions, tested alone."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from postproc import cv_fit, terzaghi
from postproc import porosity as porosity_mod

from . import balance, phases
from .contacts import HertzContact, critical_timestep
from .engine import EngineError
from .records import Calibration, Record, Seated, Stage, Undrained
from .system import OedometerSystem

HALF_STEP = 0.5  # the c_v estimate's trial: every layer's pressure lowered by this fraction of the increment


# --- names ----------------------------------------------------------------------------

def step_prefix(k: int) -> str:
    return f"step_{k:02d}_"


def undrained_name(k: int) -> str:
    return f"{step_prefix(k)}undrained"


def stage_name(k: int, index: int) -> str:
    return f"{step_prefix(k)}stage_{index:03d}"


def drained_name(k: int) -> str:
    return f"{step_prefix(k)}drained"


# --- records --------------------------------------------------------------------------

@dataclass
class StepUndrained(Undrained):
    """A schedule step's undrained state (the Undrained fields: u_initial_pa the layers' mean
    pore pressure, signed; c_v_m2_s the step's estimate; s_final_m its Eq 42 estimate)."""
    step: int = 0
    sigma_from_pa: float = float("nan")  # the vertical total stress the step starts from (servo target)
    sigma_to_pa: float = float("nan")
    times_s: list[float] = field(default_factory=list)  # the step's consolidation times, from this state
    m_v_estimate_m2_n: float = float("nan")  # the secant over the step's first half: the c_v estimate's
    m_v_tangent_m2_n: float = float("nan")  # the finite differences' tangent: sum of -dD/dp over the volume
    response: dict = field(default_factory=dict)  # balance.Model measured here (stage 1 starts from it)
    rattlers: int = 0  # grains left out of the bands at activation (step 1)
    response_steps: int = 0  # DEM steps of the finite differences (in dem_steps too)


@dataclass
class StepDrained(Record):
    """A schedule step's drained end: every layer's pressure 0, equilibrium under sigma_k."""
    step: int
    sigma_v_pa: float  # the servo's target
    walls_m: list[float]
    stress_pa: list[float]
    sigma_eff_v_pa: float  # mean of the bottom and top walls' stresses (p = 0: effective)
    void_ratio: float  # box volume over the grains' volume, less 1
    height_m: float
    porosity: float  # exact (Eqs 45-52)
    layer_volume_m3: list[float]
    max_overlap_m: float  # the largest ball-ball overlap
    dem_steps: int
    wall_s: float


# --- arithmetic -----------------------------------------------------------------------

def step_stresses(scene) -> list[tuple[float, float]]:
    """(sigma_from, sigma_to) of each step: the seating stress, then the schedule."""
    values = [scene.load.seating_stress_pa, *scene.load.schedule_pa]
    return list(zip(values[:-1], values[1:]))


def step_times(c_v_m2_s: float, drainage_path_m: float, count: int, first_time_factor: float,
               final_degree: float) -> np.ndarray:
    """count times log-spaced from T_v = first_time_factor to the T_v at which Eq 44 reaches
    final_degree, T_v = c_v t / d^2 (Eq 41)."""
    last = terzaghi.time_for_degree(final_degree)
    if not (c_v_m2_s > 0 and drainage_path_m > 0 and 0 < first_time_factor < last and count >= 2):
        raise ValueError(f"no step times for c_v {c_v_m2_s}, d {drainage_path_m}, T_v from {first_time_factor} "
                         f"to {last} in {count}")
    return np.geomspace(first_time_factor, last, count) * drainage_path_m**2 / c_v_m2_s


def void_ratio(box_volume_m3: float, grain_volume_m3: float) -> float:
    """e = V_voids / V_grains with incompressible grains (docs/method.md s.3)."""
    return box_volume_m3 / grain_volume_m3 - 1.0


def secant_m_v(e0: float, e1: float, sigma0_pa: float, sigma1_pa: float) -> float:
    """Eq 39: m_v = (e0 - e1) / ((1 + e0) (sigma'_1 - sigma'_0)); positive for unloading too
    (the void ratio then grows as sigma' falls)."""
    return (e0 - e1) / ((1.0 + e0) * (sigma1_pa - sigma0_pa))


def compression_index(e0: float, e1: float, sigma0_pa: float, sigma1_pa: float) -> float:
    """C_c = -de / dlog10(sigma'): the compression index of a loading step, the swelling index
    C_s of an unloading one (the same formula)."""
    return -(e1 - e0) / (math.log10(sigma1_pa) - math.log10(sigma0_pa))


def vertical_permeability(thickness_m, permeability_m_s) -> float:
    """The layers' equivalent k for flow across them: H / sum(h_L / k_L)."""
    h = np.asarray(thickness_m, float)
    return float(h.sum() / np.sum(h / np.asarray(permeability_m_s, float)))


@dataclass(frozen=True)
class Fits:
    casagrande: cv_fit.Casagrande | None
    taylor: cv_fit.Taylor | None
    casagrande_note: str  # "" or why the construction failed
    taylor_note: str


def fit_step(time_s, settlement_m, drainage_path_m: float, sign: float = 1.0) -> Fits:
    """Casagrande's log-time and Taylor's root-time constructions (postproc.cv_fit) on one step's
    settlement since its undrained state; sign -1 reads an unloading step's heave. Taylor with
    Eq 44's own ratio (TAYLOR_RATIO_EQ44; ASTM's rounded 1.15 reads 1.5 % high). A curve a
    construction cannot read gives None and the reason."""
    s = sign * np.asarray(settlement_m, float)
    result = {}
    for name, construct in (("casagrande", lambda: cv_fit.casagrande(time_s, s, drainage_path_m)),
                            ("taylor", lambda: cv_fit.taylor(time_s, s, drainage_path_m,
                                                             abscissa_ratio=cv_fit.TAYLOR_RATIO_EQ44))):
        try:
            result[name], result[name + "_note"] = construct(), ""
        except cv_fit.CurveError as exc:
            result[name], result[name + "_note"] = None, str(exc)
    return Fits(**result)


def contact_counts(x, radius, walls_m) -> np.ndarray:
    """Each grain's contacts (overlapping neighbours and walls), in the order of x."""
    x, radius = np.asarray(x, float), np.asarray(radius, float)
    pairs = cKDTree(x).query_pairs(2.0 * radius.max(), output_type="ndarray")
    if len(pairs):
        gap = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1) - radius[pairs[:, 0]] - radius[pairs[:, 1]]
        pairs = pairs[gap < 0]
    counts = np.bincount(pairs.ravel(), minlength=len(x)) if len(pairs) else np.zeros(len(x), int)
    for axis in range(3):
        counts += (x[:, axis] - walls_m[2 * axis] < radius).astype(int)
        counts += (walls_m[2 * axis + 1] - x[:, axis] < radius).astype(int)
    return counts


def largest_overlap(x, radius) -> float:
    """The largest ball-ball overlap (m), 0 without contacts."""
    x, radius = np.asarray(x, float), np.asarray(radius, float)
    pairs = cKDTree(x).query_pairs(2.0 * radius.max(), output_type="ndarray")
    if not len(pairs):
        return 0.0
    overlap = radius[pairs[:, 0]] + radius[pairs[:, 1]] - np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1)
    return float(max(overlap.max(), 0.0))


# --- phases ---------------------------------------------------------------------------

def _start_state(k: int, seated: Seated, previous: StepDrained | None):
    """The checkpoint step k starts from, its walls and stresses."""
    if k == 1:
        return "seated", seated.walls_m, seated.stress_pa
    return drained_name(k - 1), previous.walls_m, previous.stress_pa


def undrained_step(system: OedometerSystem, k: int, seated: Seated, calibration: Calibration,
                   previous: StepDrained | None, previous_m_v: float | None) -> StepUndrained:
    """Step k's undrained loading from the previous step's drained state, and the DEM's
    response there (module docstring)."""
    t0 = time.perf_counter()
    s = system.scene
    sigma_from, sigma_to = step_stresses(s)[k - 1]
    d_sigma = sigma_to - sigma_from
    start, walls0, stress0 = _start_state(k, seated, previous)
    system.restore(start)
    system.phase = f"step {k} undrained"
    area = phases._area(walls0)
    n_layers = s.dissipation.layers
    rattlers = 0
    if k == 1:
        system.activate_water(walls0)
        rattlers = phases.exclude_rattlers(system, walls0)
        v0 = area * np.array([top - bottom for bottom, top in phases.layer_bounds(walls0, n_layers)])
        porosity, m_v_layers = calibration.porosity, np.asarray(calibration.m_v_layers_m2_n)
    else:
        v0 = np.asarray(previous.layer_volume_m3)
        porosity, m_v_layers = previous.porosity, np.full(n_layers, previous_m_v)
    m_v_start = previous_m_v if previous_m_v else calibration.m_v_m2_n
    sol, steps = phases.field_undrained_balance(system, sigma_to, d_sigma, v0, area, porosity, m_v_layers * v0,
                                                m_v_start, f"step {k} undrained",
                                                phases.field_bounds(s, d_sigma, sigma_from))
    w = system.walls()
    height = w["position_m"][5] - w["position_m"][4]
    volumes = system.layer_volumes(w["position_m"])
    n_und = system.porosity(w["position_m"])
    name = undrained_name(k)
    system.checkpoint(name)

    # the response at the undrained state, in the direction the step consolidates
    system.restore(name)
    fd_steps, trials = [0], [0]

    def evaluate(p):
        if trials[0] and s.dissipation.trial_start == "stage":
            system.restore(name)
        trials[0] += 1
        system.set_layer_pressures(p)
        fd_steps[0] += system.equilibrate(f"step {k} response, trial {trials[0]}")
        return volumes - system.layer_volumes(system.walls()["position_m"]), p.copy()

    response = balance.measure_response(evaluate, sol.u_pa, sol.u_pa, phases.FD_PRESSURE * d_sigma, True)
    m_v_tangent = float(-response.jd.sum() / volumes.sum())
    # the c_v estimate: the secant over the step's first half (every layer's p lowered by half
    # the increment), nearer the step's own secant than the tangent where the skeleton is
    # stiffer at first (an unloading frictional skeleton: twice the secant's stiffness)
    half, _ = evaluate(sol.u_pa - HALF_STEP * d_sigma)
    m_v_est = float(half.sum() / (volumes.sum() * HALF_STEP * d_sigma))
    if not (m_v_est > 0 and m_v_tangent > 0):
        raise EngineError(f"[step {k} undrained] the skeleton's measured response has no compressibility "
                          f"(m_v {m_v_tangent:.4g} m2/N tangent, {m_v_est:.4g} m2/N over half the step): not a "
                          "skeleton in equilibrium")
    k_v = vertical_permeability(volumes / area, s.permeability_layers())
    c_v_est = terzaghi.consolidation_coefficient(k_v, m_v_est, s.fluid.water_unit_weight_n_m3)
    d = terzaghi.drainage_path(height, s.fluid.drainage)
    times = step_times(c_v_est, d, s.load.step_stages, s.load.step_first_time_factor, s.load.step_final_degree)
    u_mean = float(np.sum(sol.u_pa * v0) / v0.sum())
    increment = system.stress_in_measure(w["stress_pa"] - np.asarray(stress0))
    return StepUndrained(0.0, u_mean, u_mean, increment, height, list(w["position_m"]), list(sol.u_pa), n_und,
                         sol.trials, steps + fd_steps[0], time.perf_counter() - t0, c_v_est,
                         terzaghi.final_settlement(m_v_est, u_mean, height), list(volumes),
                         {**sol.model.to_dict(), "carried_m3": sol.residual_m3.tolist(), "stop": sol.stop},
                         step=k, sigma_from_pa=sigma_from, sigma_to_pa=sigma_to, times_s=times.tolist(),
                         m_v_estimate_m2_n=m_v_est, m_v_tangent_m2_n=m_v_tangent, response=response.to_dict(), rattlers=rattlers,
                         response_steps=fd_steps[0])


def consolidation_stage(system: OedometerSystem, k: int, index: int, und: StepUndrained, calibration: Calibration,
                        previous: Stage | None, dump_path=None) -> Stage:
    """Stage `index` of step k: one darcy stage at the step's own time (phases.darcy_stage)."""
    response = balance.Model.from_dict(und.response) if previous is None else None
    return phases.darcy_stage(system, index, und.times_s[index - 1], und, calibration, previous, dump_path,
                              prefix=step_prefix(k), response=response, porosity=und.porosity,
                              m_v_m2_n=und.m_v_estimate_m2_n,
                              field_range=phases.field_bounds(system.scene, und.sigma_to_pa - und.sigma_from_pa,
                                                              und.sigma_from_pa))


def drained_step(system: OedometerSystem, k: int, und: StepUndrained, dump_path=None) -> StepDrained:
    """Step k's drained end: the pressures 0 from the last stage's state, equilibrium under
    sigma_k (the servo keeps it); the largest overlap checked against the time step."""
    t0 = time.perf_counter()
    s = system.scene
    system.restore(stage_name(k, s.load.step_stages))
    system.set_layer_pressures(np.zeros(s.dissipation.layers))
    steps = system.equilibrate(f"step {k} drained end")
    w = system.walls()
    walls = list(w["position_m"])
    x, r = system.engine.gather("x", 3), system.engine.gather("radius", 1)
    overlap = largest_overlap(x, r)
    _check_time_step(system, overlap, f"step {k} drained end")
    record = StepDrained(k, und.sigma_to_pa, walls, list(w["stress_pa"]),
                         float(0.5 * (w["stress_pa"][4] + w["stress_pa"][5])),
                         void_ratio(porosity_mod.box_volume(walls), system.grain_volume()), walls[5] - walls[4],
                         system.porosity(walls), list(system.layer_volumes(walls)), overlap, steps,
                         time.perf_counter() - t0)
    if dump_path is not None:
        system.dump(dump_path, None, np.zeros(s.dissipation.layers))
    system.checkpoint(drained_name(k))
    return record


def _check_time_step(system: OedometerSystem, overlap_m: float, label: str) -> None:
    """Hertz contacts stiffen with overlap: the time step was sized for the reference overlap
    (porewater.contacts.HertzContact); past it, the stable limit at the measured overlap must
    still be above the step in use."""
    k = system.stiffness
    if not isinstance(k, HertzContact) or overlap_m <= k.reference_overlap_m:
        return
    force = k.normal_force_n(overlap_m)
    kt = k.pair_coefficients[1] * math.sqrt(k.effective_radius_m * overlap_m)
    limit = critical_timestep(system.particle_mass_kg, 1.5 * force / overlap_m, k.ball_wall_n_m, kt)
    if system.dt > limit:
        raise EngineError(f"[{label}] the largest overlap {overlap_m:.4g} m is past the {k.reference_overlap_m:.4g} m "
                          f"the time step was sized for, and the step {system.dt:.4g} s is above its stable limit "
                          f"{limit:.4g} s: lower dem.timestep_safety or set dem.timestep_s")


# --- the phase table ------------------------------------------------------------------

def grain_volume(scene) -> float:
    """The grains' volume (m3), sum of 4/3 pi r^3."""
    return float(np.sum(4.0 / 3.0 * math.pi * np.asarray(scene.packing.radii()) ** 3))


def state_before(records: dict, k: int, grains_m3: float):
    """(void ratio, sigma'_v, height) of the state step k starts from: the seated state (the
    mean of its bottom and top walls' stresses) or step k-1's drained end."""
    if k == 1:
        seated = records["seated"]
        walls = seated.walls_m
        return (void_ratio(porosity_mod.box_volume(walls), grains_m3), 0.5 * (seated.stress_pa[4] + seated.stress_pa[5]),
                walls[5] - walls[4])
    d = records[drained_name(k - 1)]
    return d.void_ratio, d.sigma_eff_v_pa, d.height_m


def step_m_v(records: dict, k: int, grains_m3: float) -> float:
    """Step k's secant m_v (Eq 39) from its start to its drained end."""
    e0, s0, _ = state_before(records, k, grains_m3)
    end = records[drained_name(k)]
    return secant_m_v(e0, end.void_ratio, s0, end.sigma_eff_v_pa)


def phase_specs(scene):
    """The schedule's phases after seat and calibrate: (name, record class, compute(ctx),
    done(ctx, record), label, stage) for each, in order (porewater.pipeline wraps them)."""
    specs = []
    for k, (sigma_from, sigma_to) in enumerate(step_stresses(scene), start=1):
        specs.append((undrained_name(k), StepUndrained, _undrained_compute(k), _undrained_done, f"step {k} undrained",
                      False))
        for index in range(1, scene.load.step_stages + 1):
            specs.append((stage_name(k, index), Stage, _stage_compute(k, index), _stage_done(k),
                          f"step {k} stage {index}", True))
        specs.append((drained_name(k), StepDrained, _drained_compute(k), _drained_done, f"step {k} drained end",
                      False))
    return specs


def _undrained_compute(k):
    def compute(ctx):
        records = ctx.records
        previous = records.get(drained_name(k - 1))
        return undrained_step(ctx.system, k, records["seated"], records["calibrated"], previous,
                              step_m_v(records, k - 1, grain_volume(ctx.scene)) if k > 1 else None)
    return compute


def _stage_compute(k, index):
    def compute(ctx):
        records = ctx.records
        dump = ctx.run.dumps / f"{stage_name(k, index)}.dump" if ctx.scene.output.dump else None
        return consolidation_stage(ctx.system, k, index, records[undrained_name(k)], records["calibrated"],
                                   records.get(stage_name(k, index - 1)), dump)
    return compute


def _drained_compute(k):
    def compute(ctx):
        records = ctx.records
        dump = ctx.run.dumps / f"{drained_name(k)}.dump" if ctx.scene.output.dump else None
        return drained_step(ctx.system, k, records[undrained_name(k)], dump)
    return compute


def _undrained_done(ctx, u: StepUndrained) -> str:
    return (f"step {u.step}: {u.sigma_from_pa / 1e3:g} -> {u.sigma_to_pa / 1e3:g} kPa, undrained u/increment "
            f"{u.u_initial_pa / u.increment_pa:.5f} in {u.iterations} trials; m_v tangent "
            f"{u.m_v_tangent_m2_n * 1e6:.5f}, half-step {u.m_v_estimate_m2_n * 1e6:.5f} m2/MN, c_v estimate {u.c_v_m2_s:.4g} m2/s, times "
            f"{u.times_s[0]:.4g} to {u.times_s[-1]:.4g} s")


def _stage_done(k):
    def done(ctx, stage: Stage) -> str:
        und = ctx.records[undrained_name(k)]
        return (f"step {k} stage {stage.stage}: t = {stage.time_s:.4g} s, settlement / Eq 42 estimate "
                f"{stage.settlement_m / und.s_final_m:.4f}, {stage.iterations} equilibrations, water balance "
                f"{stage.layers[0].stop}")
    return done


def _drained_done(ctx, d: StepDrained) -> str:
    return (f"step {d.step} drained end: sigma'_v {d.sigma_eff_v_pa / 1e3:.3f} kPa, e = {d.void_ratio:.5f}, "
            f"m_v = {step_m_v(ctx.records, d.step, grain_volume(ctx.scene)) * 1e6:.5f} m2/MN")
