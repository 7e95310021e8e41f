"""Typed records of a run, one per phase (porewater.protocol names them). The run directory
writes each as state/NAME.json when its phase ends and reads it back on --resume; the report
(postproc.report) writes the outputs from them alone. Built by keyword only.

No LAMMPS: plain data, JSON both ways."""
from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields


class Record:
    """A phase's record: plain data, JSON both ways."""

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict):
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in known})


@dataclass(kw_only=True)
class Packed(Record):
    """A packing as built (before the seat phase); random packings are cached as this."""
    walls_m: list[float]  # xlo xhi ylo yhi zlo zhi
    stress_pa: list[float]
    porosity: float
    pack_s: float  # wall time of the build
    compaction_friction: float | None = None  # random packing: the mu_c it was compacted with
    packing_trials: int = 0  # compactions the packing took


@dataclass(kw_only=True)
class Seated(Record):
    walls_m: list[float]  # xlo xhi ylo yhi zlo zhi
    stress_pa: list[float]
    porosity: float
    dem_steps: int
    wall_s: float
    pack_s: float = 0.0  # when the packing was first built
    compaction_friction: float | None = None  # random packing: the mu_c it was compacted with
    packing_trials: int = 0  # compactions the packing took


@dataclass(kw_only=True)
class Calibration(Record):
    m_v_m2_n: float  # Eq 39
    m_v_closed_form_m2_n: float | None  # the lattice's spring chain
    c_s_m2_n: float  # Eq 22
    porosity: float
    b_value: float  # Eq 23 with C_s
    b_value_1d: float  # Eq 23 with m_v
    b_target: float  # what the undrained phase aims at (scene key load.b_value)
    dem_steps: int
    wall_s: float
    m_v_layers_m2_n: list[float] = field(default_factory=list)  # each layer's Eq 39, layer 1 on top
    # darcy with the field on a random sample: S_ij = -dV_i / dp_j measured dry (m3/Pa), the
    # finite-volume reference's consistent storage (docs/method.md s.8)
    # the grid's field (docs/method.md s.12): the dry skeleton's Young's modulus and Poisson's ratio
    # with the protocol's boundaries (plane strain, held faces: Mandel), and a 1D grid's storage
    # S_ij = -dV_i / dp_j measured dry (m3/Pa, the reference's)
    youngs_modulus_pa: float = float("nan")
    poisson_ratio: float = float("nan")
    grid_storage_m3_pa: list[list[float]] = field(default_factory=list)
    # with held faces and the field: the drained plane-strain compliances [a11, a13, a33] (1/Pa; 1
    # the held axis, 3 the loaded one) and how far a uniform pore pressure's loaded-axis strain is
    # from the elastic skeleton's a13 + a33 (postproc/mandel_orthotropic.py)
    plane_strain_compliances_1_pa: list[float] = field(default_factory=list)
    compliance_reciprocity_error: float = float("nan")


@dataclass(kw_only=True)
class Undrained(Record):
    """A protocol step's undrained state: the load applied with no water leaving."""
    step: int = 1
    k_w_undrained_n_m: float  # springs: the uniform K_w of Eq 21; 0 for the field
    u_initial_pa: float  # u_i of Eq 42: springs B x increment, the field its layers' mean pressure
    u_measured_pa: float
    increment_pa: float  # the total-stress increment in the scene's measure, from the walls
    height_m: float
    walls_m: list[float]
    layer_u_pa: list[float]
    porosity: float  # exact (Eqs 45-52), at this state
    iterations: int
    dem_steps: int
    wall_s: float
    c_v_m2_s: float  # Eq 41 (NaN for a layered permeability)
    s_final_m: float  # Eq 42
    layer_volume_m3: list[float] = field(default_factory=list)  # between the layer boundaries, layer 1 on top
    model: dict = field(default_factory=dict)  # darcy: the water balance's response model (porewater.balance)
    sigma_from_pa: float = float("nan")  # the vertical total stress the step starts from (servo target)
    sigma_to_pa: float = float("nan")
    times_s: list[float] = field(default_factory=list)  # the step's consolidation times, from this state
    # the water storage n V C_w and the balance tolerance's scale m_v V u_i of the step's stages:
    # the single load keeps the calibration's (the seated n of Eq 23), a schedule step its own
    balance_porosity: float = float("nan")
    balance_m_v_m2_n: float = float("nan")
    m_v_estimate_m2_n: float = float("nan")  # schedule: the secant over the step's first half
    m_v_tangent_m2_n: float = float("nan")  # schedule: the finite differences' tangent
    response: dict = field(default_factory=dict)  # schedule: balance.Model measured here
    rattlers: int = 0  # grains left out of the bands at activation (the field)
    response_steps: int = 0  # DEM steps of the finite differences (in dem_steps too)
    nodal_pressure_pa: list[float] = field(default_factory=list)  # the grid's field (s.12)
    grid_box_m: list[float] = field(default_factory=list)  # the grid's bounds at this state
    p_center_pa: float = float("nan")  # the field at the box's centre


@dataclass(kw_only=True)
class Layer(Record):
    stage: int
    time_s: float
    layer: int
    z_bottom_m: float
    z_top_m: float
    u_target_ratio: float
    u_ratio: float
    u_pa: float
    beta: float  # springs: Eq 35's factor; NaN for the field
    k_w_n_m: float  # springs: the layer's K_w; NaN for the field
    stop: str  # tolerance, floor, best_attainable (terzaghi, springs); prescribed (terzaghi, field);
    # balance or stalled (darcy)
    thickness_m: float = float("nan")
    volume_m3: float = float("nan")  # darcy: between the layer's boundaries
    drained_volume_m3: float = float("nan")  # darcy: net Darcy outflow of the layer since t = 0
    u_vertical_pa: float = float("nan")  # springs: the vertical water stress (Eq 36, zz), whatever the measure
    step: int = 1


@dataclass(kw_only=True)
class Stage(Record):
    stage: int
    time_s: float
    time_factor: float
    settlement_m: float
    settlement_terzaghi_m: float
    U_dem: float
    U_terzaghi: float
    iterations: int
    dem_steps: int
    wall_s: float
    unbalanced_ratio: float
    servo_error: float
    timestep_s: float
    mode: str = "terzaghi"
    water_model: str = "springs"
    theta: float = float("nan")  # darcy only
    drained_volume_m3: float = float("nan")  # darcy: through the drained faces since t = 0
    balance_residual_m3: float = float("nan")  # darcy: the run's water balance so far, summed over the layers
    step: int = 1
    layers: list[Layer] = field(default_factory=list)
    jacobian: list[list[float]] = field(default_factory=list)  # terzaghi, springs: the layer solver's
    model: dict = field(default_factory=dict)  # darcy: the balance's response model
    nodal_pressure_pa: list[float] = field(default_factory=list)  # the grid's field (s.12)
    grid_box_m: list[float] = field(default_factory=list)  # the grid's bounds at the stage's end
    p_center_pa: float = float("nan")  # the field at the box's centre
    # the grid: the grains' operator renewals per grain and DEM step (dem.field_skin_radii; 1 at 0)
    field_renewals_per_grain_step: float = float("nan")

    @classmethod
    def from_dict(cls, data: dict) -> "Stage":
        stage = super().from_dict(data)
        stage.layers = [Layer.from_dict(l) for l in data.get("layers", [])]
        return stage

    def row(self) -> dict:
        """stages.csv's row: everything but the layers and the solver's Jacobian."""
        d = asdict(self)
        for name in ("layers", "jacobian", "model", "nodal_pressure_pa", "grid_box_m"):
            d.pop(name)
        return d


@dataclass(kw_only=True)
class Drained(Record):
    """A schedule step's drained end: every layer's pressure 0, equilibrium under sigma_k."""
    step: int
    sigma_v_pa: float  # the servo's target
    walls_m: list[float]
    stress_pa: list[float]
    sigma_eff_v_pa: float  # mean of the bottom and top walls' stresses (p = 0: effective)
    void_ratio: float  # box volume over the grains' volume, less 1
    height_m: float
    porosity: float  # exact (Eqs 45-52)
    layer_volume_m3: list[float]
    max_overlap_m: float  # the largest ball-ball overlap
    dem_steps: int
    wall_s: float


@dataclass(kw_only=True)
class RunInfo(Record):
    """What the process that finished the run knew and the records do not: its ranks and times."""
    mpi_ranks: int
    wall_s_total: float  # this process's run, from its start to the report
    wall_s_packing: float  # packing built in this process (0 from the cache or a checkpoint)


# --- a triaxial test (porewater.triaxial, docs/method.md s.11) ---------------------------------

@dataclass(kw_only=True)
class Consolidated(Record):
    """The sample consolidated isotropically to the test's confining stress, drained."""
    walls_m: list[float]
    stress_pa: list[float]
    porosity: float
    void_ratio: float
    coordination: float  # contacts per grain (ball-ball pairs twice, wall contacts once)
    dem_steps: int
    wall_s: float


@dataclass(kw_only=True)
class TriaxialCalibration(Record):
    """The consolidated skeleton's drained response and the sealed cell's B, each from the
    consolidated state by its own increment (restored between them)."""
    c_s_m2_n: float  # drained bulk compressibility, dry isotropic increment (Eq 22)
    b_value: float  # the sealed cell's du / d sigma under an isotropic increment
    b_value_theory: float  # 1 / (1 + n C_f / C_s) with the C_s above
    porosity: float
    void_ratio: float
    fluid_compressibility_1_pa: float
    increment_pa: float
    youngs_modulus_pa: float  # drained, a small axial compression at constant sigma_3
    poisson_ratio: float
    bulk_modulus_pa: float  # 1 / C_s
    coupling_modulus_pa: float  # J = dq / d eps_v of the axial probe at constant p' (inf: none)
    dem_steps: int
    wall_s: float


@dataclass(kw_only=True)
class ShearSegment(Record):
    """A part of a triaxial test's shear: its records (shear.csv's rows) and how it ended."""
    step: int
    segment: int
    rows: list[dict] = field(default_factory=list)
    ended: str = ""  # "" (the test goes on), or why it stopped: axial_strain_max, liquefied, cycles_max
    dem_steps: int
    wall_s: float
    max_overlap_m: float | None = None  # the largest ball-ball overlap at the segment's end
