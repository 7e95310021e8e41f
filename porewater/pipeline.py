"""Runs a scene: its protocol (porewater.protocol) as a table of phases in order, each phase
computed or, on --resume, read back from its record; then the report (postproc.report), from
the records alone. A phase that is computed makes every later one computed too, so a resumed
run repeats an uninterrupted one exactly."""
from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pandas as pd

from postproc import oedometer as oe
from postproc.report import done_line, write_report

from . import calibration, grid_stages, packing, stages, triaxial, undrained
from .engine import EngineError
from .protocol import CALIBRATED, SEATED, Step, protocol, start_of
from .records import (Calibration, Consolidated, Drained, Record, RunInfo, Seated, ShearSegment, Stage,
                      TriaxialCalibration, Undrained)
from .rundir import RunDirectory, RunExistsError
from .scene import Scene
from .scene_checks import LOOSE_COMPACTION_FRICTION, known_limits
from .progress import Progress
from .system import OedometerSystem

__all__ = ["run_scene", "RunExistsError", "phase_table"]


@dataclass
class RunContext:
    """What the phases of one run share: the scene, its protocol, the system, the run directory,
    the progress display, the records so far (by phase name) and the packing time spent in this process."""
    scene: Scene
    steps: list[Step]
    system: OedometerSystem
    run: RunDirectory
    progress: Progress
    records: dict[str, Record] = field(default_factory=dict)
    packing_s: float = 0.0


@dataclass(frozen=True)
class Phase:
    name: str  # its record's (and checkpoint's) name
    record: type[Record]
    compute: Callable[[RunContext], Record]
    done: Callable[[RunContext, Record], str]  # its progress line
    label: str  # what its lines call it


# --- seat and calibrate ----------------------------------------------------------------------

def _seat(ctx: RunContext) -> Seated:
    scene = ctx.scene
    cached = packing.cached_record(scene)
    if cached is None:
        ctx.progress.log(f"pack: {scene.packing.kind}, {scene.n_particles} particles")
    else:
        ctx.progress.log(f"pack: cached packing {packing.cache_dir(scene).name}, porosity {cached.porosity:.4f} "
                       f"(built in {cached.pack_s:.1f} s)")
    seated, ctx.packing_s = calibration.seat(ctx.system)
    return seated


def _seat_done(ctx: RunContext, seated: Seated) -> str:
    friction = "" if seated.compaction_friction is None else f", compaction friction {seated.compaction_friction:.3f}"
    line = (f"seat: {seated.dem_steps} steps, porosity {seated.porosity:.4f}{friction}, "
            f"packing {ctx.packing_s:.1f} s + seating {seated.wall_s:.1f} s")
    if (seated.compaction_friction or 0.0) > LOOSE_COMPACTION_FRICTION:
        line += (f"\nwarning: compaction friction {seated.compaction_friction:.3f} > "
                 f"{LOOSE_COMPACTION_FRICTION}: a loose packing; such packings collapsed by sliding "
                 "under the water (docs/validation.md): lower packing.porosity_target "
                 "or packing.compaction_friction")
    return line


def _calibrate_done(ctx: RunContext, c: Calibration) -> str:
    return (f"calibrate: m_v = {c.m_v_m2_n * 1e6:.5f} m2/MN, C_s = {c.c_s_m2_n * 1e6:.5f} m2/MN, "
            f"B = {c.b_value:.5f} (1D {c.b_value_1d:.5f})")


# --- a step's phases -------------------------------------------------------------------------

def _secant_m_v(ctx: RunContext, k: int) -> float:
    """Step k's secant m_v (Eq 39), from its start to its drained end."""
    r = ctx.records
    before = r.get(ctx.steps[k - 2].drained) if k > 1 else None
    start = oe.state_before(r[SEATED], before, ctx.system.grain_volume())
    return oe.step_m_v(start, r[ctx.steps[k - 1].drained])


def _undrained(step: Step):
    def compute(ctx: RunContext) -> Undrained:
        r, k = ctx.records, step.index
        if ctx.system.grid_field:
            if k == 1:
                return grid_stages.grid_undrained(ctx.system, step, r[SEATED], r[CALIBRATED])
            return grid_stages.grid_undrained(ctx.system, step, r[SEATED], r[CALIBRATED], start_of(ctx.steps, k),
                                              r[ctx.steps[k - 2].drained], _secant_m_v(ctx, k - 1))
        if ctx.system.springs:
            return undrained.springs_undrained(ctx.system, step, r[SEATED], r[CALIBRATED])
        before = r[ctx.steps[k - 2].drained] if k > 1 else None
        return undrained.field_undrained(ctx.system, step, start_of(ctx.steps, k), r[SEATED], r[CALIBRATED], before,
                                         _secant_m_v(ctx, k - 1) if k > 1 else None)
    return compute


def _undrained_done(ctx: RunContext, u: Undrained) -> str:
    prefix = _prefix(ctx, u.step)
    if ctx.scene.fluid.grid:
        p = np.asarray(u.nodal_pressure_pa)
        return (f"{prefix}undrained: {u.sigma_from_pa / 1e3:g} -> {u.sigma_to_pa / 1e3:g} kPa, the field's nodes "
                f"{p.min() / u.increment_pa:.5f} to {p.max() / u.increment_pa:.5f} of the increment (centre "
                f"{u.p_center_pa / u.increment_pa:.5f}) in {u.iterations} trials, balance {u.model['stop']}")
    if ctx.scene.water.model == "springs":
        return (f"{prefix}undrained: K_w = {u.k_w_undrained_n_m:.4g} N/m "
                f"({u.k_w_undrained_n_m / ctx.system.stiffness.ball_n_m:.1f} K_ball), u/increment = "
                f"{u.u_measured_pa / u.increment_pa:.5f} in {u.iterations} iterations")
    line = (f"{prefix}undrained: {u.sigma_from_pa / 1e3:g} -> {u.sigma_to_pa / 1e3:g} kPa, the field's pressures "
            f"{np.array2string(np.asarray(u.layer_u_pa) / (u.sigma_to_pa - u.sigma_from_pa), precision=5)} of the "
            f"increment in {u.iterations} trials")
    if u.response:
        line += (f"; m_v tangent {u.m_v_tangent_m2_n * 1e6:.5f}, half-step {u.m_v_estimate_m2_n * 1e6:.5f} m2/MN, "
                 f"c_v estimate {u.c_v_m2_s:.4g} m2/s, times {u.times_s[0]:.4g} to {u.times_s[-1]:.4g} s")
    return line


def _stage(step: Step, index: int):
    def compute(ctx: RunContext) -> Stage:
        r, s = ctx.records, ctx.scene
        und = r[step.undrained]
        previous = r.get(step.stage(index - 1)) if index > 1 else None
        dump = ctx.run.dump_path(step.stage(index), len(ctx.steps)) if s.output.dump else None
        if s.fluid.grid:
            run = grid_stages.grid_darcy_stage if step.pore_pressure == "darcy" else grid_stages.grid_terzaghi_stage
        elif step.pore_pressure == "darcy":
            run = stages.darcy_stage
        else:
            run = stages.field_stage if s.water.model == "pressure" else stages.dissipate_stage
        return run(ctx.system, step, index, und.times_s[index - 1], und, previous, dump)
    return compute


def _stage_done(ctx: RunContext, stage: Stage) -> str:
    head = f"{_prefix(ctx, stage.step)}stage {stage.stage}"
    if stage.water_model == "grid":
        terz = "" if np.isnan(stage.U_terzaghi) else f" (Terzaghi {stage.U_terzaghi:.4f})"
        return (f"{head}: t = {stage.time_s:.4g} s, U = {stage.U_dem:.4f}{terz}, p centre {stage.p_center_pa:.5g} Pa, "
                f"{stage.iterations} equilibria, {stage.dem_steps} steps, balance {stage.model['stop']}")
    if stage.mode == "darcy":
        worst = max(abs(l.u_ratio - l.u_target_ratio) for l in stage.layers)
        terz = "" if np.isnan(stage.U_terzaghi) else f" (Terzaghi {stage.U_terzaghi:.4f}, layers within {worst:.4f} u0)"
        return (f"{head}: t = {stage.time_s:.4g} s, U = {stage.U_dem:.4f}{terz}, {stage.iterations} "
                f"equilibrations, water balance {stage.layers[0].stop}")
    if stage.water_model == "pressure":
        return (f"{head}: T_v = {stage.time_factor:.4f}, U = {stage.U_dem:.4f} (Terzaghi "
                f"{stage.U_terzaghi:.4f}), the field prescribed, {stage.dem_steps} steps")
    worst = max((abs(l.u_ratio - l.u_target_ratio) / l.u_target_ratio for l in stage.layers
                 if l.stop != "floor"), default=0.0)
    flags = sum(l.stop == "best_attainable" for l in stage.layers)
    floors = sum(l.stop == "floor" for l in stage.layers)
    return (f"{head}: T_v = {stage.time_factor:.4f}, U = {stage.U_dem:.4f} "
            f"(Terzaghi {stage.U_terzaghi:.4f}), {stage.iterations} equilibrations, "
            f"worst layer {100 * worst:.2f} %"
            f"{f', {floors} at the floor' if floors else ''}"
            f"{f', {flags} best_attainable' if flags else ''}")


def _drained(step: Step):
    def compute(ctx: RunContext) -> Drained:
        dump = ctx.run.dump_path(step.drained, len(ctx.steps)) if ctx.scene.output.dump else None
        return stages.drained_end(ctx.system, step, ctx.records[step.undrained], dump)
    return compute


def _drained_done(ctx: RunContext, d: Drained) -> str:
    return (f"step {d.step} drained end: sigma'_v {d.sigma_eff_v_pa / 1e3:.3f} kPa, e = {d.void_ratio:.5f}, "
            f"m_v = {_secant_m_v(ctx, d.step) * 1e6:.5f} m2/MN")


def _prefix(ctx: RunContext, k: int) -> str:
    return f"step {k} " if len(ctx.steps) > 1 or ctx.steps[0].drained_end else ""


# --- a triaxial test's phases (porewater.triaxial) --------------------------------------------

def _triaxial_phases(step: triaxial.TriaxialStep) -> list[Phase]:
    def segment(k):
        def compute(ctx: RunContext) -> ShearSegment:
            r = ctx.records
            dump = ctx.run.dumps / f"shear_{k:03d}.dump" if ctx.scene.output.dump else None
            try:
                return triaxial.shear_segment(ctx.system, step, k, r[step.consolidated], r.get(step.shear(k - 1)), dump)
            except triaxial.SampleFailedError as failed:  # keep the records that led there
                path = ctx.run.root / "shear_failed.csv"
                if ctx.system.is_root:
                    from postproc.files import write_csv
                    from postproc.shear_report import SHEAR_COLUMNS

                    rows = [row for j in range(1, k) for row in r[step.shear(j)].rows] + failed.rows
                    write_csv(path, pd.DataFrame(rows, columns=SHEAR_COLUMNS))
                raise EngineError(f"{failed}; the records up to there are in {path}") from None
        return compute

    def consolidated_done(ctx, c: Consolidated) -> str:
        return (f"consolidated: p'_0 {ctx.scene.shear.confining_pa / 1e3:g} kPa, porosity {c.porosity:.4f}, e = "
                f"{c.void_ratio:.4f}, {c.coordination:.2f} contacts per grain, {c.dem_steps} steps")

    def calibrated_done(ctx, c: TriaxialCalibration) -> str:
        return (f"calibrated: C_s = {c.c_s_m2_n * 1e6:.5f} m2/MN, B = {c.b_value:.5f} (1/(1 + n C_f/C_s) = "
                f"{c.b_value_theory:.5f}), E = {c.youngs_modulus_pa / 1e6:.4g} MPa, nu = {c.poisson_ratio:.3f}")

    def segment_done(ctx, g: ShearSegment) -> str:
        last = g.rows[-1]
        cycle = f", cycle {last['cycle']:.2f}" if ctx.scene.shear.mode == "cyclic" else ""
        end = f"; the test ends: {g.ended}" if g.ended else ""
        return (f"shear {g.segment}: axial strain {last['axial_strain']:.4f}{cycle}, q {last['q_pa'] / 1e3:.4g} kPa, "
                f"p' {last['p_eff_pa'] / 1e3:.4g} kPa, r_u {last['r_u']:.3f}, I {last['inertial_number']:.2g}, "
                f"{g.dem_steps} steps{end}")

    return ([Phase(step.consolidated, Consolidated,
                   lambda c: triaxial.consolidate(c.system, step, c.records[SEATED]), consolidated_done, "consolidate"),
             Phase(step.calibrated, TriaxialCalibration,
                   lambda c: triaxial.calibrate(c.system, step, c.records[step.consolidated]), calibrated_done,
                   "calibrate")]
            + [Phase(step.shear(k), ShearSegment, segment(k), segment_done, f"shear segment {k}")
               for k in range(1, step.segments + 1)])


def phase_table(scene: Scene, steps: list[Step] | None = None) -> list[Phase]:
    steps = protocol(scene) if steps is None else steps
    table = [Phase(SEATED, Seated, _seat, _seat_done, "seat")]
    if scene.shear is not None:
        return table + _triaxial_phases(steps[0])
    table.append(Phase(CALIBRATED, Calibration, lambda c: calibration.calibrate(c.system, c.records[SEATED]),
                       _calibrate_done, "calibrate"))
    several = len(steps) > 1 or steps[0].drained_end
    for step in steps:
        prefix = f"step {step.index} " if several else ""
        table.append(Phase(step.undrained, Undrained, _undrained(step), _undrained_done, f"{prefix}undrained"))
        table += [Phase(step.stage(i), Stage, _stage(step, i), _stage_done, f"{prefix}stage {i}")
                  for i in range(1, step.stages + 1)]
        if step.drained_end:
            table.append(Phase(step.drained, Drained, _drained(step), _drained_done, f"{prefix}drained end"))
    return table


def run_scene(scene: Scene, out, resume: bool = False, force: bool = False) -> dict | None:
    """Run (or resume) a scene into directory `out`; the summary on rank 0, None elsewhere."""
    run = RunDirectory(out)
    # --force starts afresh: rank 0 clears the folder while the other ranks would still
    # see its old checkpoints and take another path through the phases (a deadlock)
    resume = resume and not force
    if resume and run.finished:
        run.check_resumable(scene)
        if os.environ.get("PMI_RANK", "0") == "0":  # before LAMMPS starts: the rank from MPICH's launcher
            print(f"{run.root} holds this run, finished: nothing to do (--force reruns it)", file=sys.stderr)
        return run.summary()
    run.root.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    system = None
    progress = None
    try:
        system = OedometerSystem(scene, run.state, run.log_file)
        if system.is_root:
            run.prepare(scene, resume, force)
        steps = protocol(scene)
        table = phase_table(scene, steps)
        done = 0
        while resume and done < len(table) and run.has_record(table[done].name):
            done += 1
            if getattr(run.record(table[done - 1].name), "ended", ""):  # the test ended there
                table = table[:done]
        progress = Progress(system.is_root, len(table), done)
        for line in known_limits(scene):  # before the first DEM step
            progress.log(line)
        ctx = RunContext(scene, steps, system, run, progress)
        for i, phase in enumerate(table):
            if i < done:
                ctx.records[phase.name] = run.record(phase.name, phase.record)
                if phase.record is not Stage:
                    progress.log(f"{phase.label}: resumed from its checkpoint")
                continue
            record = phase.compute(ctx)
            if system.is_root:
                run.save(phase.name, record)
            ctx.records[phase.name] = record
            progress.advance(phase.done(ctx, record))
            if getattr(record, "ended", ""):  # a test that ends before its last phase
                break
        progress.close()
        summary = None
        if system.is_root:
            run.save(RunDirectory.INFO, RunInfo(mpi_ranks=system.engine.nprocs,
                                                wall_s_total=time.perf_counter() - t_start, wall_s_packing=ctx.packing_s))
            summary = write_report(run.data())
            progress.log(done_line(summary))
        system.barrier()
        return summary
    finally:
        if progress is not None:
            progress.close()
        if system is not None:
            system.close()
