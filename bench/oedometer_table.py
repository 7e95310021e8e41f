#!/usr/bin/env python
"""A finished oedometer test's steps as the markdown table of docs/validation.md: from
RUN_DIR/steps.csv and steps_check.csv (porewater.oedometer_report), the fitted c_v over
c_v_input beside what the same constructions read off the finite-volume curve of the step's
discretisation.

    .venv/bin/python bench/oedometer_table.py RUN_DIR"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd


def table(run: Path) -> str:
    steps, check = pd.read_csv(run / "steps.csv"), pd.read_csv(run / "steps_check.csv")
    summary = json.loads((run / "summary.json").read_text())
    lines = [f"seated: e = {summary['seated_void_ratio']:.5f}, sigma'_v = {summary['seated_sigma_eff_v_pa'] / 1e3:.3f} kPa; "
             f"{summary['n_particles']} spheres, {summary['mpi_ranks']} rank(s), {summary['dem_steps_total']} DEM steps, "
             f"wall {summary['wall_s_total']:.0f} s (packing {summary['wall_s_packing']:.0f} s)", "",
             "| step | sigma_v (kPa) | sigma'_v (kPa) | e | strain | m_v (m2/MN) | C_c | c_v_input (m2/s) | "
             "Casagrande / input | Taylor / input | FV Casagrande / input | FV Taylor / input | t50 (s) | t90 (s) |",
             "| --- " * 14 + "|"]
    for s, c in zip(steps.itertuples(), check.itertuples()):
        cv = s.c_v_input_m2_s
        lines.append(
            f"| {s.step} ({c.sigma_from_pa / 1e3:g} -> {c.sigma_to_pa / 1e3:g}) | {s.sigma_v_pa / 1e3:g} | "
            f"{s.sigma_eff_v_pa / 1e3:.3f} | {s.void_ratio:.5f} | {s.strain:.5f} | {s.m_v_m2_n * 1e6:.5f} | "
            f"{s.compression_index:.5f} | {cv:.4g} | {s.c_v_casagrande_m2_s / cv:.3f} | {s.c_v_taylor_m2_s / cv:.3f} | "
            f"{c.c_v_fv_casagrande_m2_s / cv:.3f} | {c.c_v_fv_taylor_m2_s / cv:.3f} | {s.t50_s:.4g} | {s.t90_s:.4g} |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(table(Path(sys.argv[1])))
