#!/usr/bin/env python
"""The 1D lattice on the grid against the numpy same-discretisation reference of
tests/test_grid_lattice.py, as figures (the test only asserts 0.5 % of s_f): runs mini_predictive
for each of its cases into $TMPDIR/grid_lattice_figures (docs/validation.md, the grid)."""
import json, subprocess, sys
from pathlib import Path
import numpy as np, pandas as pd
ROOT = __import__("pathlib").Path(__file__).resolve().parent.parent; sys.path.insert(0, str(ROOT / "tests")); sys.path.insert(0, str(ROOT))
import test_grid_lattice as T
for name, sets in T.CASES.items():
    out = Path(__import__("os").environ.get("TMPDIR", "/tmp")) / "grid_lattice_figures" / name.replace(" ", "_").replace(",", "")
    args = [sys.executable, str(ROOT / "run.py"), "mini_predictive", "--out", str(out), "--force"]
    for s in sets + ["output.dump=false"]: args += ["--set", s]
    r = subprocess.run(args, capture_output=True, text=True); assert r.returncode == 0, r.stderr[-2000:]
    run = {"scene": T.load_scene("mini_predictive", sets + ["output.dump=false"]), "out": out,
           "undrained": json.loads((out / "state" / "step_01.undrained.json").read_text())["record"],
           "calibration": json.loads((out / "calibration.json").read_text()),
           "summary": json.loads((out / "summary.json").read_text()), "stages": pd.read_csv(out / "stages.csv")}
    p0, steps = T.reference(run)
    s_f = run["summary"]["s_final_m"]
    dem = run["stages"]["settlement_m"].to_numpy(); ref = np.array([s for _, s in steps])
    print(f"{name}: max |DEM - numpy ref| = {np.abs(dem-ref).max()/s_f*100:.3f} % of s_f; undrained p rel diff max "
          f"{np.max(np.abs(np.asarray(run['undrained']['nodal_pressure_pa'])/p0-1))*100:.3f} %; equilibria {run['summary']['equilibria_per_step']}")
