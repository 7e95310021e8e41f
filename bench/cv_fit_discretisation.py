#!/usr/bin/env python
"""What Casagrande's and Taylor's constructions read off the finite-volume solution of a
schedule step's own discretisation (docs/method.md s.10): N equal layers of one m_v, top
drainage, the step's log-spaced times (T_v from load.step_first_time_factor to U =
load.step_final_degree, one theta-step each), no water compressibility, so the exact answer is
c_v = k / (m_v gamma_w). Prints c_v read / c_v for each construction: the constructions' own
error on that discretisation, the bias a DEM step inherits.

    .venv/bin/python bench/cv_fit_discretisation.py [--theta 0.55] [--first 0.01] [--final 0.999]"""
from __future__ import annotations

import argparse

import numpy as np

from porewater import oedometer as oe
from postproc import finite_volume as fv

HEIGHT, AREA, K, GAMMA_W, M_V = 0.015, 6.4e-5, 1e-10, 9810.0, 8e-8


def ratios(layers: int, stages: int, theta: float, first: float, final: float) -> tuple[float, float]:
    column = fv.Column(np.full(layers, HEIGHT / layers), np.full(layers, K), AREA, GAMMA_W, "top")
    storage = fv.diagonal_storage(np.full(layers, M_V), column.volumes_m3)
    water = np.zeros((layers, layers))
    c_v = K / (M_V * GAMMA_W)
    t = oe.step_times(c_v, HEIGHT, stages, first, final)
    u0 = fv.undrained_pressure(storage, water, 1e4)
    fits = oe.fit_step(t, fv.solve(storage, water, column, u0, t, theta).settlement_m, HEIGHT)
    read = [np.nan if f is None else f.c_v_m2_s / c_v for f in (fits.casagrande, fits.taylor)]
    return read[0], read[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--theta", type=float, default=0.55)
    parser.add_argument("--first", type=float, default=0.01, help="T_v of the first time")
    parser.add_argument("--final", type=float, default=0.999, help="U at the last time")
    args = parser.parse_args()
    print(f"theta {args.theta}, T_v {args.first} to U = {args.final}: c_v read / c_v (Casagrande, Taylor)")
    print("layers | " + " | ".join(f"{n} stages" for n in (12, 16)))
    for layers in (4, 6, 8, 10, 20):
        cells = [ratios(layers, n, args.theta, args.first, args.final) for n in (12, 16)]
        print(f"{layers} | " + " | ".join(f"{c:.3f}, {t:.3f}" for c, t in cells))


if __name__ == "__main__":
    main()
