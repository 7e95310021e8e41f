"""The report step: a finished run's outputs from its records (rank 0), with the independent
references beside the DEM: Terzaghi (Eqs 40-44) where a uniform permeability allows it, the
lattice's spring-chain closed form, and in darcy mode the finite-volume solution of the same
layers, theta and times (postproc.finite_volume)."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from postproc import finite_volume as fv
from postproc import report as report_files
from postproc.chain import row_layers

from .records import Calibration, Undrained
from .rundir import scene_data
from .scene import Scene
from .system import chain_model

if TYPE_CHECKING:
    from .pipeline import RunContext

# columns that only some modes fill: left out of the CSVs where every row is empty
OPTIONAL_STAGE_COLUMNS = ("drained_volume_m3", "balance_residual_m3")
OPTIONAL_LAYER_COLUMNS = ("volume_m3", "drained_volume_m3", "u_vertical_pa")


def write_report(ctx: "RunContext", wall_s: float) -> dict:
    """calibration.json, stages.csv, layers.csv, summary.json and the plots."""
    scene, r = ctx.scene, ctx.records
    seated, calibration, undrained = r["seated"], r["calibrated"], r["undrained"]
    stages = ctx.stages()
    stage_rows = pd.DataFrame([s.row() for s in stages])
    layer_rows = pd.DataFrame([l.to_dict() for s in stages for l in s.layers])
    s_final = undrained.s_final_m
    extra = {}
    chain = chain_model(scene)
    if chain is not None and scene.water.model == "springs":
        _chain_columns(scene, chain, undrained, stage_rows, layer_rows)
        extra["chain_u_max_error"] = float((layer_rows["u_ratio"] - layer_rows["u_chain_ratio"]).abs().max())
        extra["chain_settlement_max_error"] = float(
            ((stage_rows["settlement_m"] - stage_rows["settlement_chain_m"]).abs() / s_final).max())
    if scene.dissipation.mode == "darcy":
        ref = finite_volume_reference(scene, calibration, undrained, stage_rows["time_s"].to_numpy())
        stage_rows["settlement_fv_m"] = ref.settlement_m
        layer_rows["u_fv_ratio"] = (ref.u_pa / fv_undrained(scene, calibration, undrained)).ravel()
        fv_err = np.abs(stage_rows["settlement_m"] - stage_rows["settlement_fv_m"]) / s_final
        extra["settlement_fv_max_error"] = float(fv_err.max())
        extra["settlement_fv_rms_error"] = float(np.sqrt(np.mean(fv_err**2)))
        extra["mass_balance_error"] = mass_balance_error(stages, undrained, s_final)
        extra["layers_stalled"] = int((layer_rows["stop"] == "stalled").sum())
    for frame, optional in ((stage_rows, OPTIONAL_STAGE_COLUMNS), (layer_rows, OPTIONAL_LAYER_COLUMNS)):
        empty = [c for c in optional if c in frame and frame[c].isna().all()]
        frame.drop(columns=empty, inplace=True)
    calib = {**calibration.to_dict(), "k_w_undrained_n_m": undrained.k_w_undrained_n_m,
             "u_initial_pa": undrained.u_initial_pa, "u_undrained_pa": undrained.u_measured_pa,
             "c_v_m2_s": undrained.c_v_m2_s, "height_m": undrained.height_m,
             "seated_porosity": seated.porosity, "layer_u_undrained_pa": undrained.layer_u_pa,
             "scene": scene_data(scene)}
    mv_cf = calibration.m_v_closed_form_m2_n
    steps = (seated.dem_steps + calibration.dem_steps + undrained.dem_steps + int(stage_rows["dem_steps"].sum()))
    summary = report_files.summarize(stage_rows, layer_rows, s_final, scene.dissipation.absolute_floor, {
        "undrained_b_error": abs(undrained.u_measured_pa / undrained.increment_pa - calibration.b_target)
        / calibration.b_target,
        "m_v_error": abs(calibration.m_v_m2_n - mv_cf) / mv_cf if mv_cf else None,
        "wall_s_total": wall_s,
        "wall_s_packing": ctx.packing_s,  # 0 when the packing came from the cache or a checkpoint
        "wall_s_calibration": calibration.wall_s,
        "wall_s_undrained": undrained.wall_s,
        "wall_s_dissipation": float(stage_rows["wall_s"].sum()),
        "packing_built_s": seated.pack_s,  # when the packing was first built
        "dem_steps_total": steps,
        "n_particles": scene.n_particles,
        "mpi_ranks": ctx.system.engine.nprocs,
        "mode": scene.dissipation.mode,
        "water_model": scene.water.model,
        "drainage": scene.fluid.drainage,
        **extra,
    })
    report_files.write_outputs(ctx.run.root, calib, stage_rows, layer_rows, summary)
    return summary


def _storage(scene: Scene, calibration: Calibration, undrained: Undrained) -> tuple[np.ndarray, np.ndarray, fv.Column]:
    """The finite-volume model of the run's layers: S from the lattice's spring chain (a
    consistent, tridiagonal storage) or, for a random packing, diag(m_v,L V_L) from the DEM's
    own per-layer calibration; W = n V C_w; the column at the undrained state."""
    volumes = np.asarray(undrained.layer_volume_m3)
    w = undrained.walls_m
    area = (w[1] - w[0]) * (w[3] - w[2])
    column = fv.Column(volumes / area, np.asarray(scene.permeability_layers()), area,
                       scene.fluid.water_unit_weight_n_m3, scene.fluid.drainage)
    chain = chain_model(scene)  # the lattice of linear springs; None for Hertz contacts
    if chain is not None:
        nx, ny, nz = scene.packing.lattice
        storage = fv.chain_storage(row_layers(nz, scene.dissipation.layers), chain.ball_ball_n_m, chain.ball_wall_n_m,
                                   area, nx * ny)
    else:
        storage = fv.diagonal_storage(calibration.m_v_layers_m2_n, volumes)
    water = fv.water_storage(calibration.porosity, volumes, scene.fluid.water_compressibility_m2_n)
    return storage, water, column


def fv_undrained(scene: Scene, calibration: Calibration, undrained: Undrained) -> np.ndarray:
    """The finite-volume model's own undrained pressures for the run's increment."""
    storage, water, _ = _storage(scene, calibration, undrained)
    return fv.undrained_pressure(storage, water, scene.load.stress_increment_pa)


def finite_volume_reference(scene: Scene, calibration: Calibration, undrained: Undrained, times_s) -> fv.Result:
    """The finite-volume solution of the same discretisation (layers, theta, times), from its
    own undrained state: the independent check of darcy mode."""
    storage, water, column = _storage(scene, calibration, undrained)
    u0 = fv.undrained_pressure(storage, water, scene.load.stress_increment_pa)
    return fv.solve(storage, water, column, u0, times_s, scene.dissipation.theta)


def mass_balance_error(stages, undrained: Undrained, s_final_m: float) -> float:
    """|net drained volume - (pore-volume decrease - the water's compression)| / (s_f A) over
    the whole run: the water balance's residual left at the end (each step carries the
    residual the earlier ones left, docs/method.md s.8); the field's undrained loading counts,
    the springs' (calibrated to B, not balanced) does not."""
    w = undrained.walls_m
    area = (w[1] - w[0]) * (w[3] - w[2])
    return abs(float(np.sum(stages[-1].model["carried_m3"]))) / (s_final_m * area)


def _chain_columns(scene: Scene, chain, undrained: Undrained, stage_rows: pd.DataFrame, layer_rows: pd.DataFrame):
    """The lattice's closed form for the K_w each stage used (docs/method.md s.3)."""
    nx, ny, nz = scene.packing.lattice
    w = undrained.walls_m
    column_area = (w[1] - w[0]) * (w[3] - w[2]) / (nx * ny)
    force = undrained.increment_pa * column_area
    rows_layer = row_layers(nz, scene.dissipation.layers)
    kw0 = np.full(nz, undrained.k_w_undrained_n_m)
    u0 = chain.layer_pore_pressure(kw0, force, rows_layer)
    settle, ratios = [], []
    for stage, group in layer_rows.groupby("stage", sort=True):
        kw_rows = group.sort_values("layer")["k_w_n_m"].to_numpy()[rows_layer - 1]
        ratios.extend(chain.layer_pore_pressure(kw_rows, force, rows_layer) / u0)
        settle.append(chain.settlement(kw_rows, kw0, force))
    layer_rows["u_chain_ratio"] = ratios
    stage_rows["settlement_chain_m"] = settle
