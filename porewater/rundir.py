"""A run directory: where a run's checkpoints, records and outputs live, and what it holds.

    DIR/scene.json            the scene as resolved (a resume must match it)
    DIR/state/NAME.json       a phase's record, {"record": ...}: seated, calibrated,
                              undrained, stage_001, ... (porewater.records)
    DIR/state/NAME.restart    the LAMMPS checkpoint a phase ends in, with NAME.system.json
                              (the system's own state; porewater.system)
    DIR/OUTPUTS               written once by the report step; summary.json last
    DIR/steps/                a schedule's per-step curves and figures

Only rank 0 writes; every rank reads."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

from postproc.report import write_json

from .records import Record
from .scene import Scene

# the report step's files, summary.json last: its presence marks a finished run
OUTPUTS = ("calibration.json", "stages.csv", "layers.csv", "settlement.png", "pore_pressure.png", "isochrones.png",
           "steps.csv", "steps_check.csv", "compression.png", "summary.json")
STEP_CURVES = "steps"  # a schedule's per-step settlement curves and figures (porewater.oedometer_report)


class RunExistsError(RuntimeError):
    """The directory holds a run that this call may not overwrite or continue."""


def scene_data(scene: Scene) -> dict:
    """The scene as resolved, as plain JSON data (what scene.json holds)."""
    return json.loads(scene.model_dump_json())


class RunDirectory:
    def __init__(self, root: Path):
        self.root = Path(root)
        self.state = self.root / "state"
        self.dumps = self.root / "dumps"
        self.log_file = self.root / "lammps.log"

    # --- what it holds ------------------------------------------------------------------
    @property
    def finished(self) -> bool:
        return (self.root / "summary.json").exists()

    @property
    def started(self) -> bool:
        return self.state.exists()

    def same_scene(self, scene: Scene) -> bool:
        stored = self.root / "scene.json"
        return stored.exists() and json.loads(stored.read_text()) == scene_data(scene)

    def summary(self) -> dict:
        return json.loads((self.root / "summary.json").read_text())

    def record(self, name: str, cls: type[Record]):
        """The record phase NAME wrote, or None."""
        path = self.state / f"{name}.json"
        return cls.from_dict(json.loads(path.read_text())["record"]) if path.exists() else None

    def dump_path(self, stage: int) -> Path:
        return self.dumps / f"stage_{stage:03d}.dump"

    # --- writing (rank 0) ---------------------------------------------------------------
    def prepare(self, scene: Scene, resume: bool, force: bool) -> None:
        """Refuse to overwrite a finished run or to restart an unfinished one without being
        asked; --force clears the directory; then record the scene."""
        if force:
            self.clear()
        elif self.finished:
            raise RunExistsError(f"{self.root} holds a finished run: choose another --out or pass --force")
        elif self.started and not resume:
            raise RunExistsError(f"{self.root} holds an unfinished run: pass --resume to continue it or "
                                 "--force to restart")
        elif resume and self.started and not self.same_scene(scene):
            raise RunExistsError(f"--resume: the scene differs from the one {self.root} was started with")
        self.root.mkdir(parents=True, exist_ok=True)
        write_json(self.root / "scene.json", scene_data(scene))

    def clear(self) -> None:
        for path in (self.state, self.dumps, self.root / STEP_CURVES):
            shutil.rmtree(path, ignore_errors=True)
        for name in (*OUTPUTS, "scene.json"):
            (self.root / name).unlink(missing_ok=True)

    def save(self, name: str, record: Record) -> None:
        self.state.mkdir(parents=True, exist_ok=True)
        write_json(self.state / f"{name}.json", {"record": record.to_dict()})
