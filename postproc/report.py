"""Writes a finished run's outputs from its records: calibration.json, stages.csv,
layers.csv, summary.json and the Fig 14/15 analogues. Files are replaced atomically."""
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


def summarize(stages: pd.DataFrame, layers: pd.DataFrame, s_final_m: float, extra: dict) -> dict:
    err = (stages["settlement_m"] - stages["settlement_terzaghi_m"]).abs() / s_final_m
    late = stages["time_factor"] >= 0.2
    abs_err = (layers["u_ratio"] - layers["u_target_ratio"]).abs()
    layer_err = abs_err / layers["u_target_ratio"]
    by_tolerance = layers["stop"] == "tolerance"
    by_floor = layers["stop"] == "floor"
    return {
        "settlement_rms_error": float(np.sqrt(np.mean(err**2))),
        "settlement_max_error": float(err.max()),
        "settlement_max_error_tv_ge_0_2": float(err[late].max()) if late.any() else None,
        "layer_u_max_error": float(layer_err.max()),  # all layers, flagged ones included
        "layer_u_max_error_tolerance": float(layer_err[by_tolerance].max()) if by_tolerance.any() else None,
        "layer_u_max_abs_error_floor": float(abs_err[by_floor].max()) if by_floor.any() else None,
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
    plots.settlement(stages, summary["s_final_m"], out / "settlement.png")
    plots.layer_pore_pressure(layers, calibration, out / "pore_pressure.png")
    write_json(out / "summary.json", summary)  # last: its presence marks a finished run
