"""A run is a protocol over one sample: after the sample is packed and seated and the skeleton
calibrated, an ordered list of steps. A step says what each of the six faces does (fixed, or
servo-controlled to a total normal stress; drained or sealed for the pore water), what the
load does (the vertical total stress it changes, undrained), and how the pore pressure then
evolves over the step's times (prescribed by Terzaghi, or Darcy flow solved with the DEM).

- the paper's consolidation (load.stress_increment_pa) is a one-step protocol;
- the incremental oedometer test (load.schedule_pa) is a several-step one, each step ending in
  a drained equilibrium (docs/method.md s.10);
- a triaxial test ([shear]) is a one-step protocol of its own phases: consolidated, calibrated,
  the shear's segments (docs/method.md s.11).

This module names every phase of a run (its record's and checkpoint's name) and derives the
protocol from the scene; it runs nothing. No LAMMPS."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from postproc.geometry import WALLS

from .scene import Scene

SEATED, CALIBRATED = "seated", "calibrated"


@dataclass(frozen=True, kw_only=True)
class Face:
    """What one wall does during a step: fixed; servo-controlled to a total normal stress;
    moving inward at a set speed (a strain-controlled load); servoed to a target that cycles,
    stress_pa + amplitude_pa sin(2 pi t / period_s) (a stress-controlled cyclic load); or
    servoed to stress_pa with the box's volume held by the faces so set (constant_volume: their
    stresses miss it by one common offset, the equivalent pore pressure); or servoed to the total
    force stress_pa makes on the face's area when the face is set (force: a rigid plate under a
    constant load, whose area changes with the walls beside it)."""
    mode: Literal["fixed", "servo", "rate", "cyclic", "constant_volume", "force"] = "fixed"
    stress_pa: float | None = None  # servo: the total normal stress held; cyclic: its mean (Pa)
    speed_m_s: float = 0.0  # rate: inward (compressing) speed
    amplitude_pa: float = 0.0  # cyclic
    period_s: float = 0.0  # cyclic
    drained: bool = False  # the pore water leaves through it (p = 0 there); else sealed

    def command(self, wall: str) -> str:
        """fix oedometer's fix_modify for this face (docs/plugin.md)."""
        if self.mode == "force":
            return f"servo_force {wall} {self.stress_pa}"
        if self.mode == "servo":
            return f"servo {wall} {self.stress_pa}"
        if self.mode == "rate":
            return f"rate {wall} {float(self.speed_m_s)!r}"
        if self.mode == "cyclic":
            return f"cyclic {wall} {float(self.stress_pa)!r} {float(self.amplitude_pa)!r} {float(self.period_s)!r} 0.0"
        if self.mode == "constant_volume":
            return f"constant_volume {wall} {float(self.stress_pa)!r}"
        return f"fixed {wall}"


@dataclass(frozen=True, kw_only=True)
class Step:
    """One step of a protocol (index from 1)."""
    index: int
    faces: tuple[Face, ...]  # one per wall, in WALLS order
    sigma_from_pa: float  # the vertical total stress the step starts from
    sigma_to_pa: float  # and is loaded to, undrained
    pore_pressure: Literal["terzaghi", "darcy"]  # how p evolves over the stages
    times_s: tuple[float, ...] | None  # the stages' times from the undrained state; None: from the
    # step's own c_v estimate (load.step_stages of them)
    stages: int
    drained_end: bool  # a drained equilibrium after the last stage (the state the next step starts from)

    @property
    def increment_pa(self) -> float:
        return self.sigma_to_pa - self.sigma_from_pa

    @property
    def loading(self) -> bool:
        return self.sigma_to_pa > self.sigma_from_pa

    def face(self, wall: str) -> Face:
        return self.faces[WALLS.index(wall)]

    @property
    def drainage(self) -> str:
        """The 1D column's drained faces ("top", "bottom" or "both") from the z faces."""
        top, bottom = self.face("zhi").drained, self.face("zlo").drained
        return "both" if top and bottom else "top" if top else "bottom"

    # --- the names of its phases (records and checkpoints) -------------------------------
    @property
    def name(self) -> str:
        return f"step_{self.index:02d}"

    @property
    def undrained(self) -> str:
        return f"{self.name}.undrained"

    def stage(self, index: int) -> str:
        return f"{self.name}.stage_{index:03d}"

    @property
    def drained(self) -> str:
        return f"{self.name}.drained"

    @property
    def last(self) -> str:
        """The phase the next step starts from."""
        return self.drained if self.drained_end else self.stage(self.stages)

    def stage_start(self, index: int) -> str:
        """The checkpoint stage `index` starts from."""
        return self.stage(index - 1) if index > 1 else self.undrained

    def phases(self) -> list[str]:
        names = [self.undrained] + [self.stage(i) for i in range(1, self.stages + 1)]
        return names + ([self.drained] if self.drained_end else [])


@dataclass(frozen=True, kw_only=True)
class TriaxialStep:
    """A triaxial test's one step (porewater.triaxial): consolidated, calibrated, and the shear
    in checkpointed segments."""
    index: int
    segments: int

    @property
    def name(self) -> str:
        return f"step_{self.index:02d}"

    @property
    def consolidated(self) -> str:
        return f"{self.name}.consolidated"

    @property
    def calibrated(self) -> str:
        return f"{self.name}.calibrated"

    def shear(self, segment: int) -> str:
        return f"{self.name}.shear_{segment:03d}"

    def phases(self) -> list[str]:
        return [self.consolidated, self.calibrated] + [self.shear(k) for k in range(1, self.segments + 1)]


def oedometer_faces(scene: Scene, sigma_pa: float) -> tuple[Face, ...]:
    """The oedometer's faces: the loaded face (load.face, the top by default) servoed to sigma_pa
    (or, load.face_control = "force", to the force it makes on its area), load.held_faces at the
    seating stress, the others fixed; drained as fluid.drained_faces (fluid.drainage) says, the
    others sealed."""
    load, drained = scene.load, scene.fluid.drained()
    faces = []
    for wall in WALLS:
        if wall == load.face:
            mode = "force" if load.face_control == "force" else "servo"
            faces.append(Face(mode=mode, stress_pa=sigma_pa, drained=wall in drained))
        elif wall in load.held_faces:
            faces.append(Face(mode="servo", stress_pa=load.seating_stress_pa, drained=wall in drained))
        else:
            faces.append(Face(drained=wall in drained))
    return tuple(faces)


def protocol(scene: Scene) -> list:
    """The scene's steps, in order: oedometer steps (Step), or a triaxial test's one step
    (porewater.triaxial.TriaxialStep)."""
    load = scene.load
    if scene.shear is not None:
        return [TriaxialStep(index=1, segments=scene.shear.segments)]
    if load.schedule_pa is None:
        sigma = load.seating_stress_pa + load.stress_increment_pa
        return [Step(index=1, faces=oedometer_faces(scene, sigma), sigma_from_pa=load.seating_stress_pa,
                     sigma_to_pa=sigma, pore_pressure=scene.dissipation.mode, times_s=tuple(scene.dissipation.times_s),
                     stages=len(scene.dissipation.times_s), drained_end=False)]
    stresses = [load.seating_stress_pa, *load.schedule_pa]
    return [Step(index=k, faces=oedometer_faces(scene, sigma_to), sigma_from_pa=sigma_from, sigma_to_pa=sigma_to,
                 pore_pressure="darcy", times_s=None, stages=load.step_stages, drained_end=True)
            for k, (sigma_from, sigma_to) in enumerate(zip(stresses[:-1], stresses[1:]), start=1)]


def start_of(steps: list[Step], k: int) -> str:
    """The checkpoint step k starts from: the seated state, or the previous step's last phase."""
    return SEATED if k == 1 else steps[k - 2].last


def phase_names(scene: Scene) -> list[str]:
    """Every phase of the run, in order (a triaxial test calibrates in its own step)."""
    head = [SEATED] if scene.shear is not None else [SEATED, CALIBRATED]
    return head + [name for step in protocol(scene) for name in step.phases()]
