"""The references of a run on the grid's field (docs/method.md s.12), LAMMPS-free, from its
records: the same grid's linear model (the same discretisation, theta and times, its own
undrained state), the closed forms (Terzaghi, Mandel, Barron), the field table and its VTK files.

The linear model per scene:
- oedometer-like (a drained face, a drain): dV = S (p - d_sigma) from the seated state (at p =
  d_sigma everywhere the skeleton keeps its stresses), S the 1D grid's storage measured on the dry
  sample (its symmetric part) or m_v M; undrained (S + C) p0 = S d_sigma 1, then
  (S + C + theta dt K) p = (S + C) p_old - (1 - theta) dt K p_old on the free nodes; the
  settlement 1^T S (p0 - p) / A;
- Mandel: postproc.mandel_grid's plane-strain skeleton (E, nu of the calibration) on the run's
  grid, V(p) = A p + v0 linear, solved directly."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from porewater.field import analytic, drainage_path, load_axis

from . import barron, mandel, terzaghi
from .mandel_orthotropic import OrthotropicMandel
from .grid_flow import drain_equivalent_radius_m


@dataclass
class Reference:
    kind: str
    settlement_m: np.ndarray
    p_center_pa: np.ndarray
    p0_pa: np.ndarray


@dataclass
class Closed:
    kind: str
    columns: dict = field(default_factory=dict)  # stages.csv's analytic columns
    summary: dict = field(default_factory=dict)
    s_final_m: float | None = None


def _steps(flow, a, water, p0, times_s, theta: float):
    """p at each time from p0: (A + C + theta dt K) p = (A + C) p_old - (1 - theta) dt K p_old."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import spsolve

    k, free = flow.conductance_matrix, flow.free
    ac = sp.csr_matrix(a) + water
    out, p, t_old = [], np.asarray(p0, float), 0.0
    for t in times_s:
        dt = t - t_old
        lhs = (ac + theta * dt * k).tocsr()[free][:, free]
        rhs = (ac @ p - (1 - theta) * dt * (k @ flow.held(p)))[free]
        p = np.zeros_like(p)
        p[free] = np.atleast_1d(spsolve(lhs.tocsc(), rhs))
        out.append(p)
        t_old = t
    return out


def mandel_volumes(model, grid, walls_m, shear_modulus_pa: float, nu: float, vertical_stress_pa: float):
    """Mandel's plane-strain skeleton on the run's grid (postproc.mandel_grid's reduction, the field
    extended to the walls): V(p) = A p + v0 and eps_zz(p) = e p + e0 (tension positive)."""
    lam = 2 * shear_modulus_pa * nu / (1 - 2 * nu)
    g = shear_modulus_pa
    c1 = 4 * g * (lam + g) / (lam + 2 * g)
    c2 = -2 * g / (lam + 2 * g)
    m = model.mass(grid, walls_m).toarray()
    v = m.sum(axis=1)
    e = -c2 * v / v.sum() / c1  # d eps_zz / dp
    e0 = -vertical_stress_pa / c1
    a = (m + 2 * g * np.outer(v, e)) / (lam + 2 * g)
    return a, 2 * g * e0 * v / (lam + 2 * g), e, e0


def same_discretisation(scene, model, calibration, und, times_s, measured: bool = True,
                        m_v_m2_n: float | None = None) -> Reference | None:
    """The run's grid, theta and times with a linear skeleton: Mandel's plane strain from E and nu,
    else the dry sample's measured storage (measured, where there is one) or m_v M (m_v_m2_n, by
    default the calibration's: a schedule step gives its own secant, with its undrained porosity
    and increment)."""
    kind = analytic(scene)
    theta = scene.dissipation.theta
    walls = und.walls_m
    grid = model.grid(walls)
    porosity = calibration.porosity if m_v_m2_n is None else und.porosity
    water = model.water_storage(grid, walls, porosity)
    flow = model.flow(grid, walls)
    if kind == "mandel":
        e_mod, nu = calibration.youngs_modulus_pa, calibration.poisson_ratio
        if not np.isfinite(e_mod):
            return None
        a, v0, e, e0 = mandel_volumes(model, grid, walls, e_mod / (2 * (1 + nu)), nu, und.increment_pa)
        p0 = np.linalg.solve(a + water.toarray(), -v0)
        ps = _steps(flow, a, water, p0, times_s, theta)
        settle = np.array([und.height_m * (e @ (p0 - p)) for p in ps])
        return Reference("mandel_grid (E, nu, the run's grid)", settle, np.array([model.centre_value(grid, p) for p in ps]),
                         p0)
    tie = model.tie(grid)  # the solver's unknowns: a measured storage is over them
    storage = calibration.grid_storage_m3_pa if measured else None
    if measured and storage and len(storage) == tie.shape[1]:
        s, label = np.asarray(storage, float), "the dry sample's measured storage (D M D, symmetric)"
    else:
        m_v = calibration.m_v_m2_n if m_v_m2_n is None else m_v_m2_n
        s, label = m_v * (tie.T @ model.mass(grid, walls) @ tie).toarray(), "m_v M (the dry m_v)"
    d_sigma = scene.load.stress_increment_pa if m_v_m2_n is None else und.increment_pa
    water_q = (tie.T @ water @ tie).tocsr()
    flow_q = _QFlow(flow, tie)
    q0 = np.linalg.solve(s + water_q.toarray(), s @ np.full(tie.shape[1], d_sigma))
    qs = _steps(flow_q, s, water_q, q0, times_s, theta)
    axis = load_axis(scene)
    area = np.prod([walls[2 * a + 1] - walls[2 * a] for a in range(3) if a != axis])
    settle = np.array([np.sum(s @ (q0 - q)) / area for q in qs])
    return Reference(label, settle, np.array([model.centre_value(grid, tie @ q) for q in qs]), tie @ q0)


class _QFlow:
    """The flow over the tie's unknowns: K_q = T^T K T, an unknown held when any of its nodes is."""

    def __init__(self, flow, tie):
        self.conductance_matrix = (tie.T @ flow.conductance_matrix @ tie).tocsr()
        self.fixed = np.asarray(tie.T @ flow.fixed.astype(float)).ravel() > 0
        self.free = ~self.fixed

    def held(self, q):
        out = np.array(q, float)
        out[self.fixed] = 0.0
        return out


def _mean_permeability_m_s(scene) -> float:
    """The scene's k, averaged over its values (NaN from a file: the closed forms take one k)."""
    k = scene.fluid.permeability_m_s
    return float("nan") if isinstance(k, Path) else float(np.asarray(k, float).mean())


def mandel_parameters(scene, calibration, und) -> dict:
    """G, nu, B (of the model: 1 / (1 + n C_w K_dr), K_dr = E / (3 (1 - 2 nu))), nu_u, c, a, p0."""
    e, nu = calibration.youngs_modulus_pa, calibration.poisson_ratio
    k_dr = e / (3 * (1 - 2 * nu))
    b = 1.0 / (1.0 + calibration.porosity * scene.fluid.water_compressibility_m2_n * k_dr)
    g = e / (2 * (1 + nu))
    nu_u = mandel.undrained_poisson_ratio(nu, b)
    k = _mean_permeability_m_s(scene)
    c = mandel.consolidation_coefficient(k, scene.fluid.water_unit_weight_n_m3, g, nu, b)
    a = 0.5 * (und.walls_m[1] - und.walls_m[0])
    return {"shear_modulus_pa": g, "nu": nu, "b": b, "nu_u": nu_u, "c_m2_s": c, "half_width_m": a,
            "p0_pa": mandel.initial_pressure_pa(und.increment_pa, nu, b)}


def closed_form(scene, model, calibration, und, times_s) -> Closed | None:
    kind = analytic(scene)
    t = np.asarray(times_s, float)
    if kind == "terzaghi" and np.isfinite(und.c_v_m2_s):
        d = drainage_path(scene, und.walls_m)
        tv = terzaghi.time_factor(t, und.c_v_m2_s, d)
        depth = 0.5 * (und.walls_m[2 * load_axis(scene) + 1] - und.walls_m[2 * load_axis(scene)])
        ratio = np.array([terzaghi.pore_pressure_ratio(depth / d, v) for v in tv])
        return Closed(kind, {"p_center_analytic_pa": und.u_initial_pa * ratio})
    if kind == "mandel" and np.isfinite(calibration.youngs_modulus_pa):
        mp = mandel_parameters(scene, calibration, und)
        tf = mandel.time_factor(t, mp["c_m2_s"], mp["half_width_m"])
        p0 = mp["p0_pa"]
        centre = p0 * mandel.centre_pressure_ratio(tf, mp["nu"], mp["nu_u"])
        g, nu, nu_u, s_v, h = mp["shear_modulus_pa"], mp["nu"], mp["nu_u"], und.increment_pa, und.height_m
        eps_u = mandel.undrained_vertical_strain(s_v, g, nu_u)
        settle = h * (mandel.vertical_strain(tf, s_v, g, nu, nu_u) - eps_u)
        s_final = h * (mandel.drained_vertical_strain(s_v, g, nu) - eps_u)
        peak, t_peak = mandel.mandel_cryer_peak(nu, nu_u)
        columns = {"time_factor_mandel": tf, "p_center_analytic_pa": centre, "settlement_analytic_m": settle}
        summary = {"mandel": {**mp, "peak_ratio": peak, "peak_time_factor": t_peak, "b_eq23": calibration.b_value,
                              "undrained_strain": eps_u}}
        if calibration.plane_strain_compliances_1_pa:
            columns_o, summary["mandel_orthotropic"] = _orthotropic(scene, calibration, und, t, mp["half_width_m"])
            columns.update(columns_o)
        return Closed(kind, columns, summary, s_final)
    if kind == "barron" and model.degree == 1 and len(model.drain_fractions) == 1:
        grid = model.grid(und.walls_m)
        r_w = drain_equivalent_radius_m(*grid.cell_size_m[:2])
        area = (und.walls_m[1] - und.walls_m[0]) * (und.walls_m[3] - und.walls_m[2])
        d_e = 2 * np.sqrt(area / np.pi)
        n = 0.5 * d_e / r_w
        c_h = terzaghi.consolidation_coefficient(float(np.mean(model.permeability_m_s)), calibration.m_v_m2_n,
                                                 scene.fluid.water_unit_weight_n_m3)
        th = barron.time_factor(t, c_h, d_e)
        u_h = barron.degree_equal_strain(th, n)
        return Closed(kind, {"time_factor_barron": th, "U_barron": u_h, "settlement_barron_m": und.s_final_m * u_h},
                      {"barron": {"drain_radius_m": r_w, "equivalent_diameter_m": d_e, "n": n,
                                  "mu": barron.mu_equal_strain(n), "c_h_m2_s": c_h}})
    return None


def _orthotropic(scene, calibration, und, times_s, half_width_m: float):
    """Mandel's solution for the skeleton's own measured plane-strain compliances
    (postproc/mandel_orthotropic.py): stages.csv's columns and the summary's parameters."""
    a11, a13, a33 = calibration.plane_strain_compliances_1_pa
    k = _mean_permeability_m_s(scene)
    m = OrthotropicMandel(a11, a13, a33, calibration.porosity * scene.fluid.water_compressibility_m2_n,
                          k / scene.fluid.water_unit_weight_n_m3, half_width_m)
    s_v, h = und.increment_pa, und.height_m
    tf = m.time_factor(times_s)
    p0 = m.initial_pressure_pa(s_v)
    eps_u = m.undrained_vertical_strain(s_v)
    peak, t_peak = m.peak()
    columns = {"time_factor_mandel_orthotropic": tf, "p_center_orthotropic_pa": p0 * m.centre_pressure_ratio(tf),
               "settlement_orthotropic_m": h * (m.vertical_strain(tf, s_v) - eps_u)}
    return columns, {"a11_1_pa": a11, "a13_1_pa": a13, "a33_1_pa": a33, "ratio": m.ratio,
                     "c_m2_s": m.consolidation_coefficient_m2_s, "p0_pa": p0, "peak_ratio": peak,
                     "peak_time_factor": t_peak, "s_final_m": h * (a33 * s_v - eps_u),
                     "reciprocity_error": calibration.compliance_reciprocity_error}


def mandel_checks(rows, und, closed, s_final_m: float) -> dict:
    """Issue 20's Mandel checks, in units of the closed form's p0: the undrained centre pressure
    against p0 = B (1 + nu_u) d_sigma / 3, the centre pressure at every stage, its peak (above the
    undrained value, and against the closed form's), the plates' settlement in units of its final."""
    mp = closed.summary["mandel"]
    p0 = mp["p0_pa"]
    centre = rows["p_center_pa"].to_numpy()
    peak = float(centre.max())
    settle = np.abs(rows["settlement_m"] - rows["settlement_analytic_m"]) / s_final_m
    return {"mandel_p0_dem_pa": und.p_center_pa, "mandel_p0_error": abs(und.p_center_pa - p0) / p0,
            "mandel_centre_max_error": float(np.max(np.abs(centre - rows["p_center_analytic_pa"]) / p0)),
            "mandel_peak_over_undrained": peak / und.p_center_pa,
            "mandel_peak_dem_over_p0": peak / p0, "mandel_peak_error": abs(peak / p0 - mp["peak_ratio"]),
            "mandel_peak_time_s": float(rows["time_s"].to_numpy()[int(np.argmax(centre))]),
            "mandel_settlement_max_error": float(settle.max()),
            "mandel_settlement_rms_error": float(np.sqrt(np.mean(settle**2))), **_orthotropic_checks(rows, und, closed)}


def _orthotropic_checks(rows, und, closed) -> dict:
    """The same checks against the skeleton's own compliances' closed form (where measured)."""
    mo = closed.summary.get("mandel_orthotropic")
    if not mo:
        return {}
    p0 = mo["p0_pa"]
    centre = rows["p_center_pa"].to_numpy()
    settle = np.abs(rows["settlement_m"] - rows["settlement_orthotropic_m"]) / mo["s_final_m"]
    return {"mandel_orthotropic_p0_error": abs(und.p_center_pa - p0) / p0,
            "mandel_orthotropic_centre_max_error": float(np.max(np.abs(centre - rows["p_center_orthotropic_pa"]) / p0)),
            "mandel_orthotropic_peak_error": abs(float(centre.max()) / p0 - mo["peak_ratio"]),
            "mandel_orthotropic_settlement_max_error": float(settle.max()),
            "mandel_orthotropic_settlement_rms_error": float(np.sqrt(np.mean(settle**2)))}


def _values(grid, p) -> np.ndarray:
    """The field at the nodes (Q1: the nodal values; quadratic: the spline at its Greville points)."""
    return grid.shape(grid.node_positions_m()) @ np.asarray(p, float)


def _analytic_at(scene, und, closed, x, index) -> np.ndarray:
    """The closed form's p at the points x (N x 3) at stage `index` (1-based; 0: the undrained state)."""
    kind = closed.kind if closed is not None else None
    if kind == "mandel":
        mp = closed.summary["mandel"]
        if index == 0:
            return np.full(len(x), mp["p0_pa"])
        centre = 0.5 * (und.walls_m[0] + und.walls_m[1])
        xi = np.clip(np.abs(x[:, 0] - centre) / mp["half_width_m"], 0, 1)
        tf = closed.columns["time_factor_mandel"][index - 1]
        return mp["p0_pa"] * mandel.pressure_ratio(xi, tf, mp["nu"], mp["nu_u"])
    if kind == "terzaghi":
        if index == 0:
            return np.full(len(x), und.u_initial_pa)
        axis = load_axis(scene)
        d = drainage_path(scene, und.walls_m)
        drained = scene.fluid.drained()
        lo, hi = und.walls_m[2 * axis], und.walls_m[2 * axis + 1]
        depth = x[:, axis] - lo if drained == [("xlo", "ylo", "zlo")[axis]] else hi - x[:, axis]
        tv = float(terzaghi.time_factor(scene_time(closed, index), und.c_v_m2_s, d))
        return und.u_initial_pa * terzaghi.pore_pressure_ratio(np.clip(depth / d, 0, 2), tv)
    return np.full(len(x), np.nan)


def scene_time(closed, index) -> float:
    return closed.columns["time_s"][index - 1]


def field_table(scene, model, und, stages, closed) -> pd.DataFrame:
    """stage, time_s, node, x_m, y_m, z_m, p_pa (and p_analytic_pa): stage 0 the undrained state."""
    if closed is not None:
        closed.columns.setdefault("time_s", [s.time_s for s in stages])
    frames = []
    for index, (box, p, t) in enumerate([(und.grid_box_m, und.nodal_pressure_pa, 0.0)]
                                        + [(s.grid_box_m, s.nodal_pressure_pa, s.time_s) for s in stages]):
        grid = model.grid(_walls_of(model, box))
        x = grid.node_positions_m()
        frame = pd.DataFrame({"stage": index, "time_s": t, "node": np.arange(grid.n_nodes), "x_m": x[:, 0],
                              "y_m": x[:, 1], "z_m": x[:, 2], "p_pa": _values(grid, p)})
        if closed is not None and closed.kind in ("terzaghi", "mandel"):
            frame["p_analytic_pa"] = _analytic_at(scene, und, closed, x, index)
        frames.append(frame)
    if closed is not None:
        closed.columns.pop("time_s", None)
    return pd.concat(frames, ignore_index=True)


def _walls_of(model, box_m) -> list[float]:
    """The walls whose grid is box_m (the insets undone)."""
    return [b - i if k % 2 == 0 else b + i for k, (b, i) in enumerate(zip(box_m, model.insets_m))]


def write_vtk(directory: Path, scene, model, und, stages) -> list[Path]:
    """field/stage_NNN.vtk: each state's field at the nodes as a legacy VTK structured grid
    (x fastest; stage_000 the undrained state)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for index, (box, p) in enumerate([(und.grid_box_m, und.nodal_pressure_pa)]
                                     + [(s.grid_box_m, s.nodal_pressure_pa) for s in stages]):
        grid = model.grid(_walls_of(model, box))
        nf = grid.functions
        x = grid.node_positions_m().reshape(*nf, 3).transpose(2, 1, 0, 3).reshape(-1, 3)
        values = _values(grid, p).reshape(nf).transpose(2, 1, 0).ravel()
        lines = ["# vtk DataFile Version 3.0", f"porewater field stage {index}", "ASCII", "DATASET STRUCTURED_GRID",
                 f"DIMENSIONS {nf[0]} {nf[1]} {nf[2]}", f"POINTS {len(x)} double"]
        lines += [f"{a!r} {b!r} {c!r}" for a, b, c in x.tolist()]
        lines += [f"POINT_DATA {len(x)}", "SCALARS p_pa double 1", "LOOKUP_TABLE default"]
        lines += [repr(float(v)) for v in values]
        path = directory / f"stage_{index:03d}.vtk"
        path.write_text("\n".join(lines) + "\n")
        paths.append(path)
    return paths
