"""Runs a scene through its phases with checkpoints, resume and the final report."""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd

from postproc import report
from postproc.chain import row_layers

from .phases import Oedometer
from .records import Calibration, Layer, Seated, Stage, Undrained
from .scene import Scene


class RunExistsError(RuntimeError):
    pass


PACKING_PROTOCOL = 3  # raise when the packing generator changes: old cached packings are then not reused
# the packing equilibrates to its own criterion (phases.PACK_*), so these knobs do not shape it
_DEM_NOT_IN_PACKING = ("unbalanced_ratio", "servo_tolerance", "max_steps", "local_damping")
# measured on 600 spheres: 0.052 kept its skeleton, 0.08 began to slide, 0.112 collapsed (README)
LOOSE_COMPACTION_FRICTION = 0.06


def packing_cache(scene: Scene) -> Path | None:
    """Where a random packing (before the seat phase) is kept, keyed by everything that shapes it."""
    if scene.packing.kind != "random":
        return None
    key = json.dumps({"protocol": PACKING_PROTOCOL, "packing": scene.packing.model_dump(), "contact": scene.contact.model_dump(),
                      "seating_stress_pa": scene.load.seating_stress_pa, "gravity": scene.load.gravity_m_s2,
                      "dem": scene.dem.model_dump(exclude=set(_DEM_NOT_IN_PACKING))}, sort_keys=True)
    root = Path(os.environ.get("POREWATER_CACHE", Path(__file__).resolve().parent.parent / "runs" / ".packings"))
    return root / hashlib.sha1(key.encode()).hexdigest()[:16]


def _copy_packed(src: Path, dst: Path) -> None:
    """The packed checkpoint (restart and record), between a run's state and the cache."""
    dst.mkdir(parents=True, exist_ok=True)
    for name in ("packed.restart", "packed.json"):
        shutil.copyfile(src / name, dst / name)


class Progress:
    """tqdm bars on a terminal (one for the phases, one for the stages), plain log lines
    otherwise; silent off rank 0."""

    PHASES = 4  # seat (with pack), calibrate, undrained, dissipate

    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.tty = enabled and sys.stderr.isatty()
        self.phase_bar = self.bar = None
        if self.tty:
            from tqdm import tqdm

            self.phase_bar = tqdm(total=self.PHASES, desc="phases", unit="phase", file=sys.stderr, position=0)

    def log(self, text: str) -> None:
        if not self.enabled:
            return
        if self.phase_bar is not None:
            self.phase_bar.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr, flush=True)

    def phase(self, text: str) -> None:
        """A phase is done (or found done on resume)."""
        self.log(text)
        if self.phase_bar is not None:
            self.phase_bar.update(1)

    def stages(self, total: int, done: int) -> None:
        if self.tty:
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=done, desc="dissipate", unit="stage", file=sys.stderr,
                            position=1, leave=False)

    def advance(self, text: str) -> None:
        self.log(text)
        if self.bar is not None:
            self.bar.update(1)

    def close(self) -> None:
        for bar in (self.bar, self.phase_bar):
            if bar is not None:
                bar.close()
        self.bar = self.phase_bar = None


def _load_record(state: Path, name: str):
    path = state / f"{name}.json"
    return json.loads(path.read_text()) if path.exists() else None


def _prepare(out: Path, scene: Scene, resume: bool, force: bool) -> None:
    finished = (out / "summary.json").exists()
    started = (out / "state").exists()
    if force:
        for name in ("state", "dumps"):
            shutil.rmtree(out / name, ignore_errors=True)
        for name in ("summary.json", "stages.csv", "layers.csv", "calibration.json", "scene.json",
                     "settlement.png", "pore_pressure.png"):
            (out / name).unlink(missing_ok=True)
    elif finished:
        raise RunExistsError(f"{out} holds a finished run: choose another --out or pass --force")
    elif started and not resume:
        raise RunExistsError(f"{out} holds an unfinished run: pass --resume to continue it or --force to restart")
    elif resume and started and not _same_scene(out, scene):
        raise RunExistsError(f"--resume: the scene differs from the one {out} was started with")


def _scene_data(scene: Scene) -> dict:
    """The scene as resolved, as plain JSON data (what scene.json holds)."""
    return json.loads(scene.model_dump_json())


def _same_scene(out: Path, scene: Scene) -> bool:
    stored = out / "scene.json"
    return stored.exists() and json.loads(stored.read_text()) == _scene_data(scene)


def run_scene(scene: Scene, out: Path, resume: bool = False, force: bool = False) -> dict:
    out = Path(out)
    # --force starts afresh: rank 0 clears the folder while the other ranks would still
    # see its old checkpoints and take another path through the phases (a deadlock)
    resume = resume and not force
    if resume and (out / "summary.json").exists():
        if not _same_scene(out, scene):
            raise RunExistsError(f"--resume: the scene differs from the one {out} was run with")
        if os.environ.get("PMI_RANK", "0") == "0":  # before LAMMPS starts: the rank from MPICH's launcher
            print(f"{out} holds this run, finished: nothing to do (--force reruns it)", file=sys.stderr)
        return json.loads((out / "summary.json").read_text())
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    oed = None
    try:
        oed = Oedometer(scene, out)
        progress = Progress(oed.is_root)
        if oed.is_root:
            _prepare(out, scene, resume, force)
            report.write_json(out / "scene.json", _scene_data(scene))
        state = out / "state"

        seated = _load_record(state, "seated") if resume else None
        packing_s = 0.0  # spent packing in this process
        cache = packing_cache(scene)
        if seated is None:
            packed = None
            if cache is not None and (cache / "packed.restart").exists():
                if oed.is_root:
                    _copy_packed(cache, state)
                packed = Seated(**_load_record(cache, "packed")["record"])
                progress.log(f"pack: cached packing {cache.name}, porosity {packed.porosity:.4f} "
                             f"(built in {packed.pack_s:.1f} s)")
            else:
                progress.log(f"pack: {scene.packing.kind}, {scene.n_particles} particles")
                packing_s = oed.pack()
                if cache is not None:  # a random packing: kept for every run that shares it
                    packed = oed.packed_record(packing_s)
                    oed.checkpoint("packed", asdict(packed))
                    if oed.is_root:
                        _copy_packed(state, cache)
            if packed is not None:  # fresh and cached runs seat the same restored state
                oed.restore("packed")  # LAMMPS reads a restart on rank 0 only: no race with the copy
            seated = oed.seat()
            if packed is not None:
                seated.pack_s = packed.pack_s
                seated.compaction_friction, seated.packing_trials = packed.compaction_friction, packed.packing_trials
            oed.checkpoint("seated", asdict(seated))
            friction = "" if seated.compaction_friction is None else f", compaction friction {seated.compaction_friction:.3f}"
            progress.phase(f"seat: {seated.dem_steps} steps, porosity {seated.porosity:.4f}{friction}, "
                           f"packing {packing_s:.1f} s + seating {seated.wall_s:.1f} s")
            if (seated.compaction_friction or 0.0) > LOOSE_COMPACTION_FRICTION:
                progress.log(f"warning: compaction friction {seated.compaction_friction:.3f} > "
                             f"{LOOSE_COMPACTION_FRICTION}: a loose packing; such packings collapsed by sliding "
                             "under the water (README, 'Resolution'): lower packing.porosity_target "
                             "or packing.compaction_friction")
        else:
            seated = Seated(**seated["record"])
            progress.phase("seat: resumed from its checkpoint")

        calibration = _load_record(state, "calibration") if resume else None
        if calibration is None:
            calibration = oed.calibrate(seated)
            progress.phase(f"calibrate: m_v = {calibration.m_v_m2_n * 1e6:.5f} m2/MN, C_s = "
                         f"{calibration.c_s_m2_n * 1e6:.5f} m2/MN, B = {calibration.b_value:.5f} "
                         f"(1D {calibration.b_value_1d:.5f})")
        else:
            calibration = Calibration(**calibration)
            progress.phase("calibrate: resumed from its checkpoint")

        undrained = _load_record(state, "undrained") if resume else None
        resumed = undrained is not None  # the engine does not hold the wet state
        if undrained is None:
            undrained = oed.undrained(seated, calibration)
            progress.phase(f"undrained: K_w = {undrained.k_w_undrained_n_m:.4g} N/m "
                         f"({undrained.k_w_undrained_n_m / oed.k_ball:.1f} K_ball), u/increment = "
                         f"{undrained.u_measured_pa / undrained.increment_pa:.5f} in {undrained.iterations} iterations")
        else:
            undrained = Undrained(**undrained["record"])
            progress.phase("undrained: resumed from its checkpoint")

        stages: list[Stage] = []
        times = scene.dissipation.times_s
        while resume and len(stages) < len(times):
            rec = _load_record(state, f"stage_{len(stages) + 1:03d}")
            if rec is None:
                break
            data = rec["record"]
            data["layers"] = [Layer(**l) for l in data["layers"]]
            stages.append(Stage(**data))
        # Every stage starts from the restart of the one before, read back even when the
        # engine still holds that state: a resumed run then repeats an uninterrupted one exactly.
        if len(stages) < len(times):
            name = f"stage_{len(stages):03d}" if stages else "undrained"
            if resumed:  # written by an earlier process; now, only rank 0 may have it yet
                meta = _load_record(state, name)
                oed.water_active, oed.k_w_max = meta["water_active"], meta["k_w_max"]
            oed.restore(name)
        progress.stages(len(times), len(stages))
        for index in range(len(stages) + 1, len(times) + 1):
            stage = oed.dissipate_stage(index, times[index - 1], undrained, calibration,
                                        stages[-1] if stages else None)
            stages.append(stage)
            if index < len(times):
                oed.restore(f"stage_{index:03d}")  # only rank 0 reads it: no race with its rename
            worst = max((abs(l.u_ratio - l.u_target_ratio) / l.u_target_ratio for l in stage.layers
                         if l.stop != "floor"), default=0.0)
            flags = sum(l.stop == "best_attainable" for l in stage.layers)
            floors = sum(l.stop == "floor" for l in stage.layers)
            progress.advance(f"stage {index}: T_v = {stage.time_factor:.4f}, U = {stage.U_dem:.4f} "
                             f"(Terzaghi {stage.U_terzaghi:.4f}), {stage.iterations} equilibrations, "
                             f"worst layer {100 * worst:.2f} %"
                             f"{f', {floors} at the floor' if floors else ''}"
                             f"{f', {flags} best_attainable' if flags else ''}")
        progress.phase(f"dissipate: {len(stages)} stages")
        progress.close()

        summary = None
        if oed.is_root:
            summary = _report(oed, scene, out, seated, calibration, undrained, stages,
                              time.perf_counter() - t_start, packing_s)
            progress.log(f"done: settlement error rms {100 * summary['settlement_rms_error']:.3f} %, max "
                         f"{100 * summary['settlement_max_error']:.3f} % of s_f; wall {summary['wall_s_total']:.1f} s")
        oed.engine.barrier()
        return summary
    finally:
        if oed is not None:
            oed.engine.close()


def _report(oed: Oedometer, scene: Scene, out: Path, seated: Seated, calibration: Calibration,
            undrained: Undrained, stages: list[Stage], wall_s: float, packing_s: float) -> dict:
    stage_rows = pd.DataFrame([s.row() for s in stages])
    layer_rows = pd.DataFrame([asdict(l) for s in stages for l in s.layers])
    s_final = calibration.m_v_m2_n * undrained.u_initial_pa * undrained.height_m
    extra = {}
    chain = oed.chain()
    if chain is not None:
        _chain_columns(oed, chain, undrained, stage_rows, layer_rows)
        extra["chain_u_max_error"] = float((layer_rows["u_ratio"] - layer_rows["u_chain_ratio"]).abs().max())
        extra["chain_settlement_max_error"] = float(
            ((stage_rows["settlement_m"] - stage_rows["settlement_chain_m"]).abs() / s_final).max())
    calib = {**asdict(calibration), "k_w_undrained_n_m": undrained.k_w_undrained_n_m,
             "u_initial_pa": undrained.u_initial_pa, "u_undrained_pa": undrained.u_measured_pa,
             "c_v_m2_s": undrained.c_v_m2_s, "height_m": undrained.height_m,
             "seated_porosity": seated.porosity, "scene": _scene_data(scene)}
    mv_cf = calibration.m_v_closed_form_m2_n
    steps = (seated.dem_steps + calibration.dem_steps + undrained.dem_steps + int(stage_rows["dem_steps"].sum()))
    summary = report.summarize(stage_rows, layer_rows, s_final, {
        "undrained_b_error": abs(undrained.u_measured_pa / undrained.increment_pa - calibration.b_target)
        / calibration.b_target,
        "m_v_error": abs(calibration.m_v_m2_n - mv_cf) / mv_cf if mv_cf else None,
        "wall_s_total": wall_s,
        "wall_s_packing": packing_s,  # 0 when the packing came from the cache or a checkpoint
        "wall_s_calibration": calibration.wall_s,
        "wall_s_undrained": undrained.wall_s,
        "wall_s_dissipation": float(stage_rows["wall_s"].sum()),
        "packing_built_s": seated.pack_s,  # when the packing was first built
        "dem_steps_total": steps,
        "n_particles": scene.n_particles,
        "mpi_ranks": oed.engine.nprocs,
        **extra,
    })
    report.write_outputs(out, calib, stage_rows, layer_rows, summary)
    return summary


def _chain_columns(oed, chain, undrained: Undrained, stage_rows: pd.DataFrame, layer_rows: pd.DataFrame):
    """The lattice's closed form for the K_w each stage used (METHOD.md section 3)."""
    nx, ny, nz = oed.scene.packing.lattice
    w = undrained.walls_m
    column_area = (w[1] - w[0]) * (w[3] - w[2]) / (nx * ny)
    force = undrained.increment_pa * column_area
    rows_layer = row_layers(nz, oed.scene.dissipation.layers)
    kw0 = np.full(nz, undrained.k_w_undrained_n_m)
    u0 = chain.layer_pore_pressure(kw0, force, rows_layer)
    settle, ratios = [], []
    for stage, group in layer_rows.groupby("stage", sort=True):
        kw_rows = group.sort_values("layer")["k_w_n_m"].to_numpy()[rows_layer - 1]
        ratios.extend(chain.layer_pore_pressure(kw_rows, force, rows_layer) / u0)
        settle.append(chain.settlement(kw_rows, kw0, force))
    layer_rows["u_chain_ratio"] = ratios
    stage_rows["settlement_chain_m"] = settle
