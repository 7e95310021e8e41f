"""Writes a finished run's outputs from its records: calibration.json, stages.csv,
layers.csv, summary.json and the figures. Files are replaced atomically."""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pandas as pd

from . import plots

STAGE_COLUMNS = ["stage", "time_s", "time_factor", "settlement_m", "settlement_terzaghi_m", "U_dem",
                 "U_terzaghi", "iterations", "dem_steps", "wall_s"]
LAYER_COLUMNS = ["stage", "time_s", "layer", "z_bottom_m", "z_top_m", "u_target_ratio", "u_ratio", "u_pa",
                 "beta", "k_w_n_m", "stop"]


def _atomic(path: Path, write) -> None:
    tmp = path.with_name(path.name + ".tmp")
    write(tmp)
    os.replace(tmp, path)


def write_json(path: Path, data) -> None:
    _atomic(Path(path), lambda p: p.write_text(json.dumps(data, indent=2, default=float)))


def write_csv(path: Path, frame: pd.DataFrame) -> None:
    _atomic(Path(path), lambda p: frame.to_csv(p, index=False, float_format="%.10g"))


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


def write_outputs(out: Path, calibration: dict, stages: pd.DataFrame, layers: pd.DataFrame,
                  summary: dict) -> None:
    out = Path(out)
    write_json(out / "calibration.json", calibration)
    write_csv(out / "stages.csv", stages)
    write_csv(out / "layers.csv", layers)
    plots.settlement(stages, calibration, summary["s_final_m"], out / "settlement.png")
    plots.layer_pore_pressure(layers, calibration, out / "pore_pressure.png")
    plots.isochrones(layers, calibration, out / "isochrones.png")
    write_json(out / "summary.json", summary)  # last: its presence marks a finished run
