"""Scene files: TOML in decks/, validated into typed, SI-unit models before any DEM step."""
from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

DECKS = Path(__file__).resolve().parent.parent / "decks"

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]


class SceneError(ValueError):
    """Bad scene input: the message names the file, the key and what is expected."""


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=False, frozen=True)


class LatticePacking(_Section):
    """Regular packing: simple-cubic lattice of touching spheres (Table 1)."""
    kind: Literal["lattice"] = "lattice"
    lattice: tuple[Annotated[int, Field(ge=1)], Annotated[int, Field(ge=1)], Annotated[int, Field(ge=1)]]
    radius_m: Positive
    density_kg_m3: Positive

    @property
    def n_particles(self) -> int:
        return self.lattice[0] * self.lattice[1] * self.lattice[2]

    @property
    def rows(self) -> int:
        return self.lattice[2]


NOMINAL_POROSITY = 0.42  # a compacted packing of equal spheres: geometry checks only


class RandomPacking(_Section):
    """Irregular packing (Table 3): random insertion, 1D compaction by the top wall with a
    reduced friction, and seating with the scene's friction; cached by its parameters
    (runs/.packings or $POREWATER_CACHE). Give one of porosity_target (brentq finds the
    compaction friction that meets it +/- porosity_tolerance) or compaction_friction (one
    compaction: the same protocol, hence the same core density, at any sample size)."""
    kind: Literal["random"]
    n_particles: Annotated[int, Field(ge=8)]
    porosity_target: Annotated[float, Field(ge=0.30, le=0.55)] | None = None  # random packings of spheres
    porosity_tolerance: Annotated[float, Field(gt=0.0, le=0.02)] = 0.002
    compaction_friction: Annotated[float, Field(ge=0.01, le=1.0)] | None = None
    seed: Annotated[int, Field(ge=1)] = 1
    base_m: tuple[Positive, Positive]  # oedometer length and width
    radius_m: Positive
    density_kg_m3: Positive
    insertion_porosity: Annotated[float, Field(gt=0.55, lt=0.95)] = 0.8

    @property
    def height_estimate_m(self) -> float:
        solids = self.n_particles * 4.0 / 3.0 * 3.141592653589793 * self.radius_m**3
        porosity = NOMINAL_POROSITY if self.porosity_target is None else self.porosity_target
        return solids / (1.0 - porosity) / (self.base_m[0] * self.base_m[1])

    @property
    def rows(self) -> int:
        """Particle diameters that fit in the sample height."""
        return int(self.height_estimate_m / (2 * self.radius_m))

    @model_validator(mode="after")
    def _fits(self):
        if (self.porosity_target is None) == (self.compaction_friction is None):
            raise ValueError("give exactly one of porosity_target and compaction_friction")
        if min(self.base_m) < 4 * self.radius_m:
            raise ValueError(f"base_m {self.base_m} is narrower than two particle diameters")
        if self.height_estimate_m < 4 * self.radius_m:
            raise ValueError(f"{self.n_particles} particles make a sample "
                             f"{self.height_estimate_m * 1e3:.2f} mm high, under two diameters")
        return self


class Contact(_Section):
    ball_normal_stiffness_n_m: Positive
    ball_stiffness_ratio: Positive = 1.0  # K_n / K_s of a ball (Tables 1, 3)
    wall_normal_stiffness_n_m: Positive
    wall_stiffness_ratio: Positive = 1.0  # walls are frictionless: recorded, not used
    friction: NonNegative = 0.5
    wall_water: Literal["rigid", "series"] = "rigid"  # METHOD.md section 1


class Load(_Section):
    seating_stress_pa: Positive
    stress_increment_pa: Positive
    gravity_m_s2: NonNegative = 0.0
    # Undrained target B: "eq23" (Eq 23 with C_s), "1d" (Eq 23 with m_v) or a number.
    b_value: Literal["eq23", "1d"] | Annotated[float, Field(gt=0, lt=1)] = "eq23"


class Fluid(_Section):
    permeability_m_s: Positive
    water_compressibility_m2_n: Positive
    water_unit_weight_n_m3: Positive


class Dissipation(_Section):
    layers: Annotated[int, Field(ge=1)]
    times_s: list[Positive] = Field(min_length=1)
    pore_pressure_measure: Literal["vertical", "mean"] = "vertical"
    tolerance: Annotated[float, Field(gt=0, lt=1)] = 0.005  # Eq 38
    absolute_floor: Annotated[float, Field(gt=0, lt=1)] = 5e-4  # |u/u0 - alpha| once alpha is small
    max_iterations: Annotated[int, Field(ge=1)] = 16
    stall_iterations: Annotated[int, Field(ge=1)] = 2  # no 3 % improvement this often: best_attainable
    solver: Literal["broyden", "bisection"] = "broyden"
    trial_start: Literal["stage", "previous_trial"] = "previous_trial"  # "stage": frictional packings

    @model_validator(mode="after")
    def _increasing(self):
        if any(b <= a for a, b in zip(self.times_s, self.times_s[1:])):
            raise ValueError("times_s must be strictly increasing")
        return self


class Undrained(_Section):
    tolerance: Annotated[float, Field(gt=0, lt=0.05)] = 5e-4  # |u/increment - B| / B
    max_iterations: Annotated[int, Field(ge=1)] = 10


class Dem(_Section):
    timestep_safety: Annotated[float, Field(gt=0, le=1)] = 0.6
    timestep_s: Positive | None = None  # a fixed step instead; above the stable limit: error
    local_damping: Annotated[float, Field(ge=0, lt=1)] = 0.7  # fix damping/cundall
    unbalanced_ratio: Positive = 1e-4  # mean unbalanced / mean contact force
    servo_tolerance: Positive = 2e-4  # |sigma - target| / target on servo walls
    servo_gain: Annotated[float, Field(gt=0, le=1)] = 0.5  # PFC servo factor a
    check_every: Annotated[int, Field(ge=1)] = 25
    max_steps: Annotated[int, Field(ge=1)] = 200_000
    neighbor_skin_fraction: Positive = 0.1  # of the radius
    # Pseudo-static stages (METHOD.md s.5): with true a wet particle's mass grows with its
    # contact stiffness and the time step stays the dry one (gravity keeps the true weight);
    # false (default, fewer steps on the loose scene: see README) keeps true masses and the
    # step follows the stiffest water contact.
    density_scaling: bool = False


class Output(_Section):
    dump: bool = True


Packing = Annotated[LatticePacking | RandomPacking, Field(discriminator="kind")]


class Scene(_Section):
    name: str
    description: str = ""
    packing: Packing
    contact: Contact
    load: Load
    fluid: Fluid
    dissipation: Dissipation
    undrained: Undrained = Undrained()
    dem: Dem = Dem()
    output: Output = Output()

    @model_validator(mode="after")
    def _geometry(self):
        rows = self.packing.rows
        if self.dissipation.layers > rows:
            raise ValueError(f"dissipation.layers = {self.dissipation.layers} exceeds the {rows} particle rows")
        mu_c = getattr(self.packing, "compaction_friction", None)
        if mu_c is not None and mu_c > self.contact.friction:
            raise ValueError(f"packing.compaction_friction = {mu_c} is above contact.friction = "
                             f"{self.contact.friction}: the compaction friction reduces the scene's")
        return self

    @property
    def n_particles(self) -> int:
        return self.packing.n_particles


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
    key, raw = (s.strip() for s in text.split("=", 1))
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


def resolve_path(scene: str) -> Path:
    candidate = Path(scene)
    if candidate.suffix == ".toml" or candidate.exists():
        if not candidate.exists():
            raise SceneError(f"scene file {scene} does not exist")
        return candidate
    named = DECKS / f"{scene}.toml"
    if not named.exists():
        known = ", ".join(sorted(p.stem for p in DECKS.glob("*.toml")))
        raise SceneError(f"no scene named {scene!r} in decks/ (known: {known})")
    return named


def _format_errors(path: Path, error: ValidationError) -> str:
    lines = [f"scene {path}: {error.error_count()} problem(s)"]
    for item in error.errors():
        loc = list(item["loc"])
        if loc[:1] == ["packing"] and loc[1:2] in (["lattice"], ["random"]):
            del loc[1]  # pydantic names the packing kind it tried: not a key of the file
        key = ".".join(str(p) for p in loc) or "(scene)"
        if item["type"] == "extra_forbidden":
            lines.append(f"  {key}: unknown key")
        elif item["type"] == "missing":
            lines.append(f"  {key}: missing value")
        else:
            lines.append(f"  {key}: {item['msg']} (got {item.get('input')!r})")
    return "\n".join(lines)


def load_scene(scene: str | Path, overrides: list[str] = ()) -> Scene:
    path = resolve_path(str(scene))
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"scene {path}: not valid TOML: {exc}") from None
    data.setdefault("name", path.stem)
    for text in overrides:
        _set_key(data, *parse_override(text))
    try:
        return Scene.model_validate(data)
    except ValidationError as exc:
        raise SceneError(_format_errors(path, exc)) from None
