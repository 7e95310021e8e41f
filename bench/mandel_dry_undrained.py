#!/usr/bin/env python
"""Mandel's undrained p0 predicted from dry measurements on a finished run's own seated sample, with
its own faces (docs/validation.md, the grid). Independent prediction of the undrained p0 from dry measurements on the same seated sample with
the same faces: A = the plate increment, p = 0; B = a uniform pore pressure P, the faces at seating;
C = the plate increment with the run's uniform p0 (should close the undrained balance).
Linear superposition: p0 = a d_sigma / (c + n C_w V), a = -dV_A / d_sigma, c = dV_B / P; an isotropic
skeleton has c = 2 a (plane strain, the held faces at constant stress).
Usage: bench/mandel_dry_undrained.py RUN_DIR P_PA SCENE [--set-like KEY=VALUE ...]
(one DEM process; the run's state/ is copied to $TMPDIR/mandel_dry/RUN_NAME, never written)."""
import json, os, shutil, sys
from pathlib import Path
import numpy as np
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from porewater.scene import load_scene
from porewater.system import OedometerSystem
from porewater.protocol import oedometer_faces

run = Path(sys.argv[1]); P = float(sys.argv[2]) if len(sys.argv) > 2 else 15000.0
scene_name = sys.argv[3]
sets = sys.argv[4:]
work = Path(os.environ.get("TMPDIR", "/tmp")) / "mandel_dry" / run.name
if work.exists(): shutil.rmtree(work)
shutil.copytree(run / "state", work / "state")
scene = load_scene(scene_name, sets)
cal = json.loads((run / "calibration.json").read_text())
summ = json.loads((run / "summary.json").read_text())
sysm = OedometerSystem(scene, work / "state", work / "lammps.log")
seat, dsig = scene.load.seating_stress_pa, scene.load.stress_increment_pa
n_nodes = sysm.n_nodes

def vol(w):
    x = np.asarray(w["position_m"]); return (x[1]-x[0])*(x[3]-x[2])*(x[5]-x[4])

def experiment(label, sigma, p):
    sysm.restore("seated_field")
    w0 = sysm.walls(); v0 = vol(w0)
    sysm.set_faces(oedometer_faces(scene, sigma))
    sysm.reset_volume_changes()
    sysm.set_nodal_pressures(np.full(n_nodes, p))
    steps = sysm.equilibrate(label)
    w1 = sysm.walls(); dv_nodes = sysm.volume_changes()
    x0, x1 = np.asarray(w0["position_m"]), np.asarray(w1["position_m"])
    strain = [((x0[2*a+1]-x0[2*a]) - (x1[2*a+1]-x1[2*a]))/(x0[2*a+1]-x0[2*a]) for a in range(3)]
    return dict(dV=vol(w1)-v0, V=v0, strain=strain, steps=steps, dv_nodes=dv_nodes,
                stress=(np.asarray(w1["stress_pa"]) - np.asarray(w0["stress_pa"])).tolist())

n = cal["porosity"]; Cw = scene.fluid.water_compressibility_m2_n
A = experiment("A plate", seat + dsig, 0.0)
B = experiment("B uniform p", seat, P)
Bh = experiment("B/2 uniform p", seat, P / 2)
p0 = summ["mandel_p0_dem_pa"] if "mandel_p0_dem_pa" in summ else summ["u_initial_pa"]
C = experiment("C plate + p0", seat + dsig, p0)
V = A["V"]
a = -A["dV"] / dsig            # m3/Pa compression per plate stress
c = B["dV"] / P                # m3/Pa expansion per uniform pore pressure
ch = Bh["dV"] / (P / 2)
pred = a * dsig / (c + n * Cw * V)
print(json.dumps(dict(run=str(run), V=V, eps_A=A["strain"], eps_B=B["strain"], steps=[A["steps"], B["steps"], C["steps"]],
      a_m3_pa=a, c_m3_pa=c, c_half_m3_pa=ch, c_over_2a=c / (2 * a), water=n * Cw * V,
      p0_predicted_dry=pred, p0_predicted_ratio=pred / dsig, p0_dem=p0, p0_dem_ratio=p0 / dsig,
      p0_mandel_iso=summ.get("mandel", {}).get("p0_pa"),
      C_dV=C["dV"], C_water=-n * Cw * V * p0, C_imbalance_rel=(C["dV"] + n * Cw * V * p0) / (a * dsig),
      stress_A=A["stress"], stress_B=B["stress"]), indent=1))
# node by node, the linear undrained estimate p_i = a_i d_sigma / (c_i + n C_w V_i) over the unknowns
model = sysm.field_model
sysm.restore("seated_field"); w0 = np.asarray(sysm.walls()["position_m"])
grid = model.grid(w0); Vi = model.node_volumes_m3(grid, w0); T = model.tie(grid).tocsc()
comp = -(T.T @ A["dv_nodes"]); exp_ = T.T @ B["dv_nodes"] / P; Vt = T.T @ Vi
pi = comp / (exp_ + n * Cw * Vt)
print("node-by-node linear undrained p_i/dsig:", np.round(pi / dsig, 3).tolist())
print("node-by-node compression a_i/V_i (1/Pa*1e9):", np.round(comp / dsig / Vt * 1e9, 3).tolist())
print("node-by-node expansion c_i/V_i (1/Pa*1e9):", np.round(exp_ / Vt * 1e9, 3).tolist())
print("C residual per node / (a_i dsig):", np.round((T.T @ C["dv_nodes"] + n * Cw * Vt * p0) / (comp), 3).tolist())
