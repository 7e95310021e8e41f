"""Typed records of a run, one per phase (and one per dissipation stage). The run directory
writes each as state/NAME.json when its phase ends and reads it back on --resume; the
report step writes the outputs from them."""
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


@dataclass
class Packed(Record):
    """A packing as built (before the seat phase); random packings are cached as this."""
    walls_m: list[float]  # xlo xhi ylo yhi zlo zhi
    stress_pa: list[float]
    porosity: float
    pack_s: float  # wall time of the build
    compaction_friction: float | None = None  # random packing: the mu_c it was compacted with
    packing_trials: int = 0  # compactions the packing took


@dataclass
class Seated(Record):
    walls_m: list[float]  # xlo xhi ylo yhi zlo zhi
    stress_pa: list[float]
    porosity: float
    dem_steps: int
    wall_s: float
    pack_s: float = 0.0  # when the packing was first built
    compaction_friction: float | None = None  # random packing: the mu_c it was compacted with
    packing_trials: int = 0  # compactions the packing took


@dataclass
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


@dataclass
class Undrained(Record):
    k_w_undrained_n_m: float
    u_initial_pa: float  # B * increment, the analytic u_i
    u_measured_pa: float
    increment_pa: float
    height_m: float
    walls_m: list[float]
    layer_u_pa: list[float]
    porosity: float
    iterations: int
    dem_steps: int
    wall_s: float
    c_v_m2_s: float  # Eq 41 (NaN for a layered permeability)
    s_final_m: float  # Eq 42
    layer_volume_m3: list[float] = field(default_factory=list)  # between the layer boundaries, layer 1 on top
    model: dict = field(default_factory=dict)  # darcy: the water balance's response model (porewater.balance)


@dataclass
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


@dataclass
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
    layers: list[Layer] = field(default_factory=list)
    jacobian: list[list[float]] = field(default_factory=list)  # terzaghi, springs: the layer solver's
    model: dict = field(default_factory=dict)  # darcy: the balance's response model

    @classmethod
    def from_dict(cls, data: dict) -> "Stage":
        stage = super().from_dict(data)
        stage.layers = [Layer.from_dict(l) for l in data.get("layers", [])]
        return stage

    def row(self) -> dict:
        """stages.csv's row: everything but the layers and the solver's Jacobian."""
        d = asdict(self)
        for name in ("layers", "jacobian", "model"):
            d.pop(name)
        return d
