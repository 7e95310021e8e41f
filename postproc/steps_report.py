"""The report of an incremental oedometer test (docs/method.md s.10), from its records alone:

- steps.csv, one row per load step: step, sigma_v_pa, sigma_eff_v_pa, void_ratio, strain,
  m_v_m2_n, compression_index, c_v_input_m2_s, c_v_casagrande_m2_s, c_v_taylor_m2_s, t50_s,
  t90_s, dem_steps, wall_s;
- steps_check.csv: per step, what the fits are checked against: the step's c_v estimate, its
  undrained B, the finite-volume curve of the same layers and times and what the same
  constructions read off it, why a construction failed, the largest contact overlap;
- steps/step_NN.csv (time_s, settlement_m, settlement_fv_m) and steps/step_NN.png (the
  constructions), compression.png;
- stages.csv and layers.csv (every step's stages), calibration.json, summary.json (last)."""
from __future__ import annotations

import numpy as np
import pandas as pd

from porewater.contacts import chain_model, of_scene
from porewater.protocol import CALIBRATED, SEATED
from porewater.rundir import STEP_CURVES, scene_data

from . import finite_volume as fv
from . import geometry, terzaghi
from . import oedometer as oe
from .chain import row_layers
from .files import write_csv, write_json

STEP_COLUMNS = ["step", "sigma_v_pa", "sigma_eff_v_pa", "void_ratio", "strain", "m_v_m2_n", "compression_index",
                "c_v_input_m2_s", "c_v_casagrande_m2_s", "c_v_taylor_m2_s", "t50_s", "t90_s", "dem_steps", "wall_s"]


def _value(fit, name: str) -> float:
    return float("nan") if fit is None else float(getattr(fit, name))


def step_reference(scene, step, und, drained) -> fv.Result:
    """The finite-volume solution of the step's own discretisation (its layers at the undrained
    state, theta, times): on a lattice of linear springs the chain's consistent storage from the
    contact stiffnesses and the model's own undrained pressures; on other samples the DEM's
    measured secant storage of each layer over the consolidation, S_LL = (V_L,undrained -
    V_L,drained) / u_L,undrained, from the DEM's undrained pressures."""
    if scene.fluid.grid:  # the step's grid with its own secant m_v M (the measured consolidation over u0)
        from porewater.field import FieldModel

        from .field_references import same_discretisation

        secant = (und.height_m - drained.height_m) / (und.height_m * und.u_initial_pa)
        return same_discretisation(scene, FieldModel.of(scene), None, und, und.times_s, measured=False,
                                   m_v_m2_n=secant)
    area = geometry.base_area(und.walls_m)
    volumes = np.asarray(und.layer_volume_m3)
    column = fv.Column(volumes / area, np.asarray(scene.permeability_layers()), area, scene.fluid.water_unit_weight_n_m3,
                       step.drainage)
    water = fv.water_storage(und.porosity, volumes, scene.fluid.water_compressibility_m2_n)
    chain = chain_model(scene)
    if chain is not None:
        nx, ny, nz = scene.packing.lattice
        storage = fv.chain_storage(row_layers(nz, scene.dissipation.layers), chain.ball_ball_n_m, chain.ball_wall_n_m,
                                   area, nx * ny)
        u0 = fv.undrained_pressure(storage, water, und.sigma_to_pa - und.sigma_from_pa)
    else:
        u0 = np.asarray(und.layer_u_pa)
        storage = np.diag((volumes - np.asarray(drained.layer_volume_m3)) / u0)
    return fv.solve(storage, water, column, u0, und.times_s, scene.dissipation.theta)


def step_tables(data, steps) -> tuple[pd.DataFrame, pd.DataFrame, list[dict]]:
    """steps.csv's rows, steps_check.csv's rows and each step's curve and fits."""
    scene, records = data.scene, data.records
    grains = geometry.grain_volume(scene.packing.radii())
    _, _, height0 = oe.state_before(records[SEATED], None, grains)
    overlap_ref = getattr(of_scene(scene), "reference_overlap_m", float("nan"))
    rows, checks, curves = [], [], []
    for step in steps:
        k = step.index
        und, end = records[step.undrained], records[step.drained]
        stages = [records[step.stage(i)] for i in range(1, step.stages + 1)]
        e0, s0, _ = start = oe.state_before(records[SEATED], records[steps[k - 2].drained] if k > 1 else None, grains)
        m_v = oe.step_m_v(start, end)
        t = np.array([st.time_s for st in stages])
        settlement = np.array([st.settlement_m for st in stages])
        sign = 1.0 if step.loading else -1.0
        d = terzaghi.drainage_path(0.5 * (und.height_m + end.height_m), step.drainage)  # ASTM: mean height
        fits = oe.fit_step(t, settlement, d, sign)
        ref = step_reference(scene, step, und, end)
        ref_fits = oe.fit_step(t, ref.settlement_m, d, sign)
        consolidation = und.height_m - end.height_m
        rows.append({
            "step": k, "sigma_v_pa": end.sigma_v_pa, "sigma_eff_v_pa": end.sigma_eff_v_pa,
            "void_ratio": end.void_ratio, "strain": (height0 - end.height_m) / height0, "m_v_m2_n": m_v,
            "compression_index": oe.compression_index(e0, end.void_ratio, s0, end.sigma_eff_v_pa),
            "c_v_input_m2_s": scene.consolidation_coefficient(m_v),
            "c_v_casagrande_m2_s": _value(fits.casagrande, "c_v_m2_s"), "c_v_taylor_m2_s": _value(fits.taylor, "c_v_m2_s"),
            "t50_s": _value(fits.casagrande, "t50_s"), "t90_s": _value(fits.taylor, "t90_s"),
            "dem_steps": und.dem_steps + sum(st.dem_steps for st in stages) + end.dem_steps,
            "wall_s": und.wall_s + sum(st.wall_s for st in stages) + end.wall_s})
        checks.append({
            "step": k, "sigma_from_pa": und.sigma_from_pa, "sigma_to_pa": und.sigma_to_pa,
            "undrained_u_ratio": und.u_initial_pa / und.increment_pa, "m_v_tangent_m2_n": und.m_v_tangent_m2_n,
            "m_v_half_step_m2_n": und.m_v_estimate_m2_n,
            "c_v_estimate_m2_s": und.c_v_m2_s, "drainage_path_m": d, "consolidation_settlement_m": consolidation,
            "c_v_fv_casagrande_m2_s": _value(ref_fits.casagrande, "c_v_m2_s"),
            "c_v_fv_taylor_m2_s": _value(ref_fits.taylor, "c_v_m2_s"),
            "settlement_fv_max_error": float(np.max(np.abs(settlement - ref.settlement_m)) / abs(consolidation)),
            "balance_stalled": sum((st.model["stop"] if st.water_model == "grid" else st.layers[0].stop) == "stalled"
                                   for st in stages),
            "equilibrations": und.iterations + sum(st.iterations for st in stages),
            "rattlers_unbanded": und.rattlers, "max_overlap_m": end.max_overlap_m, "reference_overlap_m": overlap_ref,
            "casagrande_note": fits.casagrande_note, "taylor_note": fits.taylor_note})
        curves.append({"step": k, "time_s": t, "settlement_m": settlement, "settlement_fv_m": ref.settlement_m,
                       "sign": sign, "fits": fits, "und": und})
    return pd.DataFrame(rows, columns=STEP_COLUMNS), pd.DataFrame(checks), curves


def _write_grid_fields(scene, records, steps, out) -> None:
    """The grid's nodal pressures of every step: field.csv with a step column (stage 0 each step's
    undrained state) and field/step_KK/stage_NNN.vtk."""
    from porewater.field import FieldModel

    from . import field_references as refs

    model = FieldModel.of(scene)
    frames = []
    for step in steps:
        und = records[step.undrained]
        stages = [records[step.stage(i)] for i in range(1, step.stages + 1)]
        frame = refs.field_table(scene, model, und, stages, None)
        frame.insert(0, "step", step.index)
        frames.append(frame)
        refs.write_vtk(out / "field" / f"step_{step.index:02d}", scene, model, und, stages)
    write_csv(out / "field.csv", pd.concat(frames, ignore_index=True))


def write_schedule_report(data, steps) -> dict:
    from . import oedometer_plots  # matplotlib only where a figure is drawn

    scene, records, out = data.scene, data.records, data.root
    step_rows, checks, curves = step_tables(data, steps)
    grains = geometry.grain_volume(scene.packing.radii())
    e0, s0, h0 = oe.state_before(records[SEATED], None, grains)
    folder = out / STEP_CURVES
    folder.mkdir(parents=True, exist_ok=True)
    for c in curves:
        k, und = c["step"], c["und"]
        write_csv(folder / f"step_{k:02d}.csv", pd.DataFrame({"time_s": c["time_s"], "settlement_m": c["settlement_m"],
                                                              "settlement_fv_m": c["settlement_fv_m"]}))
        kind = "unloading" if c["sign"] < 0 else "loading"
        oedometer_plots.step_fits(c["time_s"], c["sign"] * c["settlement_m"], c["fits"].casagrande, c["fits"].taylor,
                                  f"step {k}: {und.sigma_from_pa / 1e3:g} -> {und.sigma_to_pa / 1e3:g} kPa ({kind})",
                                  folder / f"step_{k:02d}.png", c["sign"] * c["settlement_fv_m"], heave=c["sign"] < 0)
    oedometer_plots.compression([s0, *step_rows["sigma_eff_v_pa"]], [e0, *step_rows["void_ratio"]], out / "compression.png")

    stage_frame, layer_frame = data.tables(steps)
    calibration, seated = records[CALIBRATED], records[SEATED]
    calib = {**calibration.to_dict(), "seated_porosity": seated.porosity, "seated_void_ratio": e0,
             "seated_sigma_eff_v_pa": s0, "height_m": h0, "scene": scene_data(scene)}
    write_json(out / "calibration.json", calib)
    write_csv(out / "stages.csv", stage_frame)
    write_csv(out / "layers.csv", layer_frame)
    write_csv(out / "steps_check.csv", checks)
    write_csv(out / "steps.csv", step_rows)
    if scene.fluid.grid:
        _write_grid_fields(scene, records, steps, out)
    info = data.info
    summary = {
        "mode": "schedule", "steps": len(step_rows), "seated_void_ratio": e0, "seated_sigma_eff_v_pa": s0,
        "m_v_m2_n": step_rows["m_v_m2_n"].tolist(), "c_v_input_m2_s": step_rows["c_v_input_m2_s"].tolist(),
        "c_v_casagrande_m2_s": step_rows["c_v_casagrande_m2_s"].tolist(),
        "c_v_taylor_m2_s": step_rows["c_v_taylor_m2_s"].tolist(),
        "settlement_fv_max_error": float(checks["settlement_fv_max_error"].max()),
        "wall_s_total": info.wall_s_total, "wall_s_packing": info.wall_s_packing, "packing_built_s": seated.pack_s,
        "wall_s_calibration": calibration.wall_s, "wall_s_steps": float(step_rows["wall_s"].sum()),
        "dem_steps_total": int(seated.dem_steps + calibration.dem_steps + step_rows["dem_steps"].sum()),
        "n_particles": scene.n_particles, "mpi_ranks": info.mpi_ranks, "contact_law": scene.contact.law,
        "timestep_s": float(stage_frame["timestep_s"].iloc[-1]), "drainage": scene.fluid.drainage,
    }
    write_json(out / "summary.json", summary)  # last: its presence marks a finished run
    return summary
