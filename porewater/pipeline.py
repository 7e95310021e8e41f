"""Runs a scene: the phase table in order, each phase computed or, on --resume, read back
from its record; then the report. A phase that is computed makes every later one computed
too, so a resumed run repeats an uninterrupted one exactly."""
from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field
from functools import partial
from typing import Callable

import numpy as np

from . import packing, phases
from .records import Calibration, Record, Seated, Stage, Undrained
from .rundir import RunDirectory, RunExistsError
from .scene import Scene
from .progress import Progress
from .report import write_report
from .system import OedometerSystem

__all__ = ["run_scene", "RunExistsError"]


@dataclass
class RunContext:
    """What the phases of one run share: the scene, the system, the run directory, the
    progress display, the records so far (by phase name) and the packing time spent in this
    process."""
    scene: Scene
    system: OedometerSystem
    run: RunDirectory
    progress: Progress
    records: dict[str, Record] = field(default_factory=dict)
    packing_s: float = 0.0

    def stages(self) -> list[Stage]:
        return [r for name, r in self.records.items() if name.startswith("stage_")]


@dataclass(frozen=True)
class Phase:
    name: str  # its record's (and checkpoint's) name
    record: type[Record]
    compute: Callable[[RunContext], Record]
    done: Callable[[RunContext, Record], str]  # its progress line
    label: str  # what a resumed run calls it
    stage: bool = False  # a dissipation stage (the stage bar)


def _seat(ctx: RunContext) -> Seated:
    scene = ctx.scene
    cached = packing.cached_record(scene)
    if cached is None:
        ctx.progress.log(f"pack: {scene.packing.kind}, {scene.n_particles} particles")
    else:
        ctx.progress.log(f"pack: cached packing {packing.cache_dir(scene).name}, porosity {cached.porosity:.4f} "
                         f"(built in {cached.pack_s:.1f} s)")
    seated, ctx.packing_s = phases.seat(ctx.system)
    return seated


def _seat_done(ctx: RunContext, seated: Seated) -> str:
    friction = "" if seated.compaction_friction is None else f", compaction friction {seated.compaction_friction:.3f}"
    line = (f"seat: {seated.dem_steps} steps, porosity {seated.porosity:.4f}{friction}, "
            f"packing {ctx.packing_s:.1f} s + seating {seated.wall_s:.1f} s")
    if (seated.compaction_friction or 0.0) > packing.LOOSE_COMPACTION_FRICTION:
        line += (f"\nwarning: compaction friction {seated.compaction_friction:.3f} > "
                 f"{packing.LOOSE_COMPACTION_FRICTION}: a loose packing; such packings collapsed by sliding "
                 "under the water (docs/validation.md): lower packing.porosity_target "
                 "or packing.compaction_friction")
    return line


def _calibrate_done(ctx: RunContext, c: Calibration) -> str:
    return (f"calibrate: m_v = {c.m_v_m2_n * 1e6:.5f} m2/MN, C_s = {c.c_s_m2_n * 1e6:.5f} m2/MN, "
            f"B = {c.b_value:.5f} (1D {c.b_value_1d:.5f})")


def _undrained_done(ctx: RunContext, u: Undrained) -> str:
    if ctx.scene.water.model == "pressure":
        return (f"undrained: the field's pressures {np.array2string(np.asarray(u.layer_u_pa) / u.increment_pa, precision=5)}"
                f" of the increment (B, 1D: {ctx.records['calibrated'].b_value_1d:.5f}) in {u.iterations} trials")
    return (f"undrained: K_w = {u.k_w_undrained_n_m:.4g} N/m ({u.k_w_undrained_n_m / ctx.system.stiffness.ball_n_m:.1f} "
            f"K_ball), u/increment = {u.u_measured_pa / u.increment_pa:.5f} in {u.iterations} iterations")


def _stage(index: int, time_s: float, ctx: RunContext) -> Stage:
    previous = ctx.records.get(f"stage_{index - 1:03d}")
    dump = ctx.run.dump_path(index) if ctx.scene.output.dump else None
    und = ctx.records["undrained"]
    if ctx.scene.dissipation.mode == "darcy":
        return phases.darcy_stage(ctx.system, index, time_s, und, ctx.records["calibrated"], previous, dump)
    if ctx.scene.water.model == "pressure":
        return phases.field_stage(ctx.system, index, time_s, und, previous, dump)
    return phases.dissipate_stage(ctx.system, index, time_s, und, previous, dump)


def _stage_done(ctx: RunContext, stage: Stage) -> str:
    if stage.mode == "darcy":
        worst = max(abs(l.u_ratio - l.u_target_ratio) for l in stage.layers)
        terz = "" if np.isnan(stage.U_terzaghi) else f" (Terzaghi {stage.U_terzaghi:.4f}, layers within {worst:.4f} u0)"
        return (f"stage {stage.stage}: t = {stage.time_s:g} s, U = {stage.U_dem:.4f}{terz}, {stage.iterations} "
                f"equilibrations, water balance {stage.layers[0].stop}")
    if stage.water_model == "pressure":
        return (f"stage {stage.stage}: T_v = {stage.time_factor:.4f}, U = {stage.U_dem:.4f} (Terzaghi "
                f"{stage.U_terzaghi:.4f}), the field prescribed, {stage.dem_steps} steps")
    worst = max((abs(l.u_ratio - l.u_target_ratio) / l.u_target_ratio for l in stage.layers
                 if l.stop != "floor"), default=0.0)
    flags = sum(l.stop == "best_attainable" for l in stage.layers)
    floors = sum(l.stop == "floor" for l in stage.layers)
    return (f"stage {stage.stage}: T_v = {stage.time_factor:.4f}, U = {stage.U_dem:.4f} "
            f"(Terzaghi {stage.U_terzaghi:.4f}), {stage.iterations} equilibrations, "
            f"worst layer {100 * worst:.2f} %"
            f"{f', {floors} at the floor' if floors else ''}"
            f"{f', {flags} best_attainable' if flags else ''}")


def phase_table(scene: Scene) -> list[Phase]:
    table = [
        Phase("seated", Seated, _seat, _seat_done, "seat"),
        Phase("calibrated", Calibration, lambda c: phases.calibrate(c.system, c.records["seated"]),
              _calibrate_done, "calibrate"),
        Phase("undrained", Undrained,
              lambda c: (phases.undrained if scene.water.model == "springs" else phases.undrained_field)(
                  c.system, c.records["seated"], c.records["calibrated"]),
              _undrained_done, "undrained"),
    ]
    if scene.load.schedule_pa is not None:  # an incremental oedometer test (porewater.oedometer)
        from . import oedometer

        return table[:2] + [Phase(*spec) for spec in oedometer.phase_specs(scene)]
    for index, time_s in enumerate(scene.dissipation.times_s, start=1):
        table.append(Phase(f"stage_{index:03d}", Stage, partial(_stage, index, time_s), _stage_done,
                           f"stage {index}", stage=True))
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
    try:
        system = OedometerSystem(scene, run.state, run.log_file)
        progress = Progress(system.is_root)
        if system.is_root:
            run.prepare(scene, resume, force)
        ctx = RunContext(scene, system, run, progress)
        table = phase_table(scene)
        resuming = resume
        for phase in table:
            if phase.stage and phase.name == "stage_001":
                done = 0
                while resuming and done < len(table) - 3 and (run.state / f"{table[3 + done].name}.json").exists():
                    done += 1
                progress.stages(len(table) - 3, done)
            record = run.record(phase.name, phase.record) if resuming else None
            if record is None:
                resuming = False  # every later phase starts from this one's new state
                record = phase.compute(ctx)
                if system.is_root:
                    run.save(phase.name, record)
                ctx.records[phase.name] = record
                (progress.advance if phase.stage else progress.phase)(phase.done(ctx, record))
            else:
                ctx.records[phase.name] = record
                if not phase.stage:
                    progress.phase(f"{phase.label}: resumed from its checkpoint")
        schedule = scene.load.schedule_pa is not None
        if not schedule:
            progress.phase(f"dissipate: {len(ctx.stages())} stages")
        progress.close()

        summary = None
        if system.is_root:
            if schedule:
                from .oedometer_report import done_line as schedule_done, write_report as schedule_report

                summary = schedule_report(ctx, time.perf_counter() - t_start)
                progress.log(schedule_done(summary))
            else:
                summary = write_report(ctx, time.perf_counter() - t_start)
                progress.log(done_line(summary))
        system.barrier()
        return summary
    finally:
        if system is not None:
            system.close()


def done_line(summary: dict) -> str:
    parts = []
    if summary["settlement_rms_error"] is not None:
        parts.append(f"settlement error rms {100 * summary['settlement_rms_error']:.3f} %, max "
                     f"{100 * summary['settlement_max_error']:.3f} % of s_f (Terzaghi)")
    if "settlement_fv_max_error" in summary:
        parts.append(f"{100 * summary['settlement_fv_max_error']:.3f} % from the finite-volume solution, mass "
                     f"balance {summary['mass_balance_error']:.1e}")
    return f"done: {'; '.join(parts)}; {summary['dem_steps_total']} DEM steps, wall {summary['wall_s_total']:.1f} s"
