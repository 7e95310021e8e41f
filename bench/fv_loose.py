"""The finite-volume reference (postproc/finite_volume.py) on the loose lattice against
Terzaghi: settlement error per stage in % of s_f (Eqs 41, 42, 44), for the consistent chain
storage the pressure model's DEM follows and for the lumped one (the spring chain's row
compressibilities, docs/method.md section 8), theta = 0.5 and 1.

    .venv/bin/python -m bench.fv_loose          (from the repository root)
"""
from __future__ import annotations

import numpy as np

from postproc import finite_volume as fv
from postproc import terzaghi
from postproc.chain import Chain, row_layers

# Table 1 / Table 2, decks/loose.toml
K_BALL, K_WALL, RADIUS, ROWS, COLUMNS = 1.4e5, 7.0e5, 1.5e-3, 5, 25 * 25
K_BB, K_BW = K_BALL / 2, K_BALL * K_WALL / (K_BALL + K_WALL)  # contact stiffnesses (docs/method.md s.1)
AREA, HEIGHT = 0.075**2, 0.015
PERMEABILITY, GAMMA_W, C_W, POROSITY = 1e-10, 9810.0, 4.6e-10, 1 - np.pi / 6
TIMES_S = np.array([10, 30, 70, 120, 200, 300, 450, 650, 900, 1300, 1800, 2400, 3000.0])
STRESS_INCREMENT_PA = 1e5


def main() -> None:
    m_v = Chain(ROWS, RADIUS, K_BB, K_BW, 0.0).drained_m_v()
    column = fv.Column(np.full(ROWS, HEIGHT / ROWS), PERMEABILITY, AREA, GAMMA_W, "top")
    water = fv.water_storage(POROSITY, column.volumes_m3, C_W)
    consistent = fv.chain_storage(row_layers(ROWS, ROWS), K_BB, K_BW, AREA, COLUMNS)
    storages = {"consistent (chain_storage)": consistent, "lumped (row compressibilities)":
                np.diag(consistent.sum(axis=1))}
    tv = terzaghi.time_factor(TIMES_S, terzaghi.consolidation_coefficient(PERMEABILITY, m_v, GAMMA_W), HEIGHT)
    b = 1 / (1 + POROSITY * C_W / m_v)  # 1D B (Eq 23 with m_v)
    s_f = terzaghi.final_settlement(m_v, b * STRESS_INCREMENT_PA, HEIGHT)
    print(f"m_v = {m_v:.5e} m2/N, B = {b:.5f}, s_f = {s_f:.5e} m, T_v = {tv[0]:.4f} .. {tv[-1]:.3f}")
    for name, storage in storages.items():
        u0 = fv.undrained_pressure(storage, water, STRESS_INCREMENT_PA)
        for theta in (0.5, 1.0):
            res = fv.solve(storage, water, column, u0, TIMES_S, theta)
            err = 100 * (res.settlement_m - s_f * terzaghi.degree_of_consolidation(tv)) / s_f
            print(f"{name:32s} theta = {theta:.1f}: max |error| {np.abs(err).max():.3f} %, "
                  f"T_v >= 0.2 {np.abs(err[tv >= 0.2]).max():.3f} %, mass balance "
                  f"{np.abs(res.mass_balance_error_m3).max() / (s_f * AREA):.1e} of s_f A")
            print("    per stage (%): " + " ".join(f"{e:+.2f}" for e in err))


if __name__ == "__main__":
    main()
