"""Typed records of a run; written once as CSV/JSON by the report step."""
from __future__ import annotations

from dataclasses import asdict, dataclass, field


@dataclass
class Seated:
    walls_m: list[float]  # xlo xhi ylo yhi zlo zhi
    stress_pa: list[float]
    porosity: float
    dem_steps: int
    wall_s: float
    pack_s: float = 0.0
    compaction_friction: float | None = None  # random packing: the mu_c that met the target
    packing_trials: int = 0  # compactions the packing took


@dataclass
class Calibration:
    m_v_m2_n: float
    m_v_closed_form_m2_n: float | None
    c_s_m2_n: float
    porosity: float
    b_value: float  # Eq 23 with C_s
    b_value_1d: float  # Eq 23 with m_v
    b_target: float  # what the undrained phase aims at (scene key load.b_value)
    dem_steps: int
    wall_s: float


@dataclass
class Undrained:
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
    c_v_m2_s: float


@dataclass
class Layer:
    stage: int
    time_s: float
    layer: int
    z_bottom_m: float
    z_top_m: float
    u_target_ratio: float
    u_ratio: float
    u_pa: float
    beta: float
    k_w_n_m: float
    stop: str


@dataclass
class Stage:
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
    layers: list[Layer] = field(default_factory=list)
    jacobian: list[list[float]] = field(default_factory=list)

    def row(self) -> dict:
        d = asdict(self)
        d.pop("layers")
        d.pop("jacobian")
        return d
