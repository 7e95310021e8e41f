"""The report of a run on the grid's field (docs/method.md s.12), from its records alone:
calibration.json, stages.csv (with p_center_pa), field.csv (every stage's nodal pressures, with
the closed form's where the scene has one), field/stage_NNN.vtk (ParaView and OVITO open them),
summary.json and the figures, with the independent references beside the DEM:
- terzaghi: Eq 44 along the load axis, and the same grid's flow with the dry skeleton's storage
  (a 1D grid's, measured on the dry sample, or m_v M) as the same-discretisation reference;
- mandel: Cheng & Detournay's p(x, t) and the plates' settlement (postproc.mandel) with the
  calibration's E, nu and B;
- barron: equal-strain radial consolidation (postproc.barron) with the drain's grid radius."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from porewater.field import FieldModel, analytic
from porewater.protocol import CALIBRATED, SEATED
from porewater.rundir import scene_data

from . import field_references as refs
from .files import write_csv, write_json

SUMMARY_KEYS = ("settlement_rms_error", "settlement_max_error")


def write_grid_report(data, step) -> dict:
    scene, r = data.scene, data.records
    seated, calibration, und = r[SEATED], r[CALIBRATED], r[step.undrained]
    stages = [r[step.stage(i)] for i in range(1, step.stages + 1)]
    model = FieldModel.of(scene)
    rows = pd.DataFrame([s.row() for s in stages])
    kind = analytic(scene)
    extra: dict = {"analytic": kind}
    times = rows["time_s"].to_numpy()
    reference = refs.same_discretisation(scene, model, calibration, und, times)
    if reference is not None:
        rows["settlement_reference_m"] = reference.settlement_m
        rows["p_center_reference_pa"] = reference.p_center_pa
        err = np.abs(rows["settlement_m"] - rows["settlement_reference_m"]) / und.s_final_m
        extra.update(settlement_reference_max_error=float(err.max()),
                     settlement_reference_rms_error=float(np.sqrt(np.mean(err**2))), reference=reference.kind)
        if calibration.grid_storage_m3_pa:  # and the uniform dry m_v's, beside the measured storage's
            uniform = refs.same_discretisation(scene, model, calibration, und, times, measured=False)
            rows["settlement_reference_mv_m"] = uniform.settlement_m
            err = np.abs(rows["settlement_m"] - rows["settlement_reference_mv_m"]) / und.s_final_m
            extra.update(settlement_reference_mv_max_error=float(err.max()),
                         settlement_reference_mv_rms_error=float(np.sqrt(np.mean(err**2))),
                         storage_sum_over_m_v_v=float(np.sum(calibration.grid_storage_m3_pa)
                                                      / (calibration.m_v_m2_n * np.prod(np.diff(np.reshape(und.walls_m, (3, 2))))))
                         )
    closed = refs.closed_form(scene, model, calibration, und, rows["time_s"].to_numpy())
    if closed is not None:
        for name, values in closed.columns.items():
            rows[name] = values
        extra.update(closed.summary)
    s_final = closed.s_final_m if closed is not None and closed.s_final_m else und.s_final_m
    if closed is not None and kind == "mandel":
        extra.update(refs.mandel_checks(rows, und, closed, s_final))
    if closed is not None and kind == "barron":
        err = np.abs(rows["settlement_m"] - rows["settlement_barron_m"]) / und.s_final_m
        extra.update(settlement_barron_max_error=float(err.max()),
                     settlement_barron_rms_error=float(np.sqrt(np.mean(err**2))))
    err = np.abs(rows["settlement_m"] - rows["settlement_terzaghi_m"]) / und.s_final_m
    has_terzaghi = bool(err.notna().all())
    field_rows = refs.field_table(scene, model, und, stages, closed)
    calib = {**calibration.to_dict(), "u_initial_pa": und.u_initial_pa, "c_v_m2_s": und.c_v_m2_s,
             "height_m": und.height_m, "seated_porosity": seated.porosity, "p_center_undrained_pa": und.p_center_pa,
             "nodal_pressure_undrained_pa": und.nodal_pressure_pa, "scene": scene_data(scene)}
    dem_steps = seated.dem_steps + calibration.dem_steps + und.dem_steps + int(rows["dem_steps"].sum())
    info = data.info
    summary = {
        "settlement_rms_error": float(np.sqrt(np.mean(err**2))) if has_terzaghi else None,
        "settlement_max_error": float(err.max()) if has_terzaghi else None,
        "settlement_max_error_tv_ge_0_2": float(err[rows["time_factor"] >= 0.2].max()) if has_terzaghi else None,
        "s_final_m": und.s_final_m,
        "s_final_analytic_m": s_final,
        "u_initial_pa": und.u_initial_pa,
        "undrained_trials": und.iterations,
        "equilibria_per_step": [int(v) for v in rows["iterations"]],
        "equilibria_per_step_max": int(rows["iterations"].max()),
        "stages_stalled": int(sum(s.model["stop"] == "stalled" for s in stages)),
        "undrained_stop": und.model.get("stop"),
        "nodes": len(und.nodal_pressure_pa),
        "grid_cells": list(model.cells),
        "dem_steps_total": dem_steps,
        "dem_steps_stages": int(rows["dem_steps"].sum()),
        "wall_s_total": info.wall_s_total,
        "wall_s_packing": info.wall_s_packing,
        "wall_s_calibration": calibration.wall_s,
        "wall_s_undrained": und.wall_s,
        "wall_s_dissipation": float(rows["wall_s"].sum()),
        "n_particles": scene.n_particles,
        "mpi_ranks": info.mpi_ranks,
        "mode": scene.dissipation.mode,
        "water_model": "grid",
        "drained_faces": scene.fluid.drained(),
        "steps": 1,
        **extra,
    }
    out = Path(data.root)
    write_json(out / "calibration.json", calib)
    write_csv(out / "stages.csv", rows)
    write_csv(out / "field.csv", field_rows)
    refs.write_vtk(out / "field", scene, model, und, stages)
    from . import field_plots  # matplotlib only where a figure is drawn

    field_plots.centre_pressure(rows, und, kind, out / "centre_pressure.png")
    field_plots.profiles(field_rows, model, scene, out / "pressure_profiles.png")
    field_plots.settlement(rows, und, s_final, out / "settlement.png")
    write_json(out / "summary.json", summary)  # last: its presence marks a finished run
    return summary
