"""`run.py diagnose RUN_DIR`: what of a finished run's settlement 1D effective stress explains.

Per stage, beside Terzaghi's U (Eq 44) and the DEM's U = s / s_f, the settlement that the DEM's
own vertical water stress predicts through Eq 39 (each layer strains m_v times its effective-
stress increment, the total stress being held):

    U_pred = sum_L m_v,L (u0_L - u_L) h_L / s_f

with one m_v for all layers (the calibration's) and with each layer's dry m_v. What remains
(DEM - per-layer prediction) is what the wet skeleton does that dry 1D compressibility does not
explain. Once, from the run's undrained checkpoint: the net water force on the particles that
touch no wall against the solid normal contact forces (docs/method.md s.6).

The arithmetic is in plain functions; undrained_state is the one that runs LAMMPS."""
from __future__ import annotations

import json
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from postproc.report import write_csv, write_json

from .contacts import ContactStiffness
from .records import Undrained
from .rundir import RunDirectory
from .scene import Scene


class NotAFinishedRun(ValueError):
    """The directory holds no finished run (or not all of its records)."""


@dataclass
class FinishedRun:
    root: Path
    scene: Scene
    calibration: dict
    summary: dict
    undrained: Undrained
    stages: pd.DataFrame
    layers: pd.DataFrame


def load_run(root: Path) -> FinishedRun:
    """A finished run's records; NotAFinishedRun naming what is missing."""
    run = RunDirectory(root)
    if not run.root.is_dir():
        raise NotAFinishedRun(f"{root} is not a directory")
    if not run.finished:
        raise NotAFinishedRun(f"{root} holds no finished run (no summary.json): run the scene into it first")
    needed = [run.root / n for n in ("scene.json", "calibration.json", "stages.csv", "layers.csv")]
    needed += [run.state / n for n in ("undrained.json", "undrained.restart", "undrained.system.json")]
    missing = [str(p.relative_to(run.root)) for p in needed if not p.exists()]
    if missing:
        raise NotAFinishedRun(f"{root}: a finished run but not all of its records: {', '.join(missing)} missing")
    return FinishedRun(run.root, Scene(**json.loads((run.root / "scene.json").read_text())),
                       json.loads((run.root / "calibration.json").read_text()), run.summary(),
                       run.record("undrained", Undrained), pd.read_csv(run.root / "stages.csv"),
                       pd.read_csv(run.root / "layers.csv"))


# --- the settlement: arithmetic on the run's tables ---------------------------------------------

def layer_table(layers: pd.DataFrame, column: str) -> np.ndarray:
    """layers.csv's COLUMN as an array (stage, layer), stages and layers in order."""
    return layers.pivot(index="stage", columns="layer", values=column).sort_index().sort_index(axis=1).to_numpy()


def predicted_u(m_v_m2_n, u0_pa, u_pa, thickness_m, s_final_m: float) -> np.ndarray:
    """sum_L m_v,L (u0_L - u_L) h_L / s_f per stage (Eq 39 per layer at constant total stress):
    m_v one value or one per layer; u0 per layer; u and h (stage, layer)."""
    strain = np.asarray(m_v_m2_n, float) * (np.asarray(u0_pa, float) - np.asarray(u_pa, float))
    return np.sum(strain * np.asarray(thickness_m, float), axis=-1) / s_final_m


def vertical_water_stress(run: FinishedRun) -> np.ndarray:
    """Each stage's layer vertical water stress (stage, layer): the springs' zz component
    (u_vertical_pa, whatever the run's measure); the field's pressure, which is isotropic."""
    if run.scene.water.model == "pressure":
        return layer_table(run.layers, "u_pa")
    if "u_vertical_pa" not in run.layers:
        raise NotAFinishedRun(f"{run.root}: layers.csv has no u_vertical_pa column (a springs run from an "
                              "older porewater): rerun it")
    return layer_table(run.layers, "u_vertical_pa")


def stage_table(run: FinishedRun, u0_vertical_pa) -> pd.DataFrame:
    """The per-stage diagnosis: Terzaghi, the DEM and the two predictions, and the remainder."""
    s_f = run.summary["s_final_m"]
    u = vertical_water_stress(run)
    h = layer_table(run.layers, "thickness_m")
    stages = run.stages.sort_values("stage")
    table = pd.DataFrame({
        "stage": stages["stage"].to_numpy(),
        "t_s": stages["time_s"].to_numpy(),
        "T_v": stages["time_factor"].to_numpy(),
        "U_terzaghi": stages["U_terzaghi"].to_numpy(),
        "U_dem": stages["U_dem"].to_numpy(),
        "U_pred_uniform": predicted_u(run.calibration["m_v_m2_n"], u0_vertical_pa, u, h, s_f),
        "U_pred_layers": predicted_u(run.calibration["m_v_layers_m2_n"], u0_vertical_pa, u, h, s_f),
    })
    table["remainder"] = table["U_dem"] - table["U_pred_layers"]
    return table


# --- the forces in the undrained state ------------------------------------------------------------

def solid_normal_forces(x, radius, kn_n_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ball-ball contacts (i, j, normal force): kn times the overlap, Hooke's normal law of
    gran/hooke/history, exact with the decks' zero normal damping."""
    x, radius = np.asarray(x, float), np.asarray(radius, float)
    pairs = cKDTree(x).query_pairs(2.0 * radius.max(), output_type="ndarray").reshape(-1, 2)
    i, j = pairs[:, 0], pairs[:, 1]
    overlap = radius[i] + radius[j] - np.linalg.norm(x[i] - x[j], axis=1)
    touching = overlap > 0
    return i[touching], j[touching], kn_n_m * overlap[touching]


def interior(x, radius, walls_m) -> np.ndarray:
    """Particles that touch no wall (centre more than a radius from each of the six planes)."""
    x, r, w = np.asarray(x, float), np.asarray(radius, float), np.asarray(walls_m, float)
    return np.all((x - w[0::2] > r[:, None]) & (w[1::2] - x > r[:, None]), axis=1)


def force_balance(state: dict, kn_n_m: float, friction: float, weight_n: float) -> dict:
    """The net water force on the loaded interior particles (touching no wall, with a contact)
    against the mean solid normal force of their contacts and its Coulomb capacity, and the
    equilibrium check |F_water + F_solid + W| (the DEM's own forces, gravity W along -z)."""
    x, radius = state["x"], state["radius"]
    i, j, fn = solid_normal_forces(x, radius, kn_n_m)
    inner = interior(x, radius, state["walls_m"])
    loaded = np.zeros(len(x), bool)
    loaded[i] = loaded[j] = True
    chosen = inner & loaded
    contacts = chosen[i] | chosen[j]
    water = np.linalg.norm(state["f_water"][chosen], axis=1)
    solid = state["f_total"][chosen] - state["f_water"][chosen]
    residual = state["f_total"][chosen] + np.array([0.0, 0.0, -weight_n])
    mean_fn = float(fn[contacts].mean())
    mean_water = float(water.mean())
    return {
        "interior_particles": int(chosen.sum()),
        "rattlers_left_out": int((inner & ~loaded).sum()),
        "contacts": int(contacts.sum()),
        "mean_net_water_force_n": mean_water,
        "mean_net_solid_force_n": float(np.linalg.norm(solid, axis=1).mean()),
        "mean_solid_normal_force_n": mean_fn,
        "friction": friction,
        "coulomb_capacity_n": friction * mean_fn,
        "water_over_normal": mean_water / mean_fn,
        "water_over_capacity": mean_water / (friction * mean_fn),
        "weight_n": weight_n,
        "mean_equilibrium_residual_n": float(np.linalg.norm(residual, axis=1).mean()),
    }


def undrained_state(run: FinishedRun) -> dict:
    """The run's undrained checkpoint restored into a fresh system (its LAMMPS log in a temporary
    folder; nothing written into the run): positions, radii, walls, the layers' vertical water
    stress (Eq 36, zz) and per particle the net force of all contacts (f_total) and of the water
    contacts alone (f_water), each from LAMMPS's `run 0` with no fix that adds a force to a
    particle that touches no wall (gravity and the damping removed; the walls' forces act only
    on the particles that touch them)."""
    from .system import OedometerSystem  # LAMMPS only here

    scene = run.scene
    with tempfile.TemporaryDirectory(prefix="diagnose_") as tmp:
        system = OedometerSystem(scene, run.root / "state", Path(tmp) / "lammps.log")
        try:
            system.restore("undrained")
            e = system.engine
            e.phase = "diagnose"
            e.command("unfix damping")
            if scene.load.gravity_m_s2 > 0:
                e.command("unfix gravity")
            e.command("run 0")
            state = {"x": e.gather("x", 3), "radius": e.gather("radius", 1),
                     "walls_m": system.walls()["position_m"], "f_total": e.gather("f", 3),
                     "u0_vertical_pa": system.layer_pore_pressure(run.undrained.porosity, "vertical")}
            e.command("pair_style water active", "pair_coeff * *", "run 0")  # the water contacts alone
            state["f_water"] = e.gather("f", 3)
        finally:
            system.close()
    return state


def diagnose(root: Path) -> tuple[pd.DataFrame, dict]:
    """The stage table and the rest of the diagnosis (diagnose.json's content)."""
    run = load_run(root)
    scene = run.scene
    info = {"run": str(run.root), "scene": scene.name, "mode": scene.dissipation.mode,
            "water_model": scene.water.model, "pore_pressure_measure": scene.dissipation.pore_pressure_measure,
            "m_v_m2_n": run.calibration["m_v_m2_n"], "m_v_layers_m2_n": run.calibration["m_v_layers_m2_n"],
            "s_final_m": run.summary["s_final_m"]}
    if scene.water.model == "pressure":
        u0 = np.asarray(run.undrained.layer_u_pa)
        info["u0_source"] = "the field's undrained pressures (undrained record)"
        info["net_water_force"] = ("not applicable (field): a layer's uniform pressure pushes on no grain; "
                                   "only the grains in the interface bands carry the jumps")
    else:
        state = undrained_state(run)
        u0 = state["u0_vertical_pa"]
        info["u0_source"] = "the undrained checkpoint's layer water stress, zz (Eq 36)"
        p = scene.packing
        weight = p.density_kg_m3 * 4.0 / 3.0 * np.pi * p.radius_m**3 * scene.load.gravity_m_s2
        info["net_water_force"] = force_balance(state, ContactStiffness.of_scene(scene).ball_ball_n_m,
                                                scene.contact.friction, weight)
    info["u0_vertical_pa"] = [float(v) for v in u0]
    table = stage_table(run, u0)
    info["stages"] = table.to_dict(orient="records")
    return table, info


def force_lines(info: dict) -> list[str]:
    f = info["net_water_force"]
    if isinstance(f, str):
        return [f"net water force: {f}"]
    return [f"net water force in the undrained state, {f['interior_particles']} particles touching no wall "
            f"({f['rattlers_left_out']} rattlers left out), {f['contacts']} contacts:",
            f"  mean |F_water,net| {f['mean_net_water_force_n']:.4g} N = {f['water_over_normal']:.3f} x the mean "
            f"solid normal force {f['mean_solid_normal_force_n']:.4g} N = {f['water_over_capacity']:.3f} x its "
            f"Coulomb capacity (mu = {f['friction']:g})",
            f"  mean |F_solid,net| {f['mean_net_solid_force_n']:.4g} N; weight {f['weight_n']:.3g} N; "
            f"mean |F_water + F_solid + W| {f['mean_equilibrium_residual_n']:.3g} N"]


def write(out: Path, table: pd.DataFrame, info: dict) -> None:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "diagnose.csv", table)
    write_json(out / "diagnose.json", info)
