"""Scene files: TOML in decks/, validated into typed, SI-unit models before any DEM step.

Every key carries a description and a unit (`run.py keys` prints them); docs/method.md
gives the equations behind them."""
from __future__ import annotations

import re
import tomllib
from pathlib import Path
from types import UnionType
from typing import Annotated, Literal, Union, get_args, get_origin

import numpy as np
from pydantic import BaseModel, Field, ValidationError, model_validator

from postproc import geometry, terzaghi

from .keys import Count, key
from .keys import Section as _Section
from .scene_checks import MAX_OVERLAP_RATIO, scene_needs
from .shear_keys import Shear

DECKS = Path(__file__).resolve().parent.parent / "decks"


class SceneError(ValueError):
    """Bad scene input: the message names the file, the key and what is expected."""




class LatticePacking(_Section):
    """Regular packing: simple-cubic lattice of touching spheres (Table 1)."""
    kind: Literal["lattice"] = key("lattice", "packing kind: a simple-cubic lattice of touching spheres")
    lattice: tuple[Count, Count, Count] = key(description="spheres along x, y and z (Table 1: 25 x 25 x 5)")
    radius_m: float = key(description="sphere radius (Table 1)", unit="m", gt=0)
    density_kg_m3: float = key(description="grain density (Table 1)", unit="kg/m3", gt=0)

    @property
    def n_particles(self) -> int:
        return self.lattice[0] * self.lattice[1] * self.lattice[2]

    def radii(self) -> np.ndarray:
        return np.full(self.n_particles, self.radius_m)

    @property
    def mean_radius_m(self) -> float:
        return self.radius_m

    @property
    def rows(self) -> int:
        return self.lattice[2]


NOMINAL_POROSITY = 0.42  # a compacted packing of equal spheres: geometry checks only


class RadiusDistribution(_Section):
    """Polydisperse spheres: radii uniform between two values, or a list of radii with their
    number or mass fractions; drawn with the packing's seed."""
    kind: Literal["uniform", "discrete"] = key(description="uniform between min_m and max_m, or discrete radii_m")
    min_m: float | None = key(None, "uniform: smallest radius", unit="m", gt=0)
    max_m: float | None = key(None, "uniform: largest radius", unit="m", gt=0)
    radii_m: list[Annotated[float, Field(gt=0)]] | None = key(None, "discrete: the radii", unit="m")
    fractions: list[Annotated[float, Field(gt=0)]] | None = key(None, "discrete: their fractions (normalised)")
    by: Literal["number", "mass"] = key("number", "discrete: fractions by number of spheres or by mass")

    @model_validator(mode="after")
    def _complete(self):
        if self.kind == "uniform":
            if self.min_m is None or self.max_m is None or not self.min_m < self.max_m:
                raise ValueError("a uniform radius_distribution needs min_m < max_m")
        elif self.radii_m is None or self.fractions is None or len(self.radii_m) != len(self.fractions):
            raise ValueError("a discrete radius_distribution needs radii_m and as many fractions")
        return self

    def draw(self, n: int, seed: int) -> np.ndarray:
        """n radii (m), the same for the same seed."""
        rng = np.random.default_rng(seed)
        if self.kind == "uniform":
            return rng.uniform(self.min_m, self.max_m, n)
        radii, w = np.asarray(self.radii_m), np.asarray(self.fractions, float)
        if self.by == "mass":
            w = w / radii**3  # a sphere's mass grows with r^3: the number fraction is the mass fraction over it
        counts = np.floor(n * w / w.sum()).astype(int)
        counts[np.argmax(w)] += n - counts.sum()  # the rounding's remainder to the commonest size
        return rng.permutation(np.repeat(radii, counts))

    @property
    def mean_m(self) -> float:
        if self.kind == "uniform":
            return 0.5 * (self.min_m + self.max_m)
        w = np.asarray(self.fractions, float) / (np.asarray(self.radii_m) ** 3 if self.by == "mass" else 1.0)
        return float(np.sum(w * np.asarray(self.radii_m)) / w.sum())


class RandomPacking(_Section):
    """Irregular packing (Table 3), cached by its parameters (runs/.packings or
    $POREWATER_CACHE). generator "geometric" (default): random centres in the box the porosity
    target sets, their overlaps minimised (porewater.sphere_packing), then seated; a target
    denser than the box can hold is refused at once with the range it can reach. generator
    "compaction": random insertion, 1D compaction by the top wall with a reduced friction, and
    re-seating with the scene's friction; give porosity_target (the friction is searched) or
    compaction_friction."""
    kind: Literal["random"] = key(description="packing kind: a random packing (Table 3)")
    generator: Literal["geometric", "compaction"] = key(
        "geometric", "geometric: overlap minimisation at the target porosity (seconds); compaction: insertion and "
        "1D compaction at a reduced friction (the earlier protocol, minutes)")
    n_particles: int = key(description="number of spheres (Table 3: 3879)", ge=8)
    porosity_target: float | None = key(
        None, "porosity (Eqs 45-52) of the packing: the geometric generator's box, or the compaction's target",
        ge=0.30, le=0.55)
    porosity_tolerance: float = key(0.002, "compaction: accepted |porosity - porosity_target|", gt=0.0, le=0.02)
    compaction_friction: float | None = key(
        None, "compaction: the contact friction during the 1D compaction, instead of a porosity target (at most "
        "contact.friction)", ge=0.01, le=1.0)
    seed: int = key(1, "random seed of the positions (and of the radii, for a distribution)", ge=1)
    base_m: tuple[Annotated[float, Field(gt=0)], Annotated[float, Field(gt=0)]] = key(
        description="oedometer length and width (Table 3: 75 x 75 mm)", unit="m")
    radius_m: float | None = key(None, "sphere radius (Table 3), or give radius_distribution", unit="m", gt=0)
    radius_distribution: RadiusDistribution | None = key(None, "polydisperse radii instead of radius_m")
    density_kg_m3: float = key(description="grain density (Table 3)", unit="kg/m3", gt=0)
    insertion_porosity: float = key(0.8, "compaction: porosity of the box the spheres are first inserted into "
                                    "(raise it when not all spheres fit)", gt=0.55, lt=0.95)

    def radii(self) -> np.ndarray:
        """Every sphere's radius (m)."""
        if self.radius_distribution is None:
            return np.full(self.n_particles, self.radius_m)
        return self.radius_distribution.draw(self.n_particles, self.seed)

    @property
    def mean_radius_m(self) -> float:
        return self.radius_m if self.radius_distribution is None else self.radius_distribution.mean_m

    @property
    def height_estimate_m(self) -> float:
        solids = geometry.grain_volume(self.radii())
        porosity = NOMINAL_POROSITY if self.porosity_target is None else self.porosity_target
        return solids / (1.0 - porosity) / (self.base_m[0] * self.base_m[1])

    @property
    def rows(self) -> int:
        """Mean particle diameters that fit in the sample height."""
        return int(self.height_estimate_m / (2 * self.mean_radius_m))

    @model_validator(mode="after")
    def _fits(self):
        if (self.radius_m is None) == (self.radius_distribution is None):
            raise ValueError("give exactly one of radius_m and radius_distribution")
        if self.generator == "geometric":
            if self.porosity_target is None or self.compaction_friction is not None:
                raise ValueError("the geometric generator needs porosity_target and no compaction_friction")
        else:
            if (self.porosity_target is None) == (self.compaction_friction is None):
                raise ValueError("give exactly one of porosity_target and compaction_friction")
            if self.radius_distribution is not None:
                raise ValueError("radius_distribution needs generator = \"geometric\" (the compaction inserts "
                                 "equal spheres)")
        r = self.mean_radius_m
        if min(self.base_m) < 4 * r:
            raise ValueError(f"base_m {self.base_m} is narrower than two particle diameters")
        if self.height_estimate_m < 4 * r:
            raise ValueError(f"{self.n_particles} particles make a sample "
                             f"{self.height_estimate_m * 1e3:.2f} mm high, under two diameters")
        return self


class DataPacking(_Section):
    """A packing of one's own: a LAMMPS data file (atom_style sphere, Atoms section `id type
    diameter density x y z`, from YADE, LIGGGHTS or LAMMPS: docs/packings.md), the walls placed
    around it (its spheres' bounding box, or walls_m), then seated as any other packing."""
    kind: Literal["data"] = key(description="packing kind: spheres from a LAMMPS data file")
    data_file: Path = key(description="the data file; a relative path is from the scene file's folder")
    walls_m: tuple[float, float, float, float, float, float] | None = key(
        None, "walls xlo xhi ylo yhi zlo zhi; default the spheres' bounding box", unit="m")

    def spheres(self):
        """(positions (N x 3, m), radii (N, m), density (kg/m3)), read once and checked."""
        from .data_file import read_spheres

        return read_spheres(self.data_file)

    def radii(self) -> np.ndarray:
        return self.spheres()[1]

    @property
    def n_particles(self) -> int:
        return len(self.radii())

    @property
    def density_kg_m3(self) -> float:
        return self.spheres()[2]

    @property
    def mean_radius_m(self) -> float:
        return float(np.mean(self.radii()))

    def walls(self) -> list[float]:
        if self.walls_m is not None:
            return list(self.walls_m)
        x, r, _ = self.spheres()
        return [float(v) for a in range(3) for v in (np.min(x[:, a] - r), np.max(x[:, a] + r))]

    @property
    def rows(self) -> int:
        w = self.walls()
        return int((w[5] - w[4]) / (2 * self.mean_radius_m))

    @model_validator(mode="after")
    def _fits(self):
        from .data_file import check_fit

        x, r, _ = self.spheres()
        check_fit(x, r, self.walls(), MAX_OVERLAP_RATIO)
        return self


class Contact(_Section):
    law: Literal["hooke", "hertz"] = key(
        "hooke", "solid contact law: hooke (the paper's linear springs, gran/hooke/history) or hertz (Hertz-Mindlin, "
        "gran/hertz/history, from the grains' Young's modulus and Poisson's ratio: m_v falls with stress, "
        "docs/method.md s.10)")
    ball_normal_stiffness_n_m: float | None = key(
        None, "hooke: a ball's normal stiffness K_ball, as PFC gives it (Tables 1, 3); a ball-ball contact has "
        "K_ball/2", unit="N/m", gt=0)
    ball_stiffness_ratio: float = key(1.0, "hooke: K_n / K_s of a ball (Tables 1, 3)", gt=0)
    wall_normal_stiffness_n_m: float | None = key(
        None, "hooke: a wall's normal stiffness K_wall (Tables 1, 3); a ball-wall contact has K_ball K_wall / "
        "(K_ball + K_wall). hertz: the linear ball-wall contact stiffness itself (default: the Hertz tangent "
        "stiffness against a rigid wall at the largest expected contact force, docs/method.md s.10)",
        unit="N/m", gt=0)
    wall_stiffness_ratio: float = key(1.0, "K_n / K_s of a wall (Tables 1, 3): recorded, not used (the walls "
                                      "are frictionless)", gt=0)
    youngs_modulus_pa: float | None = key(None, "hertz: the grains' Young's modulus E", unit="Pa", gt=0)
    poisson_ratio: float | None = key(None, "hertz: the grains' Poisson's ratio nu", ge=0, lt=0.5)
    friction: float = key(0.5, "ball-ball Coulomb friction coefficient (Tables 1, 3)", ge=0)
    wall_water: Literal["rigid", "series"] = key(
        "rigid", "water stiffness of a ball-wall contact: rigid (K_w) or series (Eq 18 with K_wall; cannot "
        "reach Table 2's B, docs/method.md)")
    rolling_friction: float = key(
        0.0, "hertz: the rolling resistance's coefficient mu_roll of LAMMPS's pair granular (rolling sds: the "
        "rolling torque is capped at mu_roll R* F_n, R* = R/2 between equal spheres); 0 leaves rolling resistance "
        "out. One MPI process (a defect of the wheel's history transfer, docs/method.md s.11)", ge=0)
    rolling_stiffness: float | None = key(
        None, "hertz: the rolling spring k_roll of rolling sds, a torque k_roll R*^2 per radian of relative "
        "rolling (default: Mindlin's tangential stiffness at the typical contact force p d^2, docs/method.md s.11)",
        unit="N/m", gt=0)

    @model_validator(mode="after")
    def _law_keys(self):
        if self.law == "hooke":
            missing = [k for k in ("ball_normal_stiffness_n_m", "wall_normal_stiffness_n_m") if getattr(self, k) is None]
            if missing:
                raise ValueError("contact.law = \"hooke\" needs " + " and ".join(f"contact.{k}" for k in missing))
            foreign = [k for k in ("youngs_modulus_pa", "poisson_ratio") if getattr(self, k) is not None]
        else:
            missing = [k for k in ("youngs_modulus_pa", "poisson_ratio") if getattr(self, k) is None]
            if missing:
                raise ValueError("contact.law = \"hertz\" needs " + " and ".join(f"contact.{k}" for k in missing)
                                 + " (the Hertz-Mindlin stiffnesses follow from them)")
            foreign = ["ball_normal_stiffness_n_m"] if self.ball_normal_stiffness_n_m is not None else []
            if self.ball_stiffness_ratio != 1.0:  # Mindlin's ratio follows from nu
                foreign.append("ball_stiffness_ratio")
        if self.law == "hooke" and (self.rolling_friction > 0 or self.rolling_stiffness is not None):
            foreign.append("rolling_friction" if self.rolling_friction > 0 else "rolling_stiffness")
        if self.law == "hertz" and self.rolling_stiffness is not None and self.rolling_friction == 0:
            raise ValueError("contact.rolling_stiffness needs contact.rolling_friction > 0 (with mu_roll 0 the rolling "
                             "spring carries no torque)")
        if foreign:
            raise ValueError(f"contact.law = \"{self.law}\" does not use " + " or ".join(f"contact.{k}" for k in foreign)
                             + ": remove it")
        return self


class Load(_Section):
    seating_stress_pa: float = key(description="isotropic seating stress on all walls, dry (paper: 10 kPa)",
                                   unit="Pa", gt=0)
    stress_increment_pa: float | None = key(None, "vertical total-stress increment of the undrained loading (paper: "
                                            "0.1 MPa; required but in a triaxial test, [shear])", unit="Pa", gt=0)
    gravity_m_s2: float = key(0.0, "gravitational acceleration (Tables 1, 3: 9.8); 0 leaves gravity out",
                              unit="m/s2", ge=0)
    b_value: Literal["eq23", "1d"] | Annotated[float, Field(gt=0, lt=1)] = key(
        "eq23", "undrained target B: eq23 (Eq 23 with C_s), 1d (Eq 23 with m_v) or a number")
    schedule_pa: list[Annotated[float, Field(gt=0)]] | None = key(
        None, "an incremental oedometer test (docs/method.md s.10): the vertical total stresses after seating, in "
        "order, each step loaded undrained and then consolidated in darcy mode over its own times (a decrease is "
        "an unload step); needs water.model = \"pressure\" and dissipation.mode = \"darcy\"", unit="Pa",
        min_length=1)
    step_stages: int = key(16, "schedule: consolidation times (darcy stages) per load step", ge=6, le=200)
    step_first_time_factor: float = key(
        0.01, "schedule: T_v = c_v t / d^2 (Eq 41) of a step's first time, c_v the step's estimate", gt=0, le=0.05)
    step_final_degree: float = key(
        0.999, "schedule: Terzaghi's U (Eq 44) at a step's last time from the step's c_v estimate; the times are "
        "log-spaced between", ge=0.99, lt=1)
    face: Literal["xlo", "xhi", "ylo", "yhi", "zlo", "zhi"] = key(
        "zhi", "the loaded face: servoed to seating + increment in the undrained loading and held there (the "
        "oedometer on its side: xhi), its opposite face fixed")
    held_faces: list[Literal["xlo", "xhi", "ylo", "yhi", "zlo", "zhi"]] = key(
        [], "faces held at the seating (confining) total stress through the protocol instead of fixed (Mandel's "
        "drained sides)")
    face_control: Literal["stress", "force"] = key(
        "stress", "the loaded face holds its total stress, or the total force that stress makes on its area at "
        "the undrained loading's start (a rigid plate under a constant load: Mandel)")

    @model_validator(mode="after")
    def _steps_change(self):
        if self.schedule_pa:
            previous = self.seating_stress_pa
            for i, value in enumerate(self.schedule_pa):
                if value == previous:
                    raise ValueError(f"load.schedule_pa[{i}] = {value:g} Pa repeats the stress before it: every step "
                                     "must change the vertical stress")
                previous = value
        return self


Permeability = Annotated[float, Field(gt=0)]
FaceName = Literal["xlo", "xhi", "ylo", "yhi", "zlo", "zhi"]


class Fluid(_Section):
    permeability_m_s: Permeability | list[Permeability] | Path | None = key(
        None, "hydraulic conductivity k (Tables 2, 4): one value, or one per layer, layer 1 (the top) first (a "
        "layered soil; darcy mode only); with fluid.grid_cells one per z cell, top first, or a file (.npy of shape "
        "grid_cells, or text of nx ny nz values in x, y, z order; a relative path is from the scene file's "
        "folder); required but in a triaxial test", unit="m/s")
    drainage: Literal["top", "bottom", "both"] = key(
        "top", "drained face(s): top, bottom or both (double drainage: drainage path H/2, Eq 41)")
    water_compressibility_m2_n: float = key(description="compressibility of water C_w (Tables 1, 3)",
                                            unit="m2/N", gt=0)
    water_unit_weight_n_m3: float = key(description="unit weight of water gamma_w (Tables 2, 4)",
                                        unit="N/m3", gt=0)
    grid_cells: tuple[Count, Count, Count] | None = key(
        None, "the pore pressure as a field on a grid of nx x ny x nz cells spanning the walls (docs/method.md "
        "s.12; water.model = \"pressure\"); without it, the layers of dissipation.layers (s.7)")
    grid_shape: Literal["q1", "quadratic"] = key(
        "q1", "grid: shape functions, trilinear (q1, nodal values) or quadratic B-splines (C1)")
    grain_average: bool = key(True, "grid: the pressure gradient a grain feels averaged over the cube of its "
                              "volume (no jump as it crosses a cell face), else taken at its centre")
    drained_boundary: Literal["cell_centres", "wall", "grain_centres"] = key(
        "cell_centres", "grid: the nodes at the cells' centres, a drained face reached through its half cell and "
        "each wall feeling the field beside it (cell_centres: the finite-volume form's boundary), or nodes at the "
        "walls with p = 0 held at a drained wall (wall) or at the centres of the grains against it (grain_centres, "
        "the grid inset by the mean radius; the wall feels p there, 0); docs/method.md s.12")
    grain_weights: Literal["uniform", "local"] = key(
        "uniform", "grid: the mixture volume w_g each grain stands for: V_g / (1 - n) (uniform), or each node's "
        "int N_i dV shared by its grains (local: a grain where the packing is sparse, against a wall, stands for "
        "more; with cell_centres it hands the strip beside a wall to grains that feel a gradient: docs/method.md s.12)")
    face_loads: Literal["consistent", "exact"] = key(
        "exact", "grid: each wall's load int p dA alone, or plus what the grains' quadrature leaves of each node's "
        "gradient (consistent: the field's net force on grains and walls zero for every p; always with two "
        "opposite walls servoed, between which a net force would drift the sample; docs/method.md s.12)")
    drained_faces: list[FaceName] | None = key(
        None, "grid: the faces the water leaves through (p = 0), any of xlo xhi ylo yhi zlo zhi; default "
        "fluid.drainage's (top: zhi, bottom: zlo, both)")
    drain_xy_m: list[tuple[float, float]] | None = key(
        None, "grid: vertical line drains held at p = 0 through the whole height, each at (x, y) from the "
        "walls' xlo, ylo before seating, on a node column (q1); its effective radius is 0.1146 cell widths "
        "(docs/method.md s.12)", unit="m")
    density_kg_m3: float | None = key(
        None, "the pore water's density: with gravity the skeleton carries its buoyant weight (rho_s - rho_w) V g "
        "and the field is the excess pore pressure", unit="kg/m3", gt=0)

    @property
    def grid(self) -> bool:
        return self.grid_cells is not None

    def drained(self) -> list[str]:
        """The drained faces (fluid.drained_faces, or fluid.drainage's)."""
        if self.drained_faces is not None:
            return list(self.drained_faces)
        return {"top": ["zhi"], "bottom": ["zlo"], "both": ["zlo", "zhi"]}[self.drainage]

    compressibility_1_pa: float | None = key(
        None, "triaxial: the sealed cell's pore fluid compressibility C_f (default water_compressibility_m2_n, the "
        "water's: a stiff fluid; larger values model a partly saturated or compliant cell)", unit="1/Pa", gt=0)

    def cell_compressibility_1_pa(self) -> float:
        """C_f of a triaxial test's sealed cell."""
        return self.water_compressibility_m2_n if self.compressibility_1_pa is None else self.compressibility_1_pa


class Water(_Section):
    model: Literal["springs", "pressure"] = key(
        "pressure", "pore water as one pore pressure per layer, a field that pushes on grains only through its "
        "gradient (docs/method.md s.7), or as the paper's contact springs (per-particle K_w, Eqs 17-20; the "
        "paper's scenes name them: validated on the regular lattice and the compaction protocol's dense packings)")


class Dissipation(_Section):
    layers: int = key(1, "layers of equal thickness, layer 1 at the top (Figs 12, 17); a grid has none", ge=1)
    times_s: list[Annotated[float, Field(gt=0)]] | None = key(
        None, "stage times after the undrained loading (required without load.schedule_pa; a schedule's steps take "
        "their own)", unit="s", min_length=1)
    mode: Literal["terzaghi", "darcy"] = key(
        "terzaghi", "terzaghi: each stage's layer pore pressures set to Eq 40 (the paper); darcy: each interval "
        "one theta-step of Darcy flow between the layers solved with the DEM (a prediction, docs/method.md s.8)")
    theta: float = key(0.55, "darcy: time weighting of the step, 1 backward Euler, 0.5 Crank-Nicolson (0.55: a "
                       "little damping of the stiff modes Crank-Nicolson leaves oscillating)", ge=0.5, le=1)
    balance_tolerance: float = key(
        1e-3, "darcy: each layer's water-balance residual below this, as a pressure error over u_i "
        "(|r_L| <= tolerance m_v V_L u_i)", gt=0, lt=0.1)
    pore_pressure_measure: Literal["vertical", "mean"] = key(
        "vertical", "layer pore pressure from the water stress (Eq 36): its zz component or a third of its "
        "trace (Eq 17)")
    tolerance: float = key(0.005, "relative layer tolerance |u/u0 - alpha| <= tolerance alpha (Eq 38)",
                           gt=0, lt=1)
    absolute_floor: float = key(5e-4, "absolute layer tolerance |u/u0 - alpha| <= floor, for targets alpha "
                                "near zero", gt=0, lt=1)
    max_iterations: int = key(16, "most DEM equilibrations of one stage's layer solve", ge=1)
    stall_iterations: int = key(2, "trials without a 3 % better residual before the layer solver gives up "
                                "(best_attainable)", ge=1)
    solver: Literal["broyden", "bisection"] = key(
        "broyden", "layer solver: broyden (all layers together) or bisection (the paper's Eqs 37-38)")
    lattice_predictor: bool = key(
        True, "lattice scenes (broyden): solve each stage's layers on the spring chain's closed form first and "
        "confirm with one DEM equilibrium (docs/method.md s.3)")
    trial_start: Literal["stage", "previous_trial"] = key(
        "previous_trial", "where each solver trial starts: the stage's state (frictional packings) or the "
        "previous trial")
    split_length_diameters: float | None = key(
        None, "grid, darcy: the fixed-stress split's stabilisation S_fs = m_v (M + l^2 L), l this many mean grain "
        "diameters: the drained storage for fields smoother than l, stiffer for the grain-scale modes whose DEM "
        "response is grain rearrangement (docs/method.md s.12); default 1 for random and data packings, 0 for a "
        "lattice (its rows' response is the chains' exact m_v M)", ge=0)

    @model_validator(mode="after")
    def _increasing(self):
        if self.times_s and any(b <= a for a, b in zip(self.times_s, self.times_s[1:])):
            raise ValueError("times_s must be strictly increasing")
        return self


class Undrained(_Section):
    tolerance: float = key(5e-4, "relative tolerance |u/increment - B| / B of the undrained K_w iteration",
                           gt=0, lt=0.05)
    max_iterations: int = key(10, "most K_w iterations of the undrained phase", ge=1)


class Dem(_Section):
    timestep_safety: float = key(0.6, "time step as a fraction of the stiffest contact's sqrt(m/k)", gt=0, le=1)
    timestep_s: float | None = key(None, "a fixed time step instead (above the stable limit: an error)",
                                   unit="s", gt=0)
    local_damping: float = key(0.7, "Cundall local damping coefficient (fix damping/cundall)", ge=0, lt=1)
    unbalanced_ratio: float = key(1e-4, "equilibrium: mean unbalanced force over mean wall contact force "
                                  "below this", gt=0)
    servo_tolerance: float = key(2e-4, "equilibrium: |sigma - target| / target on every servoed wall below "
                                 "this", gt=0)
    servo_gain: float = key(0.5, "PFC servo factor a in G = a A / (k_c N_c dt)", gt=0, le=1)
    check_every: int = key(25, "steps between equilibrium checks (and unbalanced-force tallies)", ge=1)
    consecutive_checks: int = key(1, "equilibrium: consecutive checks that must meet the criterion, so that "
                                  "a passing dip of an oscillation does not end a stage", ge=1)
    unbalanced_reference: Literal["contact", "solid"] = key(
        "contact", "equilibrium: the unbalanced force over the mean wall contact force (solid + water "
        "springs), or over its solid part alone (stages.csv's unbalanced_ratio is the contact one either way)")
    max_steps: int = key(200_000, "most DEM steps of one equilibration; more is an error naming the stage",
                         ge=1)
    neighbor_skin_fraction: float = key(0.1, "neighbour-list skin as a fraction of the radius", gt=0)
    field_ramp_steps: int = key(
        0, "grid: DEM steps over which a change of the nodal pressures is ramped in before equilibrium is "
        "checked (0: at once; a ramp with a servoed wall lets the wall load the skeleton before the field "
        "arrives)", ge=0)
    field_skin_radii: float = key(
        0.01, "grid: a grain's field operator (its weight and averaged shape-function gradients) is kept until "
        "the grain moves this many radii along an axis, or the grid's bounds move as far (fix water/field "
        "skin; 0: evaluated at every step; the volume changes and the field's work stay each other's "
        "transpose either way, docs/method.md s.12)", ge=0, lt=1)
    # Pseudo-static stages: masses only change the path to equilibrium (docs/method.md).
    density_scaling: bool = key(False, "scale a wet particle's mass with its water stiffness, "
                                "m (1 + 2 K_w / K_ball), so the time step stays the dry one")


class Output(_Section):
    dump: bool = key(True, "write a LAMMPS dump of every particle at the end of each stage (OVITO opens it)")


Packing = Annotated[LatticePacking | RandomPacking | DataPacking, Field(discriminator="kind")]


class Scene(_Section):
    name: str = key(description="scene name (default: the file's stem)")
    description: str = key("", "what the scene is")
    packing: Packing = key(description="the sample")
    contact: Contact = key(description="contact law")
    load: Load = key(description="loading")
    fluid: Fluid = key(description="pore water and drainage")
    water: Water = key(Water(), "how the pore water acts on the grains")
    dissipation: Dissipation = key(Dissipation(), "consolidation stages")
    shear: Shear | None = key(None, "a triaxial test instead of a consolidation (docs/method.md s.11)")
    undrained: Undrained = key(Undrained(), "undrained phase")
    dem: Dem = key(Dem(), "DEM numerics")
    output: Output = key(Output(), "outputs")

    @model_validator(mode="after")
    def _between_sections(self):
        scene_needs(self)
        return self

    @property
    def n_particles(self) -> int:
        return self.packing.n_particles

    def permeability_layers(self) -> list[float]:
        """k per layer, layer 1 on top (per z cell with a grid; a file's field: not layers)."""
        k = self.fluid.permeability_m_s
        if isinstance(k, Path):
            raise ValueError("fluid.permeability_m_s is a file: a field, not layers")
        n = self.fluid.grid_cells[2] if self.fluid.grid else self.dissipation.layers
        return list(k) if isinstance(k, list) else [k] * n

    def consolidation_coefficient(self, m_v_m2_n: float) -> float:
        """c_v = k / (m_v gamma_w) (Eq 41); NaN for a layered permeability (no single c_v)."""
        if isinstance(self.fluid.permeability_m_s, Path):
            return float("nan")
        k = self.permeability_layers()
        if len(set(k)) > 1:
            return float("nan")
        return terzaghi.consolidation_coefficient(k[0], m_v_m2_n, self.fluid.water_unit_weight_n_m3)


def scene_keys() -> list[dict]:
    """Every scene key: dotted name, the packing kind it applies to, type, default, unit and
    description (`run.py keys`)."""
    rows = []

    def walk(model: type[BaseModel], prefix: str, applies: str = "") -> None:
        for name, field in model.model_fields.items():
            if model is Scene and name == "packing":
                for kind in (LatticePacking, RandomPacking, DataPacking):
                    walk(kind, "packing.", get_args(kind.model_fields["kind"].annotation)[0])
                continue
            sub = field.annotation
            models = [a for a in (get_args(sub) or (sub,)) if isinstance(a, type) and issubclass(a, BaseModel)]
            if models:  # a section, or an optional one
                walk(models[0], f"{prefix}{name}.", applies)
                continue
            extra = field.json_schema_extra or {}
            rows.append({"key": prefix + name, "packing": applies,
                         "type": _type_name(sub),
                         "default": "(required)" if field.is_required() else field.default,
                         "unit": extra.get("unit", "-"), "description": field.description or ""})

    walk(Scene, "")
    return rows


def _type_name(annotation) -> str:
    """A key's type as a reader of a scene file writes it: float, "rigid" | "series", [int, int, int]."""
    origin, args = get_origin(annotation), get_args(annotation)
    if origin is Annotated:
        return _type_name(args[0])
    if origin is Literal:
        return " | ".join(f'"{a}"' for a in args)
    if origin in (Union, UnionType):
        return " | ".join("none" if a is type(None) else _type_name(a) for a in args)
    if origin is tuple:
        return "[" + ", ".join(_type_name(a) for a in args) + "]"
    if origin is list:
        return f"[{_type_name(args[0])}, ...]"
    return getattr(annotation, "__name__", str(annotation))


def _set_key(data: dict, dotted: str, value) -> None:
    *path, last = dotted.split(".")
    node = data
    for part in path:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise SceneError(f"--set {dotted}: {part} is not a table")
    node[last] = value


def parse_override(text: str) -> tuple[str, object]:
    """KEY=VALUE with VALUE in TOML syntax (a bare word is taken as a string)."""
    if "=" not in text:
        raise SceneError(f"--set {text!r}: expected KEY=VALUE")
    key_name, raw = (s.strip() for s in text.split("=", 1))
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key_name, value


def scene_names() -> list[str]:
    """The scenes in decks/."""
    return sorted(p.stem for p in DECKS.glob("*.toml"))


def resolve_path(scene: str) -> Path:
    candidate = Path(scene)
    if candidate.suffix == ".toml" or candidate.exists():
        if not candidate.exists():
            raise SceneError(f"scene file {scene} does not exist")
        return candidate
    named = DECKS / f"{scene}.toml"
    if not named.exists():
        raise SceneError(f"no scene named {scene!r} in decks/ (known: {', '.join(scene_names())})")
    return named


def _format_errors(path: Path, error: ValidationError) -> str:
    """One line per key: pydantic's location names the union member it tried (e.g.
    'constrained-float'), which is not a key of the file, so those are dropped and the
    members' messages joined."""
    problems: dict[str, list[str]] = {}
    for item in error.errors():
        loc = [p for p in item["loc"] if isinstance(p, int) or re.fullmatch(r"[A-Za-z_]\w*", str(p))]
        if loc[:1] == ["packing"] and loc[1:2] in (["lattice"], ["random"], ["data"]):
            del loc[1]  # the packing kind it tried
        name = ".".join(str(p) for p in loc) or "(scene)"
        if item["type"] == "extra_forbidden":
            text = "unknown key"
        elif item["type"] == "missing":
            text = "missing value"
        elif name == "(scene)" or item["type"] == "value_error":
            text = item["msg"].removeprefix("Value error, ")
        else:
            text = f"{item['msg']} (got {item.get('input')!r})"
        if text not in problems.setdefault(name, []):
            problems[name].append(text)
    lines = [f"scene {path}: {len(problems)} problem(s)"]
    lines += [f"  {name}: {' or '.join(texts)}" for name, texts in problems.items()]
    return "\n".join(lines)


def _scene_data(path: Path, seen: tuple[Path, ...] = ()) -> dict:
    """A scene file's tables, over those of the scene it names in `extends` (a scene name or a
    file beside it): a variant states only what it changes. Data files resolve beside the file
    that names them."""
    if path in seen:
        raise SceneError(f"scene {path}: `extends` loops back to itself")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"scene {path}: not valid TOML: {exc}") from None
    packing = data.get("packing")
    if isinstance(packing, dict) and isinstance(packing.get("data_file"), str):
        packing["data_file"] = str((path.parent / packing["data_file"]).resolve())
    base = data.pop("extends", None)
    if base is None:
        return data
    if not isinstance(base, str):
        raise SceneError(f"scene {path}: `extends` names one scene (a string)")
    beside = path.parent / (base if base.endswith(".toml") else base + ".toml")
    merged = _scene_data(beside.resolve() if beside.exists() else resolve_path(base), seen + (path,))
    for own in ("name", "description"):  # a variant names and describes itself
        merged.pop(own, None)
    for section, value in data.items():
        if isinstance(value, dict) and isinstance(merged.get(section), dict):
            merged[section].update(value)
        else:
            merged[section] = value
    return merged


def load_scene(scene: str | Path, overrides: list[str] = ()) -> Scene:
    path = resolve_path(str(scene))
    data = _scene_data(path)
    data.setdefault("name", path.stem)
    for text in overrides:
        _set_key(data, *parse_override(text))
    fluid = data.get("fluid")
    if isinstance(fluid, dict) and isinstance(fluid.get("permeability_m_s"), str):
        fluid["permeability_m_s"] = str((path.parent / fluid["permeability_m_s"]).resolve())
    try:
        return Scene.model_validate(data)
    except ValidationError as exc:
        raise SceneError(_format_errors(path, exc)) from None
