"""The grid field's figures (docs/method.md s.12): the centre pressure against log time with its
closed form, the pressure profiles along the drained direction, the settlement against log time
with its references. Each returns the series it drew."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from porewater.field import load_axis

from .plots import _save, plt

DRAINED_AXIS = {"xlo": 0, "xhi": 0, "ylo": 1, "yhi": 1, "zlo": 2, "zhi": 2}


def centre_pressure(stages: pd.DataFrame, und, kind: str, path: Path) -> dict:
    t = stages["time_s"].to_numpy()
    drawn = {"time_s": t, "p_center_kpa": stages["p_center_pa"].to_numpy() / 1e3}
    fig, ax = plt.subplots(figsize=(6.5, 4), constrained_layout=True)
    ax.semilogx(t, drawn["p_center_kpa"], "o", mfc="none", label="DEM (the field at the centre)")
    if "p_center_analytic_pa" in stages:
        drawn["analytic_kpa"] = stages["p_center_analytic_pa"].to_numpy() / 1e3
        ax.semilogx(t, drawn["analytic_kpa"], "k-", label=f"{kind} (closed form)")
    if "p_center_orthotropic_pa" in stages:
        drawn["orthotropic_kpa"] = stages["p_center_orthotropic_pa"].to_numpy() / 1e3
        ax.semilogx(t, drawn["orthotropic_kpa"], "C2-.", label=f"{kind}, the skeleton's own compliances")
    if "p_center_reference_pa" in stages:
        drawn["reference_kpa"] = stages["p_center_reference_pa"].to_numpy() / 1e3
        ax.semilogx(t, drawn["reference_kpa"], "C1--", label="the same grid, linear skeleton")
    ax.axhline(und.p_center_pa / 1e3, color="0.6", lw=0.8, ls=":", label="undrained")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("pore pressure at the centre (kPa)")
    ax.legend(fontsize=8)
    _save(fig, path)
    return drawn


def profiles(field_rows: pd.DataFrame, model, scene, path: Path) -> dict:
    """p along the first drained face's axis (the load axis without one), the nodes averaged over
    the other two axes, at every stage."""
    drained = scene.fluid.drained()
    axis = DRAINED_AXIS[drained[0]] if drained else load_axis(scene)
    coord = "xyz"[axis] + "_m"
    drawn = {}
    fig, ax = plt.subplots(figsize=(6.5, 4), constrained_layout=True)
    stages = sorted(field_rows["stage"].unique())
    colours = plt.cm.viridis(np.linspace(0, 1, len(stages)))
    for colour, stage in zip(colours, stages):
        rows = field_rows[field_rows["stage"] == stage]
        line = rows.groupby(coord)["p_pa"].mean()
        drawn[int(stage)] = (line.index.to_numpy(), line.to_numpy())
        ax.plot(1e3 * line.index.to_numpy(), line.to_numpy() / 1e3, "o-", ms=3, color=colour,
                label=f"t = {rows['time_s'].iloc[0]:.3g} s" if stage in (stages[0], stages[-1]) else None)
        if "p_analytic_pa" in rows:
            exact = rows.groupby(coord)["p_analytic_pa"].mean()
            ax.plot(1e3 * exact.index.to_numpy(), exact.to_numpy() / 1e3, "-", lw=0.8, color="0.4")
    ax.set_xlabel(f"{'xyz'[axis]} (mm)")
    ax.set_ylabel("pore pressure (kPa)")
    ax.legend(fontsize=8, title="nodes (grey: closed form)")
    _save(fig, path)
    return drawn


def settlement(stages: pd.DataFrame, und, s_final_m: float, path: Path) -> dict:
    t = stages["time_s"].to_numpy()
    drawn = {"time_s": t, "dem_mm": 1e3 * stages["settlement_m"].to_numpy()}
    fig, ax = plt.subplots(figsize=(6.5, 4), constrained_layout=True)
    ax.semilogx(t, drawn["dem_mm"], "o", mfc="none", label="DEM")
    for column, label, style in (("settlement_terzaghi_m", "Terzaghi (Eq 44)", "k-"),
                                 ("settlement_analytic_m", "Mandel (closed form)", "k-"),
                                 ("settlement_barron_m", "Barron, equal strain", "k-"),
                                 ("settlement_reference_m", "the same grid, linear skeleton", "C1--")):
        if column in stages and stages[column].notna().any():
            drawn[column] = 1e3 * stages[column].to_numpy()
            ax.semilogx(t, drawn[column], style, label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("settlement since the undrained state (mm)")
    ax.invert_yaxis()
    ax.legend(fontsize=8)
    _save(fig, path)
    return drawn
