"""Figures of an incremental oedometer test (porewater.oedometer): the compression curve (void
ratio against log sigma'_v, the unload-reload loop included) and, per step, the settlement
against log t and against sqrt t with Casagrande's and Taylor's constructions drawn on them.

Each function returns the series it drew, so a test can check the figure's content."""
from __future__ import annotations

from pathlib import Path

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .plots import _save  # noqa: E402


def compression(sigma_eff_pa, void_ratio, path: Path, labels=None) -> dict:
    """e against log10 sigma'_v through the states in order (the seated state first); a step
    whose stress falls (unloading) is drawn dashed."""
    s = np.asarray(sigma_eff_pa, float)
    e = np.asarray(void_ratio, float)
    fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    drawn = {"sigma_eff_kpa": s / 1e3, "void_ratio": e, "unloading": []}
    for i in range(1, len(s)):
        unloading = s[i] < s[i - 1]
        drawn["unloading"].append(bool(unloading))
        ax.plot(s[i - 1:i + 1] / 1e3, e[i - 1:i + 1], "--" if unloading else "-", color="C1" if unloading else "C0",
                zorder=3 if unloading else 2)  # an unload step stays visible under its reload
    ax.plot(s / 1e3, e, "o", color="k", mfc="none")
    for i, (x, y) in enumerate(zip(s, e)):
        ax.annotate(str(i) if labels is None else labels[i], (x / 1e3, y), textcoords="offset points", xytext=(4, 3),
                    fontsize=7)
    ax.set_xscale("log")
    ax.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xticks(sorted(set(np.round(s / 1e3, 1))))
    ax.set_xlabel("vertical effective stress sigma'_v (kPa)")
    ax.set_ylabel("void ratio e")
    ax.plot([], [], "-", color="C0", label="loading step")
    ax.plot([], [], "--", color="C1", label="unloading step")
    ax.legend(fontsize=8)
    ax.set_title("Compression curve (each point a step's drained end; 0 = seated)", fontsize=9)
    _save(fig, path)
    return drawn


def step_fits(time_s, settlement_m, casagrande, taylor, title: str, path: Path, reference_m=None,
              heave: bool = False) -> dict:
    """One step's settlement since its undrained state against log t (Casagrande: d0, the
    inflection tangent, the tail, d50 and t50) and against sqrt t (Taylor: the initial line,
    the ratio line and t90). settlement_m as read by the constructions (heave positive for an
    unloading step); reference_m: the finite-volume curve of the same discretisation."""
    t = np.asarray(time_s, float)
    s = 1e3 * np.asarray(settlement_m, float)
    word = "heave" if heave else "settlement"
    fig, (ax_log, ax_root) = plt.subplots(1, 2, figsize=(11, 4.3), constrained_layout=True)
    drawn = {"time_s": t, "settlement_mm": s}
    for ax, x in ((ax_log, t), (ax_root, np.sqrt(t))):
        ax.plot(x, s, "o-", color="C0", mfc="none", ms=4, label="DEM")
        if reference_m is not None:
            ax.plot(x, 1e3 * np.asarray(reference_m), "s", color="C2", mfc="none", ms=3,
                    label="finite volume, same layers and steps")
        ax.invert_yaxis()
        ax.set_ylabel(f"{word} since the undrained state (mm)")
    ax_log.set_xscale("log")
    ax_log.set_xlabel("time (s), log scale")
    ax_root.set_xlabel("sqrt(time) (s^0.5)")
    if casagrande is not None:
        c = casagrande
        (x0, x1), (y0, y1) = c.tangent_line
        ax_log.plot(10.0 ** np.array([x0, x1]), 1e3 * np.array([y0, y1]), "k-", lw=0.8, label="inflection tangent")
        (x0, x1), (y0, y1) = c.tail_line
        ax_log.plot(10.0 ** np.array([x0, x1]), 1e3 * np.array([y0, y1]), "k--", lw=0.8, label="tail")
        for level, name in ((c.d0_m, "d0"), (c.d50_m, "d50"), (c.d100_m, "d100")):
            ax_log.axhline(1e3 * level, color="0.6", lw=0.6)
            ax_log.annotate(name, (t[0], 1e3 * level), fontsize=7, va="bottom")
        ax_log.axvline(c.t50_s, color="C3", lw=0.8, label=f"t50 = {c.t50_s:.4g} s, c_v = {c.c_v_m2_s:.4g} m2/s")
        ax_log.plot([c.t1_s, 4 * c.t1_s], 1e3 * np.interp(np.log10([c.t1_s, 4 * c.t1_s]), np.log10(t), s / 1e3),
                    "v", color="C3", ms=5, label="t1, 4 t1 (d0)")
        drawn["casagrande"] = {"t50_s": c.t50_s, "d0_mm": 1e3 * c.d0_m, "d100_mm": 1e3 * c.d100_m}
    else:
        ax_log.set_title("Casagrande: the curve cannot carry the construction", fontsize=8)
    if taylor is not None:
        ty = taylor
        (x0, x1), (y0, y1) = ty.initial_line
        slope = (y1 - y0) / (x1 - x0)
        x_end = np.sqrt(ty.t90_s) * 1.3
        ax_root.plot([0, x_end], 1e3 * np.array([ty.d0_m, ty.d0_m + slope * x_end]), "k-", lw=0.8, label="initial line")
        (x0, x1), (y0, y1) = ty.ratio_line
        ax_root.plot([x0, x1], 1e3 * np.array([y0, y1]), "k--", lw=0.8,
                     label=f"abscissae x {ty.abscissa_ratio:.4f}")
        ax_root.axvline(np.sqrt(ty.t90_s), color="C3", lw=0.8,
                        label=f"t90 = {ty.t90_s:.4g} s, c_v = {ty.c_v_m2_s:.4g} m2/s")
        drawn["taylor"] = {"t90_s": ty.t90_s, "d0_mm": 1e3 * ty.d0_m}
    else:
        ax_root.set_title("Taylor: the curve cannot carry the construction", fontsize=8)
    ax_log.legend(fontsize=7)
    ax_root.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    _save(fig, path)
    return drawn
