"""The report of an incremental oedometer test (porewater.oedometer, docs/method.md s.10),
from its records (rank 0):

- steps.csv, one row per load step: step, sigma_v_pa, sigma_eff_v_pa, void_ratio, strain,
  m_v_m2_n, compression_index, c_v_input_m2_s, c_v_casagrande_m2_s, c_v_taylor_m2_s, t50_s,
  t90_s, dem_steps, wall_s;
- steps_check.csv: per step, what the fits are checked against: the step's c_v estimate, its
  undrained B, the finite-volume curve of the same layers and times and what the same
  constructions read off it, why a construction failed, the largest contact overlap;
- steps/step_NN.csv (time_s, settlement_m, settlement_fv_m) and steps/step_NN.png (the
  constructions), compression.png;
- stages.csv and layers.csv (every step's stages, a step column first), calibration.json,
  summary.json (last: its presence marks a finished run)."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from postproc import finite_volume as fv
from postproc import oedometer_plots, terzaghi
from postproc.chain import row_layers
from postproc.report import write_csv, write_json

from . import oedometer as oe
from .phases import consolidation_coefficient
from .rundir import STEP_CURVES, scene_data
from .system import chain_model

if TYPE_CHECKING:
    from .pipeline import RunContext

STEP_COLUMNS = ["step", "sigma_v_pa", "sigma_eff_v_pa", "void_ratio", "strain", "m_v_m2_n", "compression_index",
                "c_v_input_m2_s", "c_v_casagrande_m2_s", "c_v_taylor_m2_s", "t50_s", "t90_s", "dem_steps", "wall_s"]


def _value(fit, name: str) -> float:
    return float("nan") if fit is None else float(getattr(fit, name))


def step_reference(scene, und: oe.StepUndrained, drained: oe.StepDrained) -> fv.Result:
    """The finite-volume solution of the step's own discretisation (its layers at the undrained
    state, theta, times): on a lattice of linear springs the chain's consistent storage from the
    contact stiffnesses and the model's own undrained pressures; on other samples the DEM's
    measured secant storage of each layer over the consolidation, S_LL = (V_L,undrained -
    V_L,drained) / u_L,undrained, from the DEM's undrained pressures."""
    w = und.walls_m
    area = (w[1] - w[0]) * (w[3] - w[2])
    volumes = np.asarray(und.layer_volume_m3)
    column = fv.Column(volumes / area, np.asarray(scene.permeability_layers()), area, scene.fluid.water_unit_weight_n_m3,
                       scene.fluid.drainage)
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


def step_tables(ctx: "RunContext") -> tuple[pd.DataFrame, pd.DataFrame, list[dict]]:
    """steps.csv's rows, steps_check.csv's rows and each step's curve and fits."""
    scene, records = ctx.scene, ctx.records
    grains = oe.grain_volume(scene)
    _, _, height0 = oe.state_before(records, 1, grains)
    rows, checks, curves = [], [], []
    for k, _ in enumerate(oe.step_stresses(scene), start=1):
        und, end = records[oe.undrained_name(k)], records[oe.drained_name(k)]
        stages = [records[oe.stage_name(k, i)] for i in range(1, scene.load.step_stages + 1)]
        e0, s0, _ = oe.state_before(records, k, grains)
        m_v = oe.secant_m_v(e0, end.void_ratio, s0, end.sigma_eff_v_pa)
        t = np.array([st.time_s for st in stages])
        settlement = np.array([st.settlement_m for st in stages])
        sign = 1.0 if und.sigma_to_pa > und.sigma_from_pa else -1.0
        d = terzaghi.drainage_path(0.5 * (und.height_m + end.height_m), scene.fluid.drainage)  # ASTM: mean height
        fits = oe.fit_step(t, settlement, d, sign)
        ref = step_reference(scene, und, end)
        ref_fits = oe.fit_step(t, ref.settlement_m, d, sign)
        consolidation = und.height_m - end.height_m
        rows.append({
            "step": k, "sigma_v_pa": end.sigma_v_pa, "sigma_eff_v_pa": end.sigma_eff_v_pa,
            "void_ratio": end.void_ratio, "strain": (height0 - end.height_m) / height0, "m_v_m2_n": m_v,
            "compression_index": oe.compression_index(e0, end.void_ratio, s0, end.sigma_eff_v_pa),
            "c_v_input_m2_s": consolidation_coefficient(scene, m_v),
            "c_v_casagrande_m2_s": _value(fits.casagrande, "c_v_m2_s"), "c_v_taylor_m2_s": _value(fits.taylor, "c_v_m2_s"),
            "t50_s": _value(fits.casagrande, "t50_s"), "t90_s": _value(fits.taylor, "t90_s"),
            "dem_steps": und.dem_steps + sum(st.dem_steps for st in stages) + end.dem_steps,
            "wall_s": und.wall_s + sum(st.wall_s for st in stages) + end.wall_s})
        overlap_ref = getattr(ctx.system.stiffness, "reference_overlap_m", float("nan"))
        checks.append({
            "step": k, "sigma_from_pa": und.sigma_from_pa, "sigma_to_pa": und.sigma_to_pa,
            "undrained_u_ratio": und.u_initial_pa / und.increment_pa, "m_v_tangent_m2_n": und.m_v_tangent_m2_n,
            "m_v_half_step_m2_n": und.m_v_estimate_m2_n,
            "c_v_estimate_m2_s": und.c_v_m2_s, "drainage_path_m": d, "consolidation_settlement_m": consolidation,
            "c_v_fv_casagrande_m2_s": _value(ref_fits.casagrande, "c_v_m2_s"),
            "c_v_fv_taylor_m2_s": _value(ref_fits.taylor, "c_v_m2_s"),
            "settlement_fv_max_error": float(np.max(np.abs(settlement - ref.settlement_m)) / abs(consolidation)),
            "balance_stalled": sum(st.layers[0].stop == "stalled" for st in stages),
            "equilibrations": und.iterations + sum(st.iterations for st in stages),
            "rattlers_unbanded": und.rattlers, "max_overlap_m": end.max_overlap_m, "reference_overlap_m": overlap_ref,
            "casagrande_note": fits.casagrande_note, "taylor_note": fits.taylor_note})
        curves.append({"step": k, "time_s": t, "settlement_m": settlement, "settlement_fv_m": ref.settlement_m,
                       "sign": sign, "fits": fits, "und": und})
    return pd.DataFrame(rows, columns=STEP_COLUMNS), pd.DataFrame(checks), curves


def write_report(ctx: "RunContext", wall_s: float) -> dict:
    scene, records, out = ctx.scene, ctx.records, ctx.run.root
    steps, checks, curves = step_tables(ctx)
    grains = oe.grain_volume(scene)
    e0, s0, h0 = oe.state_before(records, 1, grains)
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
    oedometer_plots.compression([s0, *steps["sigma_eff_v_pa"]], [e0, *steps["void_ratio"]], out / "compression.png")

    stage_rows, layer_rows = [], []
    for k, _ in enumerate(oe.step_stresses(scene), start=1):
        for i in range(1, scene.load.step_stages + 1):
            st = records[oe.stage_name(k, i)]
            stage_rows.append({"step": k, **st.row()})
            layer_rows += [{"step": k, **layer.to_dict()} for layer in st.layers]
    stage_frame, layer_frame = pd.DataFrame(stage_rows), pd.DataFrame(layer_rows)
    calibration = records["calibrated"]
    calib = {**calibration.to_dict(), "seated_porosity": records["seated"].porosity, "seated_void_ratio": e0,
             "seated_sigma_eff_v_pa": s0, "height_m": h0, "scene": scene_data(scene)}
    write_json(out / "calibration.json", calib)
    write_csv(out / "stages.csv", stage_frame)
    write_csv(out / "layers.csv", layer_frame)
    write_csv(out / "steps_check.csv", checks)
    write_csv(out / "steps.csv", steps)
    seated = records["seated"]
    summary = {
        "mode": "schedule", "steps": len(steps), "seated_void_ratio": e0, "seated_sigma_eff_v_pa": s0,
        "m_v_m2_n": steps["m_v_m2_n"].tolist(), "c_v_input_m2_s": steps["c_v_input_m2_s"].tolist(),
        "c_v_casagrande_m2_s": steps["c_v_casagrande_m2_s"].tolist(), "c_v_taylor_m2_s": steps["c_v_taylor_m2_s"].tolist(),
        "wall_s_total": wall_s, "wall_s_packing": ctx.packing_s, "packing_built_s": seated.pack_s,
        "wall_s_calibration": calibration.wall_s, "wall_s_steps": float(steps["wall_s"].sum()),
        "dem_steps_total": int(seated.dem_steps + calibration.dem_steps + steps["dem_steps"].sum()),
        "n_particles": scene.n_particles, "mpi_ranks": ctx.system.engine.nprocs, "contact_law": scene.contact.law,
        "timestep_s": ctx.system.dt, "drainage": scene.fluid.drainage,
    }
    write_json(out / "summary.json", summary)  # last: its presence marks a finished run
    return summary


def done_line(summary: dict) -> str:
    parts = [f"{summary['steps']} steps: m_v " + ", ".join(f"{v * 1e6:.4g}" for v in summary["m_v_m2_n"]) + " m2/MN"]
    for name in ("casagrande", "taylor"):
        ratios = np.array(summary[f"c_v_{name}_m2_s"]) / np.array(summary["c_v_input_m2_s"])
        parts.append(f"c_v {name} / input " + ", ".join(f"{r:.3f}" for r in ratios))
    return (f"done: {'; '.join(parts)}; {summary['dem_steps_total']} DEM steps, wall {summary['wall_s_total']:.1f} s")
