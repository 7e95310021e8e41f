"""The DEM's nodal response at one darcy stage of a finished grid run, against the fixed-stress
split's model of it (docs/method.md s.12; the finding in docs/validation.md's grid table).

The stage is solved again from its start (a copy of the run up to the stage before, resumed);
then, at the solve's returned pressures q (the solver's unknowns), the DEM's volume changes are
measured again at q (the same trial twice: is the response deterministic?) and at q +- eps e_k
for every unknown k (eps = --relative times max |q|): one-sided finite-difference Jacobians J+ and
J- of dV(q), each trial restored from the stage's start as the solver's are. Printed: the
diagonals of J+, J- and S_fs, the spread of the eigenvalues of S_fs^-1 (J+ + J-)/2, and the
spectral radius of the linearised split, I - (c S_fs + C + theta dt K)^-1 (J + C + theta dt K),
for c = 1, 2, 3, 4 (the split converges where it is below 1). Costs 2 unknowns + 2 equilibria.

    .venv/bin/python bench/nodal_response.py RUN_DIR STAGE [--relative 0.02] [--scratch DIR]
"""
from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

import numpy as np

from porewater import coupling, grid_stages
from porewater.pipeline import run_scene
from porewater.protocol import protocol
from porewater.rundir import RunDirectory


class Done(Exception):
    pass


def scratch_copy(run: Path, scratch: Path, stage: int) -> None:
    """The run's directory with the records and checkpoints of stage `stage` on left out."""
    shutil.copy(run / "scene.json", scratch / "scene.json")
    (scratch / "state").mkdir()
    for f in (run / "state").iterdir():
        name = f.name
        if name.startswith("run."):
            continue
        if ".stage_" in name and int(name.split(".stage_")[1][:3]) >= stage:
            continue
        shutil.copy(f, scratch / "state" / name)


def measure(step, trial, sol, relative: float) -> dict:
    t = step.unknowns()  # the solver's unknowns (porewater.coupling)
    project = lambda v: np.asarray(t.T @ v).ravel()  # noqa: E731
    counts = project(np.ones(len(step.p_old_pa)))
    base = (t.T @ step.stabilisation @ t).toarray()
    rest = (t.T @ (step.water_storage + step.theta * step.dt_s * step.flow.conductance_matrix) @ t).toarray()
    q0 = project(sol.p_pa) / counts
    dv0 = project(sol.dv_m3)
    again = project(np.asarray(trial(np.asarray(t @ q0).ravel())))
    eps = relative * float(np.max(np.abs(q0)))
    m = len(q0)
    jp, jm = np.zeros((m, m)), np.zeros((m, m))
    for k in range(m):
        for sign, jac in ((1.0, jp), (-1.0, jm)):
            q = q0.copy()
            q[k] += sign * eps
            jac[:, k] = (project(np.asarray(trial(np.asarray(t @ q).ravel()))) - dv0) / (sign * eps)
    js = 0.5 * (jp + jm)
    radius = {c: float(np.abs(np.linalg.eigvals(np.eye(m) - np.linalg.solve(c * base + rest, js + rest))).max())
              for c in (1, 2, 3, 4)}
    eig = np.sort(np.linalg.eigvals(np.linalg.solve(base, js)).real)
    return {"unknowns": m, "history": sol.history, "repeat_max_difference_m3": float(np.abs(again - dv0).max()),
            "diag_plus_over_s_fs": np.diag(jp) / np.diag(base), "diag_minus_over_s_fs": np.diag(jm) / np.diag(base),
            "eig_range": (float(eig[0]), float(eig[-1])), "split_radius": radius}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", type=Path)
    ap.add_argument("stage", type=int)
    ap.add_argument("--relative", type=float, default=0.02, help="eps as a fraction of max |q| (default 0.02)")
    ap.add_argument("--scratch", type=Path, help="where the copy runs (default: a temporary directory)")
    args = ap.parse_args()
    scene = RunDirectory(args.run).scene()
    if scene.dissipation.mode != "darcy" or not scene.fluid.grid_cells:
        raise SystemExit(f"{args.run}: a darcy run on the grid is needed")
    if len(protocol(scene)) != 1:
        raise SystemExit(f"{args.run}: a one-step protocol is needed")
    scratch = Path(tempfile.mkdtemp()) if args.scratch is None else args.scratch
    scratch.mkdir(parents=True, exist_ok=True)
    scratch_copy(args.run, scratch, args.stage)
    solve = coupling.solve_step
    found = {}

    def probe(step, trial, scale_m3, *a, **k):
        sol = solve(step, trial, scale_m3, *a, **k)
        if f"stage {args.stage} (" in trial.label:
            found.update(measure(step, trial, sol, args.relative))
            raise Done
        return sol

    grid_stages.coupling.solve_step = probe
    try:
        run_scene(scene, scratch, resume=True)
    except Done:
        pass
    if not found:
        raise SystemExit(f"stage {args.stage} was not reached")
    np.set_printoptions(precision=2, linewidth=120)
    print(f"unknowns={found['unknowns']}")
    print("solve_history=" + " ".join(f"{h:.3g}" for h in found["history"]))
    print(f"repeat_max_difference_m3={found['repeat_max_difference_m3']:.3g}")
    print(f"diag_J_plus_over_S_fs={found['diag_plus_over_s_fs']}")
    print(f"diag_J_minus_over_S_fs={found['diag_minus_over_s_fs']}")
    print(f"eig_S_fs_inv_J=({found['eig_range'][0]:.3g}, {found['eig_range'][1]:.3g})")
    print("split_spectral_radius=" + " ".join(f"c{c}:{r:.3g}" for c, r in found["split_radius"].items()))


if __name__ == "__main__":
    main()
