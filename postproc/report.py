"""The report: a run's outputs from its records alone (porewater.rundir.RunData: the scene, every
phase's record and the run's info), with the independent references beside the DEM: Terzaghi
(Eqs 40-44) where a uniform permeability allows it, the lattice's spring-chain closed form, and
in darcy mode the finite-volume solution of the same layers, theta and times. `run.py report
RUN_DIR` re-makes it offline, the same files as the run wrote.

calibration.json, stages.csv, layers.csv (every step's stages, a step column), summary.json
(last: its presence marks a finished run) and the figures; an oedometer test's per-step tables
and figures too (postproc.steps_report). matplotlib is imported only where a figure is drawn."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from porewater.contacts import chain_model
from porewater.protocol import CALIBRATED, SEATED, protocol
from porewater.rundir import scene_data

from . import finite_volume as fv
from . import geometry
from .chain import row_layers
from .files import write_csv, write_json

# columns that only some modes fill: left out of the CSVs where every row is empty
OPTIONAL_STAGE_COLUMNS = ("drained_volume_m3", "balance_residual_m3", "p_center_pa")
OPTIONAL_LAYER_COLUMNS = ("volume_m3", "drained_volume_m3", "u_vertical_pa")


def write_report(data) -> dict:
    """Every output of a run whose phases are done; returns the summary."""
    steps = protocol(data.scene)
    if data.scene.shear is not None:  # a triaxial test
        from .shear_report import write_shear_report

        return write_shear_report(data, steps)
    if steps[0].drained_end:  # an oedometer test (layers or the grid)
        from .steps_report import write_schedule_report

        return write_schedule_report(data, steps)
    if data.scene.fluid.grid:  # the grid's field (docs/method.md s.12)
        from .field_report import write_grid_report

        return write_grid_report(data, steps[0])
    return write_load_report(data, steps[0])


def write_load_report(data, step) -> dict:
    """The paper's consolidation (one step): calibration.json, stages.csv, layers.csv,
    summary.json and the plots."""
    scene, r = data.scene, data.records
    seated, calibration, undrained = r[SEATED], r[CALIBRATED], r[step.undrained]
    stage_rows, layer_rows = data.tables([step])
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
        residual = balance_solver_residual(r[step.stage(step.stages)], undrained, s_final)
        extra["balance_solver_residual"] = residual
        extra["mass_balance_error"] = residual  # deprecated: the solver's own residual, not a check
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
    dem_steps = seated.dem_steps + calibration.dem_steps + undrained.dem_steps + int(stage_rows["dem_steps"].sum())
    info = data.info
    summary = summarize(stage_rows, layer_rows, s_final, scene.dissipation.absolute_floor, {
        "undrained_b_error": abs(undrained.u_measured_pa / undrained.increment_pa - calibration.b_target)
        / calibration.b_target,
        "m_v_error": abs(calibration.m_v_m2_n - mv_cf) / mv_cf if mv_cf else None,
        "wall_s_total": info.wall_s_total,
        "wall_s_packing": info.wall_s_packing,  # 0 when the packing came from the cache or a checkpoint
        "wall_s_calibration": calibration.wall_s,
        "wall_s_undrained": undrained.wall_s,
        "wall_s_dissipation": float(stage_rows["wall_s"].sum()),
        "packing_built_s": seated.pack_s,  # when the packing was first built
        "dem_steps_total": dem_steps,
        "n_particles": scene.n_particles,
        "mpi_ranks": info.mpi_ranks,
        "mode": scene.dissipation.mode,
        "water_model": scene.water.model,
        "drainage": scene.fluid.drainage,
        "steps": 1,
        **extra,
    })
    write_outputs(data.root, calib, stage_rows, layer_rows, summary)
    return summary


def summarize(stages: pd.DataFrame, layers: pd.DataFrame, s_final_m: float, floor: float, extra: dict) -> dict:
    """Settlement errors against Terzaghi (fractions of s_f; None where Terzaghi does not apply,
    a layered soil) and the layers' pore pressures against their Terzaghi values: absolute, in
    units of u0, and relative only where the target is above the floor (a relative error on a
    target near zero informs no one)."""
    err = (stages["settlement_m"] - stages["settlement_terzaghi_m"]).abs() / s_final_m
    has_terzaghi = bool(err.notna().all())
    late = stages["time_factor"] >= 0.2
    abs_err = (layers["u_ratio"] - layers["u_target_ratio"]).abs()
    layer_err = abs_err / layers["u_target_ratio"]
    above_floor = layers["u_target_ratio"] > floor
    by_tolerance = layers["stop"] == "tolerance"
    by_floor = layers["stop"] == "floor"

    def largest(values):
        values = values.dropna()
        return float(values.max()) if len(values) else None

    return {
        "settlement_rms_error": float(np.sqrt(np.mean(err**2))) if has_terzaghi else None,
        "settlement_max_error": float(err.max()) if has_terzaghi else None,
        "settlement_max_error_tv_ge_0_2": largest(err[late]) if has_terzaghi else None,
        "layer_u_max_abs_error": largest(abs_err),
        "layer_u_max_rel_error_above_floor": largest(layer_err[above_floor]),
        "layer_u_max_error": largest(layer_err),  # deprecated (docs/outputs): relative even on targets near 0
        "layer_u_max_error_tolerance": largest(layer_err[by_tolerance]),
        "layer_u_max_abs_error_floor": largest(abs_err[by_floor]),
        "layers_best_attainable": int((layers["stop"] == "best_attainable").sum()),
        "layers_total": int(len(layers)),
        "s_final_m": s_final_m,
        **extra,
    }


def write_outputs(out: Path, calibration: dict, stages: pd.DataFrame, layers: pd.DataFrame, summary: dict) -> None:
    from . import plots  # matplotlib only where a figure is drawn

    out = Path(out)
    write_json(out / "calibration.json", calibration)
    write_csv(out / "stages.csv", stages)
    write_csv(out / "layers.csv", layers)
    plots.settlement(stages, calibration, summary["s_final_m"], out / "settlement.png")
    plots.layer_pore_pressure(layers, calibration, out / "pore_pressure.png")
    plots.isochrones(layers, calibration, out / "isochrones.png")
    write_json(out / "summary.json", summary)  # last: its presence marks a finished run


def _storage(scene, calibration, undrained) -> tuple[np.ndarray, np.ndarray, fv.Column]:
    """The finite-volume model of the run's layers: S from the lattice's spring chain (a
    consistent, tridiagonal storage); for another sample diag(m_v,L V_L) from the per-layer
    calibration, all layers loaded together (a storage measured one layer at a time is not
    linear on a random skeleton: docs/validation.md); W = n V C_w; the column at the undrained
    state."""
    volumes = np.asarray(undrained.layer_volume_m3)
    area = geometry.base_area(undrained.walls_m)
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


def fv_undrained(scene, calibration, undrained) -> np.ndarray:
    """The finite-volume model's own undrained pressures for the run's increment."""
    storage, water, _ = _storage(scene, calibration, undrained)
    return fv.undrained_pressure(storage, water, scene.load.stress_increment_pa)


def finite_volume_reference(scene, calibration, undrained, times_s) -> fv.Result:
    """The finite-volume solution of the same discretisation (layers, theta, times), from its
    own undrained state: the independent check of darcy mode."""
    storage, water, column = _storage(scene, calibration, undrained)
    u0 = fv.undrained_pressure(storage, water, scene.load.stress_increment_pa)
    return fv.solve(storage, water, column, u0, times_s, scene.dissipation.theta)


def balance_solver_residual(last_stage, undrained, s_final_m: float) -> float:
    """|net drained volume - (pore-volume decrease - the water's compression)| / (s_f A) left at
    the run's end: what the balance solver carries from step to step (docs/method.md s.8), below
    its own tolerance by its stopping rule. A convergence figure, not a validation: the
    finite-volume reference is the check."""
    area = geometry.base_area(undrained.walls_m)
    return abs(float(np.sum(last_stage.model["carried_m3"]))) / (s_final_m * area)


def _chain_columns(scene, chain, undrained, stage_rows: pd.DataFrame, layer_rows: pd.DataFrame):
    """The lattice's closed form for the K_w each stage used (docs/method.md s.3)."""
    nx, ny, nz = scene.packing.lattice
    column_area = geometry.base_area(undrained.walls_m) / (nx * ny)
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


def done_line(summary: dict) -> str:
    """The run's last progress line."""
    parts = []
    if summary.get("mode") in ("monotonic", "cyclic"):
        parts.append(f"{summary['mode']} {summary['drainage']} shear to axial strain {summary['axial_strain_end']:.4f}"
                     f" ({summary['ended'] or 'not ended'}), B {summary['b_value']:.4f}")
        for name in ("q_peak_pa", "m_critical", "n_liq"):
            if summary.get(name) is not None:
                parts.append(f"{name} {summary[name]:.4g}")
    elif summary.get("mode") == "schedule":
        parts.append(f"{summary['steps']} steps: m_v " + ", ".join(f"{v * 1e6:.4g}" for v in summary["m_v_m2_n"])
                     + " m2/MN")
        for name in ("casagrande", "taylor"):
            ratios = np.array(summary[f"c_v_{name}_m2_s"]) / np.array(summary["c_v_input_m2_s"])
            parts.append(f"c_v {name} / input " + ", ".join(f"{r:.3f}" for r in ratios))
    else:
        if summary["settlement_rms_error"] is not None:
            parts.append(f"settlement error rms {100 * summary['settlement_rms_error']:.3f} %, max "
                         f"{100 * summary['settlement_max_error']:.3f} % of s_f (Terzaghi)")
        if "settlement_fv_max_error" in summary:
            parts.append(f"{100 * summary['settlement_fv_max_error']:.3f} % from the finite-volume solution, balance "
                         f"solver residual {summary['balance_solver_residual']:.1e}")
    return f"done: {'; '.join(parts)}; {summary['dem_steps_total']} DEM steps, wall {summary['wall_s_total']:.1f} s"
