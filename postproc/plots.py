"""Fig 14 and Fig 15 analogues: layer u/u0 and settlement against time, with Terzaghi."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from . import terzaghi  # noqa: E402


def _save(fig, path: Path) -> None:
    tmp = Path(path).with_name(Path(path).stem + ".tmp.png")
    fig.savefig(tmp, dpi=120, bbox_inches="tight")
    plt.close(fig)
    tmp.replace(path)


def settlement(stages: pd.DataFrame, s_final_m: float, path: Path) -> None:
    t = stages["time_s"].to_numpy()
    tv = stages["time_factor"].to_numpy()
    t_curve = np.linspace(0, t.max(), 400)
    tv_curve = np.interp(t_curve, np.r_[0, t], np.r_[0, tv])
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(t_curve, 1e3 * s_final_m * terzaghi.degree_of_consolidation(tv_curve), "k-", label="Terzaghi (Eq 44)")
    ax.plot(np.r_[0, t], 1e3 * np.r_[0, stages["settlement_m"]], "o", mfc="none", label="DEM")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("settlement (mm)")
    ax.invert_yaxis()
    ax.legend()
    ax.set_title("Consolidation settlement (cf. Fig 15)")
    _save(fig, path)


def layer_pore_pressure(layers: pd.DataFrame, calibration: dict, path: Path) -> None:
    n = int(layers["layer"].max())
    fig, axes = plt.subplots(n, 1, figsize=(6, 1.8 * n + 0.5), sharex=True, squeeze=False, constrained_layout=True)
    c_v, height = calibration["c_v_m2_s"], calibration["height_m"]
    for l, ax in zip(range(1, n + 1), axes[:, 0]):
        rows = layers[layers["layer"] == l]
        t = rows["time_s"].to_numpy()
        t_curve = np.geomspace(max(t.min() * 0.2, 1e-3), t.max(), 300)
        tv_curve = terzaghi.time_factor(t_curve, c_v, height)
        ax.plot(np.r_[0, t_curve], np.r_[1, [terzaghi.layer_average_ratio((l - 1) / n, l / n, x) for x in tv_curve]],
                "k-", label="analytic (Eq 40)")
        flagged = rows["stop"] == "best_attainable"
        ax.plot(t[~flagged], rows["u_ratio"][~flagged], "o", mfc="none", label="DEM")
        if flagged.any():
            ax.plot(t[flagged], rows["u_ratio"][flagged], "x", color="C3", label="DEM, best attainable")
        ax.set_ylabel(f"u/u0, layer {l}")
        ax.set_ylim(-0.05, 1.05)
    axes[0, 0].legend(fontsize=8)
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle("Excess pore pressure per layer (cf. Fig 14)")
    _save(fig, path)
